# Fork of pic_k10_b256 at 30k updates (eval completion 0.75-0.78, a plateau), trained on with
# Adam learning rates 1e-3 instead of 1e-2 (refinement).
# Reward: the paper's r = r_p + alpha r_c (eq. 7-9) plus a training-only bonus of +1 per goal whose
# nearest robot is closer than R (without it training sits on a plateau of robots parked between goals).
# The paper's reward alone: config/train/pic_k10_paper.yaml; the authors' batch: pic_k10_b1024.yaml.
exp_name: pic_k10_lr1e3
robots: 10
critic: pic
num_envs: 32
world: {}                 # lgpf_sim WorldConfig defaults: half_width 3, R 0.15, 75 steps, alpha 1
shape_fraction: 0.5       # half of the goal sets are built-in shapes of lgpf_pattern_synth
coverage_bonus: 1.0
reward_scale: 0.1
batch_size: 256
gamma: 0.95
tau: 0.01
actor_lr: 0.001
critic_lr: 0.001
buffer_size: 300000
learning_starts: 20000
transitions_per_update: 32
total_env_steps: 3000000
eval_every_updates: 1000
eval_episodes: 32
save_every_updates: 1000
seed: 4
init_state: runs/pic_k10_b256/fork30k.pt
init_actor: runs/pic_k10_b256/fork30k.npz
