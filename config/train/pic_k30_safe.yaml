# PIC at K = 30, fine-tuned on from pic_k30_late (its state at 5k updates, the shipped pic_k30 actor)
# with the collision weight alpha = 3 instead of 1, to bring collisions under the paper's 5.58.
# Adam 1e-3 / 3e-3 as in pic_k30_late; the best checkpoint weighs a collision as 0.01 completion.
exp_name: pic_k30_safe
robots: 30
critic: pic
init_state: runs/pic_k30_late/state.pt
init_actor: pic_k30
num_envs: 32
world: {alpha: 3.0}
shape_fraction: 0.5
coverage_bonus: 1.0
reward_scale: 0.0333
batch_size: 256
gamma: 0.95
tau: 0.01
actor_lr: 0.001
critic_lr: 0.003
buffer_size: 150000
learning_starts: 20000
transitions_per_update: 32
total_env_steps: 3000000
eval_every_updates: 500
eval_episodes: 32
collision_weight: 0.01
save_every_updates: 500
seed: 5
