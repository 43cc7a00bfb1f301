# PIC at K = 20, fine-tuned from the collision-weighted K = 10 fine-tune (pic_k10_safe: its critic at 13k
# updates, its best actor at 11k) with the same collision weight alpha = 3, to bring collisions under
# the paper's 0.95. Adam 1e-3 / 3e-3 as in the other fine-tunes; reward_scale 1/K; the best checkpoint
# weighs a collision as 0.02 completion.
exp_name: pic_k20_safe
robots: 20
critic: pic
init_state: runs/pic_k10_safe/fork13k.pt
init_actor: runs/pic_k10_safe/fork_best11k.npz
num_envs: 32
world: {alpha: 3.0}
shape_fraction: 0.5
coverage_bonus: 1.0
reward_scale: 0.05
batch_size: 256
gamma: 0.95
tau: 0.01
actor_lr: 0.001
critic_lr: 0.003
buffer_size: 200000
learning_starts: 20000
transitions_per_update: 32
total_env_steps: 3000000
eval_every_updates: 500
eval_episodes: 32
collision_weight: 0.02
save_every_updates: 500
seed: 6
