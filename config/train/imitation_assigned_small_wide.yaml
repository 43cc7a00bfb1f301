# imitation_assigned fine-tuned for small swarms: the shipped sensed/5 actor, fitted at K = 10, 20, 30 and 50 only,
# stalls at K = 2 to 6 (benchmarks/results/eval_imitation_assigned_other_k.txt). This run goes on from that actor's
# run (resume/imitation_assigned_wide/best.npz: the same weights under the sensed/4 stamp this world checks, so the
# DAgger observations' free-goal slot carries the assignment's goal as sensed/5's does) with DAgger on its recipe's
# teacher and weights (imitation_assigned_wide.yaml's imitation block), K = 1 ... 8 added to K = 10, 20, 30 and 50,
# 4 iterations of 12 episodes per K, sensing radius 8 as the actor it starts from. It serves K <= 6 only
# (serves_robots; benchmarks/results/eval_sensing_8m.txt). Without K = 1 in the mix a lone robot reached its goal in
# 5 of 20 episodes. 3.4 CPU-minutes; the run: resume/imitation_assigned_small_wide/ (run as
# imitation_assigned_small_wide_k1; the shipped weights are its latest.npz, the imitated actor: the run stopped in
# its closing evaluation, which could not average K = 1's undefined inter-agent distance, fixed since).
exp_name: imitation_assigned_small_wide
init_actor: resume/imitation_assigned_wide/best.npz
robot_counts: [1, 2, 3, 4, 5, 6, 7, 8, 10, 20, 30, 50]
density_robots: 30
critic: pic
world: {observation: sensed_claims, sensing_radius: 8.0, alpha: 2.0}
shape_fraction: 0.5
imitation:
  teacher: assigned_orca
  iterations: 4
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
seed: 11
