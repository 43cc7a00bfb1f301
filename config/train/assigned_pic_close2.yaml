# imitation + MADDPG/PIC on sensed/5 (issue 29), the middle between assigned_pic.yaml (anchor 0.5 everywhere: gained
# time where robots are close and paid for it in collisions) and assigned_pic_close_anchor.yaml (close anchor 20: kept
# the collisions, gained nothing). Where the time goes (benchmarks/formation_time_breakdown.py, 30 episodes, seed 4242):
# imitation_assigned's last robot drives off its goal at 0.80 / 0.71 / 0.64 of full speed at K = 10 / 20 / 30 (CAPT's
# 0.72 / 0.64 / 0.66) but its path is 1.18 / 1.24 / 1.48 x the straight line (CAPT's 0.97 / 0.96 / 0.96), so what the
# RL stage can gain is in the detours near other robots. Here the close anchor is moderate (close_anchor_weight 2,
# anchor_weight 0.2 elsewhere), the training reward weighs collisions 3x the earlier runs' (world alpha 15) so the critic
# itself discourages them, and the actor's learning rate is 5x theirs (5e-4) so it leaves its start within the budget.
# It starts from the PIC critic of assigned_pic_close_anchor (init_state: a copy of resume/assigned_pic_close_anchor/
# state.pt, 5160 updates with alpha 5; the actor is imitation_assigned again: init_actor), and the actor follows after
# 500 critic-only updates on its own replay (the critic re-learns the collision weight first). Best checkpoint as there:
# completion - 2 collisions - 1.0 time to formation / 75 on the training evaluation (16 episodes per K).
# Measured (benchmarks/results/eval_assigned_pic_close2.txt): stopped by its budget at 8068 updates, 22.0 CPU-minutes
# (run in resume/assigned_pic_close2). The actor left its start (anchor drift up to 1.7e-2, 10x the close-anchor run's)
# with no collision on the training evaluation, but not faster; its best (7500 updates) is slower than its start on the
# same episodes: Table I 19.53 / 21.42 / 20.74 steps, collisions 0.02 / 0.00 / 0.00 (start 19.34 / 20.91 / 20.65, 0.01 /
# 0.01 / 0.00); the 60 s shapes at K = 30 28.95 steps, 0.10 collisions (start 25.05, 0.00). The same with alpha 5
# (--set) gained nothing either. Not shipped.
exp_name: assigned_pic_close2
init_state: runs/assigned_pic_close2/critic_from.pt
init_actor: imitation_assigned
actor_output: sigmoid
robot_counts: [10, 20, 30]
density_robots: 30
critic: pic
num_envs: 32
world: {observation: sensed_assigned, sensing_radius: 4.0, alpha: 15.0}
shape_fraction: 0.5
coverage_bonus: 1.0
reward_scale: 1.0
reward_per_robot: true
actor_delay_updates: 500
anchor_weight: 0.2
close_anchor_weight: 2.0
batch_size: 256
gamma: 0.95
tau: 0.01
actor_lr: 0.0005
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
