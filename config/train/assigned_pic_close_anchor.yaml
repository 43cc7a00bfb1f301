# imitation + MADDPG/PIC on sensed/5 with a per-sample anchor (issue 29): MADDPG with the paper's PIC critic,
# fine-tuning the shipped imitation_assigned actor (sensed/5, sensing radius 4.0) at K = 10, 20 and 30, as
# the retired assigned_pic.yaml did (in git history), but anchored per robot-step: where a sensed robot is closer than 4 R (imitation.close, the
# steps the imitation's close_weight weighs) the anchor weighs close_anchor_weight 20, elsewhere anchor_weight 0.2.
# Both earlier fine-tunes (claims_pic, assigned_pic) gained time in open travel and lost collisions where robots are
# close; here the actor stays the imitated one near others and follows the critic in open travel. The reward is the
# paper's (eq. 7-9) with the collision weight alpha 5 plus the training-only bonus per covered goal; the critic
# first learns the imitated actor's Q (actor_delay_updates). The best checkpoint maximizes completion - 2 collisions
# - 1.0 time to formation / 75 on the training evaluation (16 episodes per K): one step of time is worth 0.0133,
# one collision per 50 episodes 0.04, so collisions are not traded for time.
# Measured (benchmarks/results/eval_assigned_pic_close_anchor.txt): stopped at 5160 updates, 13.9 CPU-minutes (run in
# resume/assigned_pic_close_anchor); its best (3000 updates) keeps its start's completion and collisions on the same
# episodes but not its time: Table I 19.30 / 20.55 / 20.70 steps, collisions 0.01 / 0.01 / 0.00 (start 19.34 / 20.91 /
# 20.65, 0.01 / 0.01 / 0.00); the 60 s shapes at K = 30 25.15 steps, 0.00 collisions (start 25.05, 0.00). Not shipped.
# Since the shipped imitation_assigned senses 8 m (imitation_assigned_wide.yaml) this config fine-tunes that actor at
# 8 m; the figures above and the run folder resume/assigned_pic_close_anchor are the 4 m actor's, before.
# From the 8 m actor (benchmarks/results/eval_assigned_pic_8m.txt): 22 CPU-minutes, the training evaluation 13.10 ->
# 13.15-13.25 from the first actor update on; its best is its start (run: resume/assigned_pic_wide, exp_name
# assigned_pic_wide). Not shipped.
exp_name: assigned_pic_close_anchor
init_actor: imitation_assigned
actor_output: sigmoid
robot_counts: [10, 20, 30]
density_robots: 30
critic: pic
num_envs: 32
world: {observation: sensed_assigned, sensing_radius: 8.0, alpha: 5.0}
shape_fraction: 0.5
coverage_bonus: 1.0
reward_scale: 1.0
reward_per_robot: true
actor_delay_updates: 1500
anchor_weight: 0.2
close_anchor_weight: 20.0
batch_size: 256
gamma: 0.95
tau: 0.01
actor_lr: 0.0001
critic_lr: 0.001
buffer_size: 300000
learning_starts: 20000
transitions_per_update: 32
total_env_steps: 20000000
eval_every_updates: 500
eval_episodes: 16
collision_weight: 2.0
time_weight: 1.0
save_every_updates: 250
max_cpu_minutes: 22
torch_threads: 1
seed: 1
