"""The QoS profiles of the swarm's topics: every node, recorder and probe of the graph uses these.

A publisher and a subscriber of one topic must agree (a RELIABLE subscriber never hears a BEST_EFFORT
publisher, and only a TRANSIENT_LOCAL pair hands a late joiner the last message), so each topic has one
profile, named here once:

- BEST_EFFORT: the per-robot streams, robot_<i>/pose, robot_<i>/observation and robot_<i>/velocity_offset,
  where only the newest message counts (sensor data: a late one is dropped, never waited for);
- RELIABLE: the swarm's topics, /lgpf/prompt, /lgpf/completion, /clock, /lgpf/markers and /diagnostics,
  and the commands to a robot, robot_<i>/target_position and robot_<i>/cmd_vel;
- LATCHED: /lgpf/goals, so a node that starts after a goal set was published still gets it.
"""
from __future__ import annotations

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

BEST_EFFORT = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)

PROFILES = {"best_effort": BEST_EFFORT, "reliable": RELIABLE, "latched": LATCHED}
"""The profiles by name (a bag's topic list names each topic's profile so)."""


def deeper(profile: QoSProfile, depth: int) -> QoSProfile:
    """profile with a longer queue: for a recorder that must keep a burst (every robot's pose at once)
    while its callbacks wait; it stays compatible with the topic's publishers."""
    if not (isinstance(depth, int) and depth >= profile.depth):
        raise ValueError(f"a deeper queue needs a whole depth >= {profile.depth}, got {depth!r}")
    return QoSProfile(history=profile.history, depth=depth, reliability=profile.reliability,
                      durability=profile.durability)
