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
    observation: paper      # paper (IV-D), sensed (held goals, sensed robots: spec sensed/1) or sensed_velocities (and their velocities: sensed/2, the imitation_sensed actor, with sensing_radius 4.0) or sensed_memory (sensed/2 with the goals a robot saw held remembered: sensed/3, the imitation_memory actor) or sensed_claims (sensed/3 whose free goal skips goals nearer robots claim: sensed/4, the imitation_claims actor)
    sensing_radius: 1.5     # sensed observations: how far a robot senses other robots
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
