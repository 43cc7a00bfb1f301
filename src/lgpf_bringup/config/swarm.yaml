# The swarm and its world, described once for every node (Crazyswarm2 style: one file is the swarm).
# Each node reads the names it declares: sim node, bridge, policy nodes and synth node alike, so the
# simulator and the real-robot bridge see the same robots and the same arena.
# lgpf-up --robots K overrides `robots`; any entry can be overridden with --ros-args -p name:=value.
/**:
  ros__parameters:
    robots: 10              # robot_0 .. robot_<robots-1>; topics /robot_<i>/...
    half_width: 3.0         # square arena [-3, 3]^2, frame `world`, x right, y up
    radius: 0.15            # robot radius R (collision: closer than 2R)
    k_nearest: 5            # observation: the 5 nearest goals and 5 nearest other robots
    observation: ''         # '': what the shipped actor for `robots` reads (K = 1-100: imitation_assigned_small / imitation_assigned, sensed_assigned = spec sensed/5, each robot's goal from the optimal assignment among the robots it senses; K > 100: imitation_claims, sensed_claims = sensed/4); or name one: sensed_claims, sensed_assigned, paper (the paper's IV-D observation and its PIC actors pic_k10/20/30, the reproduction)
    sensing_radius: 0.0     # sensed observations: how far a robot senses other robots; 0: the shipped actors' (sensed_assigned 8.0, sensed_claims 4.0)
    dt: 0.1                 # MPE step (seconds of simulated time)
    damping: 0.25
    mass: 1.0
    sensitivity: 5.0        # force per unit of velocity offset
    contact_force: false
    frame_id: world
    # Start positions of the simulated robots: Poisson-disc at 2.1 R from this seed, unless
    # start_positions lists 2 x robots numbers [x0, y0, x1, y1, ...].
    start_seed: 0
    # start_positions: [-1.0, 0.0, 1.0, 0.0]
