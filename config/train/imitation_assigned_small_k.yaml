# imitation_assigned fine-tuned for small swarms (issue 29's small-K defect, as imitation_claims_small_k.yaml did for
# imitation_claims): the shipped sensed/5 actor, fitted at K = 10, 20, 30 and 50 only, stalls at K = 2 to 5
# (benchmarks/results/eval_imitation_assigned_other_k.txt: 600-step square / triangle / L completion 0.367 / 0.344 /
# 0.583 / 0.873 at K = 2 / 3 / 4 / 5, 0.950 at K = 6). This run goes on from that actor with DAgger on its recipe's
# teacher and weights (config/train/imitation_assigned_margin_moving_more.yaml's imitation block), K = 2 ... 8 added
# to K = 10, 20, 30 and 50, 4 iterations of 4 epochs at lr 2e-4 (the recipe's was 5e-4). init_actor is the shipped
# actor's run's best.npz: the same weights as data/checkpoints/imitation_assigned under the sensed/4 stamp that this
# world (sensed_claims with imitation.assigned_slot) checks, so the DAgger observations' free-goal slot carries the
# assignment's goal as sensed/5's does; benchmarks/restamp_checkpoint.py ships the result with the sensed/5 spec.
exp_name: imitation_assigned_small_k
init_actor: resume/imitation_assigned_margin_moving_more/best.npz
robot_counts: [2, 3, 4, 5, 6, 7, 8, 10, 20, 30, 50]
density_robots: 30
critic: pic
world: {observation: sensed_claims, sensing_radius: 4.0, alpha: 2.0}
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
  lr: 0.0002
  assigned_slot: true
actor_output: sigmoid
total_env_steps: 0
eval_episodes: 16
torch_threads: 1
seed: 11
