# The variant of assigned_pic_close_anchor.yaml (issue 29) with the anchor in open travel 4x weaker (anchor_weight
# 0.05; close_anchor_weight 20 as there), so the actor can follow the critic further where no robot is close. To save
# the critic's warm-up on 2 shared cores it starts from that run's PIC critic at 2750 updates (init_state, a copy of
# runs/assigned_pic_close_anchor/state.pt then; the actor is imitation_assigned again: init_actor), and the actor
# follows after 250 critic-only updates on its own replay.
# Measured (benchmarks/results/eval_assigned_pic_close_anchor.txt): stopped at 2364 updates, 6.8 CPU-minutes (run in
# resume/assigned_pic_close_anchor_far); no training evaluation beat its start (time 17.27 .. 17.42 vs 17.25), so its
# best.npz is its start. Not shipped.
exp_name: assigned_pic_close_anchor_far
init_state: runs/assigned_pic_close_anchor_far/critic_from.pt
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
actor_delay_updates: 250
anchor_weight: 0.05
close_anchor_weight: 20.0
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
collision_weight: 2.0
time_weight: 1.0
save_every_updates: 250
max_cpu_minutes: 15
torch_threads: 1
seed: 1
