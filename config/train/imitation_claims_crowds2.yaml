# imitation_claims fine-tuned on converging crowds, second try (issue 35's K = 1000 formation). The first
# (imitation_claims_crowds.yaml) cut the K = 500 star's collisions 198 -> 6 and the K = 1000 star's 1811 -> 444, but
# collided more on the K = 1000 T (477 -> 759: the T's lanes, 3.19 R apart, are denser than the shapes its K = 200 /
# 400 episodes led with) and regressed at K = 6 (shapes 0.944 against 1.000) and K = 20, which it had left out of
# or thinned in its mix (eval_imitation_claims_crowds.txt). This run, from the shipped actor (init_actor) on the
# same teacher and weights (imitation_claims.yaml's imitation block): the shape list led by the densest fills and
# lanes (the large K take them in turn: K = 300 and 400 one an iteration, star, T, E; K = 200 two, the first 6; the
# T at K = 300 / 400 is drawn 3.0 / 3.1 R apart, as at K = 1000), K = 200 (4 episodes an iteration), 300 (2) and 400 (2)
# in arenas at K = 30's density as DAgger-only counts (imitation.robot_counts), and K = 6 and 8 in the run's counts
# with 36 episodes an iteration each (12 for K = 10 ... 50), so small K keep about an eighth of the samples.
# 3 iterations of 3 epochs at lr 2e-4, one torch thread: 5.7 CPU-minutes, 12.5 min wall under nice -n 19 on the
# shared 2-core machine (a first try of 4 iterations with torch_threads 2 spent 20 CPU-minutes and 54 min wall on its
# first 2 and was stopped). Run with --set runs_dir=resume; the run is resume/imitation_claims_crowds2/ (not shipped).
exp_name: imitation_claims_crowds2
init_actor: imitation_claims
robot_counts: [6, 8, 10, 20, 30, 50]
density_robots: 30
critic: pic
world: {observation: sensed_claims, sensing_radius: 4.0, alpha: 2.0}
shape_fraction: 0.5
shapes: [star, T, E, heart, L, cross, arrow, triangle, drop, circle, square, pentagon, A, hexagon, spiral, S, M, X,
         ellipse, O, "8", Z, line, rectangle]
imitation:
  teacher: free_goal_orca
  iterations: 3
  episodes: 12
  robot_counts: [200, 300, 400]
  episodes_at: {6: 36, 8: 36, 200: 4, 300: 2, 400: 2}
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
torch_threads: 1
seed: 13
