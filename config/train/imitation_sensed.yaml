# The shipped imitation_sensed actor (issue 15): one actor for K = 10 ... 100 on the sensed/2 observation
# (sensed/1 and the sensed robots' velocities, sensing radius 4.0; at 2.5 a robot often hovers on the edge of
# what it senses, heading for a goal whose holder it loses sight of), fitted by DAgger to free_goal_orca (the
# decentralized ORCA that acts on the same sensed goals; lgpf_policy.imitation) at K = 10, 20, 30 and 50 (the
# arena grown to the density of K = 30 above 30). Imitation only: total_env_steps 0, no MADDPG update.
# sensed_imitation.yaml continues such an actor with MADDPG + PIC (it did not improve it: see the README).
exp_name: imitation_sensed
robot_counts: [10, 20, 30, 50]
density_robots: 30
critic: pic
world: {observation: sensed_velocities, sensing_radius: 4.0, alpha: 2.0}
shape_fraction: 0.5
imitation_teacher: free_goal_orca
imitation_iterations: 7
imitation_episodes: 12
imitation_steps: 150
imitation_epochs: 6
imitation_close_weight: 5.0
total_env_steps: 0
eval_episodes: 16
seed: 1
