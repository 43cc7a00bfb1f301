# imitation + MADDPG/PIC (issue 29): MADDPG with the PIC critic, fine-tuning the shipped imitation_assigned actor
# (sensed/5, 8 m sensing) at K = 10, 20 and 30. The actor loss is TD3+BC's form, -Q / mean|Q| + w |u - u_imitated|^2,
# with w = close_anchor_weight 20 where a sensed robot is closer than 4 R (imitation.close) and anchor_weight 0.2
# elsewhere, so the actor stays the imitated one near others and follows the critic in open travel and arrival.
# The reward is the paper's (eq. 7-9) with the collision weight alpha 5 plus the training-only bonus per covered
# goal; the critic first learns the imitated actor's Q alone (actor_delay_updates).
# What makes the critic's action gradient usable (benchmarks/critic_action_gradient.py; figures in
# benchmarks/results/eval_imitation_pic.txt):
# - action_noise 0.3 with explore_noise 0: the imitated actor's outputs are saturated in open travel, where logit
#   noise does not move them, so the collected action was a function of the state and the critic's gradient
#   along "toward the goal" came out of that correlation (negative at 0.3 logit noise); Gaussian noise on each
#   action value varies the action everywhere;
# - pic_layers mean: the authors' division of each PIC layer by N scales its features as 1/N^2, and one critic
#   over K = 10 / 20 / 30 fits the K of each minibatch differently (Q swinging 4 -> 30 between minibatches);
# - logit_reg 0: MADDPG's regulariser pulls the saturated logits toward 0, a slower actor;
# - deterministic_targets: the critic learns the Q of the deterministic actor that is evaluated and deployed.
# With them the critic says "push on toward the goal" at 99-100 % of robot-steps beyond 0.3 m, and the actor's
# training evaluation goes below its start after 5500 updates. The best checkpoint maximizes completion
# - 2 collisions - time to formation / 75 on the training evaluation (16 episodes per K): one step is worth 0.0133,
# one collision per 50 episodes 0.04, so collisions are not traded for time.
exp_name: imitation_pic
init_actor: imitation_assigned
actor_output: sigmoid
robot_counts: [10, 20, 30]
density_robots: 30
critic: pic
pic_layers: mean
num_envs: 32
world: {observation: sensed_assigned, sensing_radius: 8.0, alpha: 5.0}
shape_fraction: 0.5
coverage_bonus: 1.0
reward_scale: 1.0
reward_per_robot: true
actor_delay_updates: 3000
anchor_weight: 0.2
close_anchor_weight: 20.0
logit_reg: 0.0
explore_noise: 0.0
action_noise: 0.3
deterministic_targets: true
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
max_cpu_minutes: 30
torch_threads: 1
seed: 1
