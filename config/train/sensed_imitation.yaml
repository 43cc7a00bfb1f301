# One actor for every K, warm-started by imitation (issue 15): the sensed/2 observation (sensed/1 and the sensed
# robots' velocities) with a 2.5 sensing radius, DAgger from free_goal_orca (lgpf_policy.imitation: the
# decentralized ORCA that acts on the sensed/1 part of it) at K = 10, 20, 30 and 50 (arena grown to the density
# of K = 30), then MADDPG + PIC. The critic learns the imitated actor's Q for 2,000 updates before the actor
# follows it, with a ten times smaller actor learning rate than sensed_k10_50 and anchored to the imitated
# actor (anchor_weight), so the fine-tuning improves on the imitated actor rather than undoing it.
exp_name: sensed_imitation
robot_counts: [10, 20, 30, 50]
density_robots: 30
critic: pic
num_envs: 32
world: {observation: sensed_velocities, sensing_radius: 2.5, alpha: 2.0}
shape_fraction: 0.5
imitation_teacher: free_goal_orca
imitation_iterations: 7
imitation_episodes: 12
imitation_steps: 150
imitation_epochs: 6
imitation_close_weight: 5.0
actor_delay_updates: 2000
anchor_weight: 1.0
coverage_bonus: 1.0
reward_scale: 1.0
reward_per_robot: true
batch_size: 256
gamma: 0.95
tau: 0.01
actor_lr: 0.001
critic_lr: 0.001
buffer_size: 400000
learning_starts: 40000
transitions_per_update: 32
total_env_steps: 20000000
eval_every_updates: 1000
eval_episodes: 16
save_every_updates: 500
max_cpu_minutes: 60
seed: 1
