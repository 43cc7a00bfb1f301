# imitation_assigned_slot's recipe with the teacher keeping robots 2 R (1 + 0.5) apart instead of 2 R (1 + 0.3), and
# 150-step DAgger episodes instead of 400: the slot run's student collides on the 60 s shapes at K = 30 in the rush
# to the goals, where it smooths its teacher's late, hard braking (benchmarks/results/assigned_collisions_29.txt);
# weighing those steps more (imitation_assigned_moving.yaml, moving_weight 30 / 100) did not help (0.60 / 0.85 per
# episode). A wider teacher margin leaves the smoothed student clear; shorter episodes make the rush a larger share
# of the samples (and the run faster).
exp_name: imitation_assigned_margin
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
  steps: 150
  epochs: 4
  close_weight: 5.0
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
