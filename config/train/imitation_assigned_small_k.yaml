# imitation_assigned fine-tuned for small swarms (issue 29's small-K defect, as imitation_claims_small_k.yaml did for
# imitation_claims): the shipped sensed/5 actor, fitted at K = 10, 20, 30 and 50 only, stalls at K = 2 to 6
# (benchmarks/results/eval_imitation_assigned_other_k.txt: 600-step square / triangle / L completion 0.367 / 0.344 /
# 0.583 / 0.873 / 0.950 at K = 2 / 3 / 4 / 5 / 6). This run goes on from that actor with DAgger on its recipe's
# teacher and weights (config/train/imitation_assigned_margin_moving_more.yaml's imitation block, its lr 5e-4), K =
# 2 ... 8 added to K = 10, 20, 30 and 50, 4 iterations of 12 episodes per K: 5.0 CPU-minutes. init_actor is the
# shipped actor's run's best.npz: the same weights as data/checkpoints/imitation_assigned under the sensed/4 stamp that
# this world (sensed_claims with imitation.assigned_slot) checks, so the DAgger observations' free-goal slot carries
# the assignment's goal as sensed/5's does; benchmarks/restamp_checkpoint.py ships the result with the sensed/5 spec.
# It forms every 600-step shape episode at K = 2 ... 8 with no collision, but at K = 30 it is slower than the shipped
# actor (Table I 2.03x CAPT's time, over the 2.0x target; 60 s shapes 44.2 steps against 25.1), so it serves small K
# only; lr 2e-4 (run kept in resume/imitation_assigned_small_k_lr2/) keeps K = 30's time but collides there
# (benchmarks/results/eval_assigned_small_k.txt). The run: resume/imitation_assigned_small_k/ (run under exp_name
# imitation_assigned_small_k_lr5; copy the folder to runs/imitation_assigned_small_k to go on from it).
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
  lr: 0.0005
  assigned_slot: true
actor_output: sigmoid
total_env_steps: 0
eval_episodes: 16
torch_threads: 1
seed: 11
