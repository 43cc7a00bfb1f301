# The recipe of the shipped imitation_assigned: the first sensed/5 student's (imitation_assigned_slot.yaml, retired:
# in git at ecc0608; the shipped imitation_claims actor DAgger-tuned to the assigned-goal ORCA teacher on
# observations whose free-goal slot carries the teacher's own assignment goal), changed where the slot run's
# student collided: on the 60 s shapes at K = 30 (0.50 per episode) every contact came in the rush to the goals, two
# robots on one goal, one switching at speed, where the student smoothed its teacher's hard braking
# (benchmarks/results/assigned_collisions_29.txt). Here the teacher keeps robots 2 R (1 + 0.5) apart instead of
# 2 R (1 + 0.3), so the smoothed student still clears; the steps where the robot moves weigh 30 more
# (moving_weight); DAgger episodes are 150 steps instead of 400 (the rush is a larger share of the samples), and
# there are more of them (8 iterations of 12 episodes per K). Each change alone, and margins 0.6 / 0.7:
# benchmarks/results/eval_assigned_recipes_29.txt.
exp_name: imitation_assigned_margin_moving_more
init_actor: imitation_claims
robot_counts: [10, 20, 30, 50]
density_robots: 30
critic: pic
world: {observation: sensed_claims, sensing_radius: 4.0, alpha: 2.0}
shape_fraction: 0.5
imitation:
  teacher: assigned_orca
  iterations: 8
  episodes: 12
  steps: 150
  epochs: 4
  close_weight: 5.0
  moving_weight: 30.0
  margin: 0.5
  chain_fraction: 0.5
  chain_start: end
  stall_weight: 30.0
  stall_margin: 0.0
  stall_turn: -45.0
  lr: 0.0005
  assigned_slot: true
actor_output: sigmoid
total_env_steps: 0
eval_episodes: 16
torch_threads: 1
seed: 1
