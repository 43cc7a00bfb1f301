"""The per-host roles of a deployed swarm, described once (ROS-free): what runs on a robot's own host
and what runs on the base host (docs/DEPLOYMENT.md). `ros2 launch lgpf_bringup robot.launch.py` and
`base.launch.py` turn these into launch_ros Node actions; lgpf_bringup.processes.node_commands turns them into
command lines (the multi-host test starts each host's processes so).

Robot host i: its policy node and its one-robot bridge, both in /robot_<i>, both on the host's own wall
clock (a robot whose network drops must still time out and halt: on the base's /clock its time would
stop with the link); the bridge reads its own pose and its sensed neighbours' from the base's pose relay
(poses_from: relay), the one stream of the swarm that crosses the robot's link. Base host: the synth
node, the formation node (completion from the tracked poses), the pose relay and, with simulate, the sim
node standing in for the robots and the tracking system, in real time.
"""
from __future__ import annotations

from pathlib import Path

from lgpf_bringup.graph import GraphNode
from lgpf_bringup.options import BRIDGE_MODES
from lgpf_ros.parameter_files import NODE_FILES, SWARM_FILE

ROLES = ("robot", "base")


def _files(config_dir: Path, executable: str) -> list[Path]:
    config_dir = Path(config_dir)
    return [p for p in (config_dir / SWARM_FILE, config_dir / NODE_FILES[executable]) if p.is_file()]


def _check(robots: int, mode: str) -> None:
    if not (isinstance(robots, int) and robots >= 1):
        raise ValueError(f"robots must be an integer >= 1, got {robots!r}")
    if mode not in BRIDGE_MODES:
        raise ValueError(f"mode must be one of {', '.join(BRIDGE_MODES)}, got {mode!r}")


def robot_host_nodes(robot_id: int, robots: int, config_dir: Path, mode: str = "target_position",
                     policy: dict | None = None, bridge: dict | None = None) -> list[GraphNode]:
    """The processes of robot robot_id's own host: /robot_<i>/policy and /robot_<i>/bridge_node (its poses
    from the base's pose relay). policy, bridge: further parameters of each (checkpoint, seed; command_timeout,
    poses_from: tracker for a base without the relay ...)."""
    _check(robots, mode)
    if not (isinstance(robot_id, int) and 0 <= robot_id < robots):
        raise ValueError(f"robot_id must be one of 0 .. {robots - 1}, got {robot_id!r}")
    ns = f"robot_{robot_id}"
    common = {"robots": robots, "robot_id": robot_id, "use_sim_time": False}
    return [GraphNode(f"policy_{robot_id}", "policy_node", ns, _files(config_dir, "policy_node"),
                      {**common, **(policy or {})}),
            GraphNode(f"bridge_{robot_id}", "bridge_node", ns, _files(config_dir, "bridge_node"),
                      {**common, "mode": mode, "poses_from": "relay", **(bridge or {})})]


def base_host_nodes(robots: int, config_dir: Path, mode: str = "target_position", simulate: bool = True,
                    synth: dict | None = None, sim: dict | None = None) -> list[GraphNode]:
    """The processes of the base host: synth_node, formation_node, pose_relay (each robot's neighbours, for
    its bridge) and (simulate) the sim node with diff-drive robots that take `mode` commands from the robots'
    bridges, in real time."""
    _check(robots, mode)
    common = {"robots": robots, "use_sim_time": False}
    out = [GraphNode("synth_node", "synth_node", "", _files(config_dir, "synth_node"), {**common, **(synth or {})}),
           GraphNode("formation_node", "formation_node", "", _files(config_dir, "formation_node"), dict(common)),
           GraphNode("pose_relay", "pose_relay", "", _files(config_dir, "pose_relay"), dict(common))]
    if simulate:
        out.append(GraphNode("sim_node", "sim_node", "", _files(config_dir, "sim_node"),
                             {**common, "dynamics": "diff_drive", "diff_drive.drive_input": mode,
                              "rate_factor": 1.0, "publish_clock": False, **(sim or {})}))
    return out
