# PIC fine-tuned at K = 30 robots from the K = 10 run at 33k updates (its actor, and the
# critic of its state.pt snapshot):
# dense swarms need training at higher K (a K = 10 actor collides more at K = 30). Same reward as
# pic_k10_b256.yaml (paper's r_p + alpha r_c + training-only +1 per covered goal); reward_scale 1/K, as at K = 10,
# keeps Q on the scale the K = 10 critic learned.
exp_name: pic_k30
robots: 30
critic: pic
init_state: runs/pic_k10_b256/fork33k.pt
init_actor: runs/pic_k10_b256/fork33k.npz
num_envs: 32
world: {}
shape_fraction: 0.5
coverage_bonus: 1.0
reward_scale: 0.0333
batch_size: 256
gamma: 0.95
tau: 0.01
actor_lr: 0.01
critic_lr: 0.01
buffer_size: 150000
learning_starts: 20000
transitions_per_update: 32
total_env_steps: 3000000
eval_every_updates: 500
eval_episodes: 32
save_every_updates: 500
seed: 2
