# The robot bridge (lgpf_robot_bridge bridge_node): policy velocity offsets -> robots (paper IV-E).
# World and swarm: config/swarm.yaml.
/**:
  ros__parameters:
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
    assist: true              # pull robots stranded off every goal to the uncovered goals (lgpf_sim.safety.assist): a policy trained on holonomic robots leaves a diff-drive robot stranded (benchmarks/results/bench_diff_drive.txt)
    assist_patience: 10.0     # s off every goal before the assist takes a robot
    # cmd_vel mode: the robots' geometry and the unicycle follower (lgpf_sim.world.diff_drive)
    wheel_base: 0.1
    max_wheel_speed: 0.5
    linear_gain: 5.0          # /s; half the firmware's 1/dt: it steers on tracked poses (20 Hz), not its own
    angular_gain: 4.0
    heading_tolerance: 1.0
    arrive_tolerance: 0.001
