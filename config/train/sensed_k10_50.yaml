# One actor for every K (issue 15): the sensed/1 observation (held goals, sensed robots, the nearest goal
# not known held; lgpf_sim.world.sensed_observation) trained across K = 10, 20, 30 in the paper's arena and
# K = 50 in an arena grown to the density of K = 30 (half-width 3 sqrt(50/30)). PIC critic (any K), one
# env and replay buffer per K, updates take the robot counts in turn; the team reward divided by K so the
# critic sees one scale. Otherwise as pic_k10_b256 (minibatch 256, coverage bonus 1 per goal, training
# only), with the collision weight alpha 2 from the start.
exp_name: sensed_k10_50
robot_counts: [10, 20, 30, 50]
density_robots: 30
critic: pic
num_envs: 32
world: {observation: sensed, sensing_radius: 1.5, alpha: 2.0}
shape_fraction: 0.5
coverage_bonus: 1.0
reward_scale: 1.0
reward_per_robot: true
batch_size: 256
gamma: 0.95
tau: 0.01
actor_lr: 0.01
critic_lr: 0.01
buffer_size: 400000
learning_starts: 40000
transitions_per_update: 32
total_env_steps: 20000000
eval_every_updates: 1000
eval_episodes: 16
save_every_updates: 500
max_cpu_minutes: 120
seed: 1
