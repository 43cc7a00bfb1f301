# The simulator back end (lgpf_sim sim_node). World and swarm: config/swarm.yaml.
/**:
  ros__parameters:
    dynamics: holonomic       # holonomic (MPE robots, velocity offsets) | diff_drive (bridge end to end)
    rate_factor: 1.0          # 1 = real time; 4 = four simulated seconds per wall second
    command_timeout: 0.25     # simulated s; a robot without a newer command holds still
    lockstep: false           # holonomic: each step waits for every policy's answer (at most lockstep_timeout wall s)
    lockstep_timeout: 0.5
    pose_period: 0.05         # diff_drive: simulated s between pose messages (motion-capture rate)
    publish_clock: true       # /clock in simulated time (other nodes may use_sim_time)
    marker_period: 0.1        # wall s between /lgpf/markers
    diagnostics_period: 1.0   # wall s between metrics on /diagnostics
    shield: false             # holonomic: filter the offsets through lgpf_sim.safety.shield.SafetyShield (>= 2R apart)
    assist: false             # holonomic: send robots stranded off every goal to the uncovered goals (lgpf_sim.safety.assist)
    assist_patience: 10.0     # simulated s off every goal before the assist takes a robot
    diff_drive:
      substep: 0.02                   # integration step and /clock resolution (simulated s)
      drive_input: target_position    # target_position (position-controlled robots) | cmd_vel
      wheel_base: 0.16                # m (lgpf_sim.world.diff_drive.DiffDriveParams): the bridge follower's (config/bridge.yaml)
      max_wheel_speed: 0.5            # m/s per wheel: position-controlled robots' firmware; in cmd_vel mode the
                                      # follower caps its commands at its own TurtleBot-class 0.22 m/s
      linear_gain: 10.0               # the robots' own position controller: 1 / dt, an MPE robot's speed
      angular_gain: 4.0
      heading_tolerance: 1.0          # rad: turn on the spot above this heading error
      arrive_tolerance: 0.001
