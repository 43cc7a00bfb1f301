# imitation_claims fine-tuned on converging crowds (issue 35's K = 1000 formation): the shipped actor, fitted at
# K = 10 ... 50 on random goals and shapes in arenas those K fill, collides at K = 1000 on a heart, a star or a T
# (118 / 1811 / 477 pair-steps an episode, 70-75 % in the first 30 s: hundreds of robots start in the corners a
# shape leaves empty and move in at once, benchmarks/results/eval_k1000_shapes.txt). Its teacher does not: on the
# same K = 500 star (benchmarks/k1000_collision_breakdown.py "a star" 600 --robots 500 --controller teacher)
# free_goal_orca at this run's margins collides 0 pair-steps in 60 s where the actor collides 198. So the actor is
# shown such crowds: DAgger on the same teacher and weights (imitation_claims.yaml's imitation block) from the shipped
# actor (init_actor), K = 200 (4 episodes an iteration) and 400 (2) in arenas at K = 30's density added to K = 10,
# 20, 30 and 50 (12 each) as DAgger-only counts (imitation.robot_counts: their vec envs' dense per-pair arrays took
# 15 GB before the first episode; the evaluations stay at K = 10 ... 50), the shape list led by shapes that leave the arena's corners and gaps empty (the large K
# get the first 8 in turn: 2 shape episodes an iteration at K = 200, 1 at K = 400), 4 iterations of 3 epochs at
# lr 2e-4 (as imitation_claims_small_k.yaml). Run with --set runs_dir=resume; the warm start is not resumable part-way
# (a stopped one starts over), the run folder after it is. 16.5 CPU-minutes; the run is resume/imitation_claims_crowds/
# (not shipped). On the K = 500 star it collides 6 pair-steps in 60 s instead of 198 (k1000_crowds_teacher_vs_actor.txt);
# it is worse than the shipped actor at K = 20 in Table I and at K = 6 (shapes 0.944 against 1.000;
# eval_imitation_claims_crowds.txt), K = 6 and 8 having been left out of the mix.
exp_name: imitation_claims_crowds
init_actor: imitation_claims
robot_counts: [10, 20, 30, 50]
density_robots: 30
critic: pic
world: {observation: sensed_claims, sensing_radius: 4.0, alpha: 2.0}
shape_fraction: 0.5
shapes: [star, heart, T, cross, triangle, arrow, drop, circle, E, square, pentagon, L, A, hexagon, spiral, S, M, X,
         ellipse, O, "8", Z, line, rectangle]
imitation:
  teacher: free_goal_orca
  iterations: 4
  episodes: 12
  robot_counts: [200, 400]
  episodes_at: {200: 4, 400: 2}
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
seed: 12
