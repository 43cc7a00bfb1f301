# The robot bridge (lgpf_robot_bridge bridge_node): policy velocity offsets -> robots (paper IV-E).
# World and swarm: config/swarm.yaml.
/**:
  ros__parameters:
    robot_id: -1              # -1: one bridge drives every robot; i: the bridge of robot_<i> alone, on its own host (docs/DEPLOYMENT.md)
    mode: target_position     # target_position (position-controlled robots) | cmd_vel (velocity-controlled bases)
    gain: 0.2                 # world units of position offset per unit of velocity offset
    halt_after: 0.1           # s a robot moves towards a new target before it is halted (0 = never)
    command_timeout: 0.5      # s without a velocity offset -> watchdog halt
    pose_timeout: 0.5         # s without a tracked pose -> watchdog halt, no observation
    clip_to_arena: true
    velocity_smoothing: 0.5   # weight of the newest finite-difference velocity
    control_rate: 10.0        # Hz of observations and completion (the policy's 0.1 s step)
    tick_rate: 100.0          # Hz of halts, watchdog and cmd_vel updates
    diagnostics_period: 1.0
    shield: false             # filter each policy offset through lgpf_sim.safety.shield.SafetyShield (tracked neighbours)
    assist: false             # true: pull robots stranded off every goal to the uncovered goals (lgpf_sim.safety.assist); off: the actor forms alone behind the bridge in both modes (benchmarks/results/bench_launch_formation.txt, bench_mujoco_bridge.txt)
    assist_patience: 10.0     # s off every goal before the assist takes a robot
    frame_id: world           # REP 105 fixed frame of the tracked poses and the targets (metres, x/y in the floor plane); poses in another frame are dropped
    stamp_tolerance: 1.0      # s: a pose stamp this close to the bridge's clock dates the pose; else its arrival does (0 = always arrival)
    # cmd_vel mode: the base (a TurtleBot3 Burger-class robot, SI units) and the follower (lgpf_robot_bridge.follower)
    enable_stamped_cmd_vel: true  # geometry_msgs/TwistStamped (ros2_control diff_drive_controller in Jazzy, the sim node); false: Twist (Nav2 Jazzy's default, turtlebot3_node)
    wheel_base: 0.16          # m between the wheels
    max_wheel_speed: 0.22     # m/s per wheel
    max_wheel_accel: 1.0      # m/s^2 per wheel: every command is reachable from the last, halts ramp down (the watchdog stops at once)
    linear_gain: 5.0          # /s; half the firmware's 1/dt: it steers on tracked poses (20 Hz), not its own
    angular_gain: 4.0         # /s
    heading_tolerance: 1.0    # rad: turn on the spot above this heading error ...
    heading_resume: 0.3       # rad: ... and drive again below this one
    arrive_tolerance: 0.02    # m: seated (held still) this close to the target ...
    depart_tolerance: 0.05    # m: ... and moving again only for a target farther than this
    clearance: 0.05           # m: the follower's clearance brake keeps this gap beyond contact (2R) to every tracked robot, stopping for its half of each gap (0 = off): the cmd_vel mode's collision layer, on by default (a diff-drive base cannot sidestep)
    goal_hold: 0.1            # m: a robot this close to a goal (no other robot's) is held still there until new goals: a diff-drive base cannot follow the sideways offsets the policy keeps giving it there (0 = off)
    goal_release: 0.8         # a held robot whose offset reaches this (|u|, 1 = full speed) follows its policy off its goal (an assigning actor's swap), held there again only after it left (0 = never)
