# imitation_assigned_slot's recipe (the shipped imitation_claims actor DAgger-tuned to the assigned-goal ORCA teacher
# on observations whose free-goal slot carries the teacher's own assignment goal) with the steps where the robot
# moves weighted (imitation.moving_weight). At the 60 s shapes at K = 30 the slot run's student collided 0.50 per
# episode where its teacher collides 0: every contact came in the first 8-15 steps, in the rush to the goals, where
# the student's offset missed the teacher's by 0.32 on average (0.01 on the seated robots), while those moving
# robot-steps are ~2-5 % of the samples and close_weight cannot pick them out at dense shapes (99 % of robot-steps
# there have a robot within 4 R): benchmarks/results/assigned_collisions_29.txt.
# Measured: 0.60 collisions per episode there (moving_weight 100: 0.85): no better (eval_assigned_recipes_29.txt).
exp_name: imitation_assigned_moving
init_actor: imitation_claims
robot_counts: [10, 20, 30, 50]
density_robots: 30
critic: pic
world: {observation: sensed_claims, sensing_radius: 4.0, alpha: 2.0}
shape_fraction: 0.5
imitation:
  teacher: assigned_orca
  iterations: 6
  episodes: 8
  steps: 400
  epochs: 4
  close_weight: 5.0
  moving_weight: 30.0
  margin: 0.3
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
