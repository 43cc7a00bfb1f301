# The shipped imitation_memory actor (issue 15): one actor for K = 10 ... 100 on the sensed_memory observation
# (spec sensed/3: sensed/2, where a goal the robot saw held stays known held until it sees it free;
# lgpf_sim.world.observation.WorldObserver), sensing radius 4.0, fitted by DAgger to free_goal_orca on the same
# remembering observation. The recipe of imitation_sensed.yaml (see its comments) with two changes:
# world.observation sensed_memory: a robot searching for a free goal beyond what it senses does not turn back to
# goals it saw taken (without it a robot outside the ring of a circle at K = 30 circled; the actor at K = 100 in the
# grown arena left 3 % of the goals empty);
# imitation_stall_turn -45: where a robot has stalled (sensed_observation.stalled) the teacher's preferred velocity
# turns 45 degrees clockwise, so it slides along seated neighbours and round them instead of pressing at them with
# offsets of ~0.1 that the fit turns into standing still (the L's two-column stem held 13 of the 19 offline-soak
# misses of the remembering actor without the turn; with it 150 of 150 formed).
# The shipped actor is seed 1 (benchmarks/results/eval_imitation_memory.txt).
exp_name: imitation_memory
robot_counts: [10, 20, 30, 50]
density_robots: 30
critic: pic
world: {observation: sensed_memory, sensing_radius: 4.0, alpha: 2.0}
shape_fraction: 0.5
imitation_teacher: free_goal_orca
imitation_iterations: 14
imitation_episodes: 12
imitation_steps: 300
imitation_epochs: 6
imitation_close_weight: 5.0
imitation_margin: 0.2
actor_output: sigmoid
imitation_chain_fraction: 0.5
imitation_stall_weight: 10.0
imitation_stall_margin: 0.0
imitation_stall_turn: -45.0
total_env_steps: 0
eval_episodes: 16
seed: 1
