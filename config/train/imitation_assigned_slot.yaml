# The shipped imitation_claims actor fine-tuned by DAgger to the assigned-goal ORCA teacher on observations whose
# free-goal slot carries the teacher's own assignment goal (imitation.assigned_slot, lgpf_policy.assigned_orca.
# AssignedSlotPolicy), so that the goal the teacher heads for is in what the student reads. Without it
# (config/train/imitation_assigned.yaml) the student cannot tell which goal the teacher picks and gets slower than
# the shipped actor. The checkpoint still declares sensed/4, whose free-goal slot is the nearest free goal: an
# experiment for a successor spec (sensed/5), never shipped as it is. Same block as imitation_assigned.yaml.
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
