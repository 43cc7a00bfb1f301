# The recipe of the shipped imitation_assigned (sensed/5, sensing radius 8): the shipped imitation_claims actor
# DAgger-tuned to the assigned-goal ORCA teacher on observations whose free-goal slot carries the teacher's own
# neighbourhood assignment goal, every robot sensing the others within 8 m (the deployed arena is 6 m square, so
# nearly every robot senses every other). At 4 m (this recipe's first version, in git before the sensing radius
# became 8) two robots at the edge of each other's range switched goals each time they came in and out of it: the
# assignment's slot followed straight without any avoidance took as long as the actor did, 22.9 steps at K = 30
# against CAPT's 11.0, and at 8 m it takes 15.4 (benchmarks/results/eval_sensing_8m.txt). The teacher keeps robots
# 2 R (1 + 0.5) apart, the steps where the robot moves weigh 30 more (moving_weight), DAgger episodes are 150 steps
# and 8 iterations of 12 episodes per K (each choice measured in benchmarks/results/eval_assigned_recipes_29.txt).
# The warm start reads imitation_claims' weights with the wider sensing radius (train.initial_weights allows it).
# 5.2 CPU-minutes; runs of seeds 1 / 2 / 3 in resume/imitation_assigned_wide{,_seed2,_seed3} (the shipped actor is
# seed 1, re-stamped sensed/5 by benchmarks/restamp_checkpoint.py: the slots are sensed/4's).
exp_name: imitation_assigned_wide
init_actor: imitation_claims
robot_counts: [10, 20, 30, 50]
density_robots: 30
critic: pic
world: {observation: sensed_claims, sensing_radius: 8.0, alpha: 2.0}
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
