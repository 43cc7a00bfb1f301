# The shipped imitation_sensed actor (issue 15): one actor for K = 10 ... 100 on the sensed/2 observation
# (sensed/1 and the sensed robots' velocities, sensing radius 4.0; at 2.5 a robot often hovers on the edge of
# what it senses, heading for a goal whose holder it loses sight of), fitted by DAgger to free_goal_orca (the
# decentralized ORCA that acts on the same sensed goals; lgpf_policy.imitation) at K = 10, 20, 30 and 50 (the
# arena grown to the density of K = 30 above 30). Imitation only: total_env_steps 0, no MADDPG update.
# The teacher's ORCA keeps robots 2 R x 1.2 apart (imitation_margin 0.2): the fitted actor passes robots a
# little closer than its teacher, and without the margin that was contact (3-13 collisions per Table I episode,
# 0.06 with it). actor_output sigmoid: the 5 action values each in [0, 1], so the actor's u fills [-1, 1]^2
# as the teacher's does (the paper's softmax keeps |u_x| + |u_y| <= 1: diagonal moves at half the speed).
# imitation_chain_fraction 0.5: half the shape episodes start on the shape before, as after a new prompt (without
# them the actor stalled in 9 of the 30-minute soak's 30 shape changes).
# imitation_steps 300 and imitation_stall_weight 10: episodes long enough to reach the end of a formation, where a
# robot stands behind seated neighbours and the teacher squeezes past with small offsets; those steps weigh 11x, or
# the fit stands still there.
# imitation_stall_margin 0: there the teacher counts the stalled robot as R wide (not R x 1.2), so it squeezes
# through without pushing seated neighbours off their goals, and the actor learns that; over seeds 1-3 of this
# recipe the offline soak formed more shapes than without it (benchmarks/results/offline_soak.txt). The shipped
# actor is seed 1.
# sensed_imitation.yaml continues such an actor with MADDPG + PIC (it did not improve it: see the README).
exp_name: imitation_sensed
robot_counts: [10, 20, 30, 50]
density_robots: 30
critic: pic
world: {observation: sensed_velocities, sensing_radius: 4.0, alpha: 2.0}
shape_fraction: 0.5
imitation_teacher: free_goal_orca
imitation_iterations: 14
imitation_episodes: 12
imitation_steps: 300
imitation_epochs: 6
imitation_close_weight: 5.0
imitation_margin: 0.2
actor_output: sigmoid
imitation_chain_fraction: 0.5
imitation_stall_weight: 10.0
imitation_stall_margin: 0.0
total_env_steps: 0
eval_episodes: 16
seed: 1
