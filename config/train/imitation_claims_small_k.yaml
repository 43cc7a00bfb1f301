# imitation_claims fine-tuned for small swarms (issue 29's small-K defect; not shipped): the shipped actor, fitted at
# K = 10, 20, 30 and 50 only, stalls at K = 2 to 5 (lgpf-eval seed 4242, 600-step square / triangle / L at K = 3 / 4 /
# 5: completion 0.500 / 0.750 / 0.927, where its teacher free_goal_orca completes 1.000 on the same episodes). With a
# few robots a robot senses none or one other, and at K < k_nearest its goal slots end in empty ones: states it had
# never been shown. This run goes on from that actor (init_actor: imitation_claims as at commit a143441) with DAgger
# on the same teacher and weights (config/train/imitation_claims.yaml's imitation block), K = 2 ... 8 added to K =
# 10, 20 and 30 (K = 50 left out for time: it was a third of the samples), 4 iterations of 3 epochs at lr 2e-4:
# 5.5 CPU-minutes. It forms every small-K episode measured (1.000 at K = 2 ... 9) but is 1-3 steps slower at K = 20
# and 30 in Table I with 4 collision steps in 100 episodes where the shipped actor has 1, so it was not shipped
# (benchmarks/results/eval_small_k_after.txt, run B). The run: resume/imitation_claims_small_k/ (run under exp_name
# imitation_claims_small_k_lr2; copy the folder to runs/imitation_claims_small_k to go on from it).
exp_name: imitation_claims_small_k
init_actor: imitation_claims
robot_counts: [2, 3, 4, 5, 6, 8, 10, 20, 30]
density_robots: 30
critic: pic
world: {observation: sensed_claims, sensing_radius: 4.0, alpha: 2.0}
shape_fraction: 0.5
imitation:
  teacher: free_goal_orca
  iterations: 4
  episodes: 12
  steps: 600
  epochs: 3
  close_weight: 5.0
  margin: 0.3
  chain_fraction: 0.5
  chain_start: end
  stall_weight: 30.0
  stall_margin: 0.0
  stall_turn: -45.0
  lr: 0.0002
actor_output: sigmoid
total_env_steps: 0
eval_episodes: 16
torch_threads: 2
seed: 11
