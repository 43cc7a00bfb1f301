# PIC fine-tuned at K = 20 from the late K = 10 run (pic_k10_b256: its best actor at 63k updates and
# its critic at 74k), gentler than pic_k20.yaml: Adam lr 1e-3 (actor) and 3e-3 (critic); the lr 1e-2
# fine-tunes lost K = 10 completion. Same reward; reward_scale 1/K.
exp_name: pic_k20_late
robots: 20
critic: pic
init_state: runs/pic_k10_b256/fork_late.pt
init_actor: runs/pic_k10_b256/fork_late.npz
num_envs: 32
world: {}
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
save_every_updates: 500
seed: 2
