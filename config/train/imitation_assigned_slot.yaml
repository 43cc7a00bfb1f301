# The shipped imitation_claims actor fine-tuned by DAgger to the assigned-goal ORCA teacher on observations whose
# free-goal slot carries the teacher's own assignment goal (imitation.assigned_slot, lgpf_policy.assigned_orca.
# AssignedSlotPolicy), so that the goal the teacher heads for is in what the student reads. Without it
# (config/train/imitation_assigned.yaml) the student cannot tell which goal the teacher picks and gets slower than
# the shipped actor. The run's checkpoint declares sensed/4 (the config names the sensed/4 world it rewrites), but
# what the student reads is sensed/5 (observation_kinds' sensed_assigned): its best.npz, weights unchanged, was the
# shipped imitation_assigned, re-stamped sensed/5 by benchmarks/restamp_checkpoint.py (sensed/5 declares keep 0.5,
# measured better on the 60 s shapes than the 0.2 this run's teacher used: benchmarks/results/eval_imitation_assigned.txt),
# until imitation_assigned_margin_moving_more.yaml's student replaced it: this one collides in the rush to the goals
# at the K = 30 shapes (benchmarks/results/assigned_collisions_29.txt).
# Same block as imitation_assigned.yaml.
# Measured (4.1 CPU-minutes; DAgger loss 0.006-0.007, where imitation_assigned's rose to 0.073; lgpf-eval
# --controllers imitation_claims_assigned --checkpoint imitation_claims_assigned=runs/imitation_assigned_slot/best.npz):
# Table I, 100 episodes, seed 4242: 1.28 / 1.63 / 1.95x CAPT's time at K = 10 / 20 / 30, completion 0.999 / 0.999 /
# 1.000, collisions 0.01 / 0.00 / 0.03; 60 s shapes (20 episodes): completion 1.000, collisions 0.00 / 0.00 / 0.60
# (the shipped actor 0.00 / 0.05 / 0.05). The run: resume/imitation_assigned_slot.
exp_name: imitation_assigned_slot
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
