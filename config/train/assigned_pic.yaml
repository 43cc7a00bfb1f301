# imitation + MADDPG/PIC on sensed/5 (issue 29): MADDPG with the paper's PIC critic, fine-tuning the shipped
# imitation_assigned actor (sensed/5, sensing radius 4.0) at K = 10, 20 and 30, as claims_pic.yaml does for sensed/4.
# The student collides on the 60 s shapes at K = 30 in the rush to the goals, where it smooths its teacher's late
# braking (benchmarks/results/assigned_collisions_29.txt); no DAgger weighting fixed it. The RL stage sees the
# collisions themselves: the paper's reward with the collision weight alpha 5 (as pic_k20_safe5), plus the
# training-only bonus per covered goal; the critic first learns the imitated actor's Q (actor_delay_updates), the actor
# then follows it anchored to its start (anchor_weight, TD3+BC's form). The best checkpoint maximizes completion -
# 0.5 collisions - 0.2 time to formation / 75 on the training evaluation (16 episodes per K).
# Measured (benchmarks/results/eval_assigned_recipes_29.txt): stopped at 7940 updates, 13.0 CPU-minutes (run in
# resume/assigned_pic); its best (6500 updates) is slower and collides more than its start on the same episodes:
# Table I 19.1 / 20.8 / 21.0 steps, collisions 0.03 / 0.00 / 0.06 (start 18.5 / 20.6 / 20.5, 0.01 / 0.00 / 0.03), the
# 60 s shapes at K = 30 0.90 collisions per episode (start 0.50). Not shipped.
exp_name: assigned_pic
init_actor: imitation_assigned
actor_output: sigmoid
robot_counts: [10, 20, 30]
density_robots: 30
critic: pic
num_envs: 32
world: {observation: sensed_assigned, sensing_radius: 4.0, alpha: 5.0}
shape_fraction: 0.5
coverage_bonus: 1.0
reward_scale: 1.0
reward_per_robot: true
actor_delay_updates: 1500
anchor_weight: 0.5
batch_size: 256
gamma: 0.95
tau: 0.01
actor_lr: 0.0001
critic_lr: 0.001
buffer_size: 300000
learning_starts: 20000
transitions_per_update: 32
total_env_steps: 20000000
eval_every_updates: 500
eval_episodes: 16
collision_weight: 0.5
time_weight: 0.2
save_every_updates: 250
max_cpu_minutes: 20
torch_threads: 1
seed: 1
