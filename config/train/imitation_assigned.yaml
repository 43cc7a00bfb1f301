# The shipped imitation_claims actor fine-tuned by DAgger to the assigned-goal ORCA teacher (issue 29;
# lgpf_policy.assigned_orca: each robot heads for its goal of the optimal assignment among itself and the robots it
# senses, instead of the nearest free goal). The teacher alone takes 1.2-1.8x CAPT's time to formation on Table I
# where free-goal ORCA takes 2.1-4.5x (benchmarks/results/teacher_assignment_29.txt). The student reads the same
# sensed/4 observation as the shipped actor, whose free-goal slot is still the nearest free goal: the teacher's goal
# is among its 5 nearest goal slots in 98% of the off-goal steps, but which of them is not in the observation.
# imitation_claims.yaml's imitation block with the assigned_orca teacher, starting from the shipped actor
# (init_actor), 6 iterations of 8 episodes of 400 steps, lr 5e-4 (2.9 CPU-minutes). It copies none of the teacher's
# time: the DAgger loss rises from 0.042 to 0.073 over the iterations, and on Table I (30 episodes, seed 4242) the
# student takes 47.0 / 58.9 / 65.4 steps at completion 0.983 / 0.978 / 0.970 where the shipped actor takes 32.1 /
# 38.4 / 49.5 at 1.000 / 1.000 / 0.994 (benchmarks/results/teacher_assignment_29.txt). Not shipped; the run is
# resume/imitation_assigned. With the teacher's goal in the free-goal slot: imitation_assigned_slot.yaml.
exp_name: imitation_assigned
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
actor_output: sigmoid
total_env_steps: 0
eval_episodes: 16
torch_threads: 1
seed: 1
