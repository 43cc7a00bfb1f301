# PIC at K = 20, forked from pic_k20_safe (its critic at 18.5k updates, its best actor at 10k: 0.937
# completion / 1.42 collisions sampled on 100 held-out episodes) with the collision weight alpha = 5,
# since collisions stayed above the paper's 0.95 at alpha = 3; a collision weighs 0.04 completion.
exp_name: pic_k20_safe5
robots: 20
critic: pic
init_state: runs/pic_k20_safe/fork_a5.pt
init_actor: runs/pic_k20_safe/fork_a5.npz
num_envs: 32
world: {alpha: 5.0}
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
collision_weight: 0.04
save_every_updates: 500
seed: 7
