# imitation_assigned_slot's actor (resume/imitation_assigned_slot/best.npz) fine-tuned once more on the same
# observation (the teacher's goal in the free-goal slot), with approach_weight 10 (steps where a sensed robot would
# come within 2 R in 1 s on the present velocities weigh 10 more): that actor forms the 60 s shapes at 1.000 but with
# 0.60 collisions at K = 30, where its teacher has none. 4 iterations; the rest as imitation_assigned_slot.yaml.
# An experiment for a successor spec, never shipped as it is. Measured (4.7 CPU-minutes): worse, 0.85 collisions on
# the K = 30 60 s shapes (20 episodes) instead of 0.60, time to formation 26.1 steps; the run:
# resume/imitation_assigned_slot_approach.
exp_name: imitation_assigned_slot_approach
init_actor: resume/imitation_assigned_slot/best.npz
robot_counts: [10, 20, 30, 50]
density_robots: 30
critic: pic
world: {observation: sensed_claims, sensing_radius: 4.0, alpha: 2.0}
shape_fraction: 0.5
imitation:
  teacher: assigned_orca
  iterations: 4
  episodes: 8
  steps: 400
  epochs: 4
  close_weight: 5.0
  margin: 0.3
  chain_fraction: 0.5
  chain_start: end
  stall_weight: 30.0
  stall_margin: 0.0
  stall_turn: -45.0
  lr: 0.0005
  assigned_slot: true
  approach_weight: 10.0
  approach_horizon: 1.0
actor_output: sigmoid
total_env_steps: 0
eval_episodes: 16
torch_threads: 1
seed: 1
