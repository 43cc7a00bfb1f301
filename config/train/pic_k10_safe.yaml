# PIC at K = 10, fine-tuned from the end of the shipped run (pic_k10_b256: critic at 93k updates, its best
# actor at 85k) with the collision weight alpha = 3 instead of 1, to bring collisions under the paper's 0.90.
# Gentle Adam rates (1e-3 / 3e-3: lr 1e-2 fine-tunes lost completion); the best checkpoint weighs a
# collision as 0.05 completion (0.02 in the base run).
exp_name: pic_k10_safe
robots: 10
critic: pic
init_state: runs/pic_k10_b256/state.pt
init_actor: runs/pic_k10_b256/best.npz
num_envs: 32
world: {alpha: 3.0}      # collision weight alpha of r = r_p + alpha r_c (WorldConfig default 1)
shape_fraction: 0.5
coverage_bonus: 1.0
reward_scale: 0.1
batch_size: 256
gamma: 0.95
tau: 0.01
actor_lr: 0.001
critic_lr: 0.003
buffer_size: 300000
learning_starts: 20000
transitions_per_update: 32
total_env_steps: 3000000
eval_every_updates: 1000
eval_episodes: 48
collision_weight: 0.05
save_every_updates: 1000
seed: 4
