# imitation_claims fine-tuned on large crowds only (issue 35's K = 1000 formation without the shield): the shipped
# actor, fitted at K = 10 ... 50, collides at K = 1000 on a heart, a star or a T (118 / 1811 / 477 pair-steps an
# episode, benchmarks/results/eval_k1000_shapes.txt) where its teacher, free_goal_orca at this run's margins, collides
# 0 at K = 500 (k1000_crowds_teacher_vs_actor.txt): the student never saw such crowds. The two earlier crowd
# fine-tunes (imitation_claims_crowds, _crowds2; configs in git at ecc0608^) had to keep K = 6 ... 50 too, and traded
# the K = 1000 T and small K for the star and the heart. The claims actor now serves only K >= 51 (K <= 50 has the
# sensed/5 actors), so this run keeps no small K: from the shipped actor (init_actor) on the same teacher and weights
# (imitation_claims.yaml's imitation block), DAgger at K = 200 (4 episodes an iteration), 300 (4), 500 (2) and 1000 (2)
# in arenas at K = 30's density as DAgger-only counts (imitation.robot_counts), half of each K's episodes shapes led by
# the densest (T, star, E, heart: the large K take them in turn, so the K = 500 and 1000 shape episodes are the T, the
# star and the E, the T at K = 1000 drawn as the evaluation draws it), and the run's own K only 50 and 100 (6 episodes
# each: the trainer's vec envs and evaluation, and the K = 51 ... 100 the actor serves). The large K hold ~85 % of the
# samples. 3 iterations of 3 epochs at lr 2e-4, one torch thread. Run with
# `nice -n 10 lgpf-train --config config/train/imitation_claims_crowds_large.yaml --set runs_dir=resume`; the warm
# start is not resumable part-way (a stopped one starts over), the run folder after it is.
# 9.7 CPU-minutes, 24 min wall under nice -n 10 on the shared 2-core machine. Measured against the shipped actor on
# the same episodes (benchmarks/results/eval_imitation_claims_crowds_large.txt): K = 1000 at K = 30's density, 300 s,
# no shield, heart / star / T 0.995 / 0.998 / 0.934 completion with 95 / 247 / 410 collision pair-steps (shipped
# 0.997 / 0.999 / 0.999 with 97 / 1791 / 535): the star's collisions cut 7x, but the T left unformed, as by both
# earlier crowd runs, and the teacher itself forms the K = 1000 T only to 0.987 in 300 s with 107 pair-steps; K = 60
# ... 200 no worse anywhere measured, K = 200 0 collisions (shipped 0.80). Not shipped; issue 35's target not met.
exp_name: imitation_claims_crowds_large
init_actor: imitation_claims
robot_counts: [50, 100]
density_robots: 30
critic: pic
world: {observation: sensed_claims, sensing_radius: 4.0, alpha: 2.0}
shape_fraction: 0.5
shapes: [T, star, E, heart, L, cross, arrow, triangle, drop, circle, square, pentagon, A, hexagon, spiral, S, M, X,
         ellipse, O, "8", Z, line, rectangle]
imitation:
  teacher: free_goal_orca
  iterations: 3
  episodes: 6
  robot_counts: [200, 300, 500, 1000]
  episodes_at: {200: 4, 300: 4, 500: 2, 1000: 2}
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
buffer_size: 1000   # no MADDPG phase: the default 300k transitions' buffers at K = 50 and 100 held 9 GB resident
eval_episodes: 16
torch_threads: 1
seed: 14
