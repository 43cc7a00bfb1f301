# PIC at K = 20, fine-tuned from the shipped pic_k20 actor (the critics of its run were not kept): a fresh
# PIC critic first learns that actor's Q for 12 000 updates with the actor held (critic_warmup_updates),
# then both train at alpha = 5, since sampled collisions at K = 20 sat at the paper's 0.95 (1.05 on seed 0,
# 0.55 on seed 77). A warm-up of 3000 updates and actor lr 5e-4 was tried first: the actor collapsed
# within 500 updates of the end of the warm-up (completion 0.93 -> 0.05), so a longer warm-up and a gentler
# actor step (1e-4). The best checkpoint weighs a collision as 0.04 completion, chosen on 64 evaluation
# episodes; the first evaluations score the shipped actor itself, so "best" is only replaced by an actor
# that beats it.
exp_name: pic_k20_ft
robots: 20
critic: pic
init_actor: pic_k20
critic_warmup_updates: 12000
num_envs: 32
world: {alpha: 5.0}
shape_fraction: 0.5
coverage_bonus: 1.0
reward_scale: 0.05
batch_size: 256
gamma: 0.95
tau: 0.01
actor_lr: 0.0001
critic_lr: 0.003
buffer_size: 200000
learning_starts: 20000
transitions_per_update: 32
total_env_steps: 3000000
eval_every_updates: 500
eval_episodes: 64
collision_weight: 0.04
save_every_updates: 500
max_cpu_minutes: 55
seed: 8
