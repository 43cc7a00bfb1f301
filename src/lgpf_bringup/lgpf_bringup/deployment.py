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

Discovery across the hosts: by default the base runs a Fast DDS discovery server and every participant of
the swarm (each robot host's, the base's own) is its client, so that each participant exchanges discovery
with the server alone, not with every other participant (simple discovery's announcements grow with the
number of participants and were most of a robot link's traffic: docs/DEPLOYMENT.md, Bandwidth). Where DDS
stays on one machine (ROS_AUTOMATIC_DISCOVERY_RANGE LOCALHOST or OFF) simple discovery costs no link and
stays the default there.
"""
from __future__ import annotations

import ipaddress
import os
import re
import shutil
import sys
from pathlib import Path

from lgpf_bringup.graph import GraphNode
from lgpf_bringup.options import BRIDGE_MODES
from lgpf_ros.parameter_files import NODE_FILES, SWARM_FILE

ROLES = ("robot", "base")
DISCOVERY_MODES = ("server", "simple")
DISCOVERY_PORT = 11811          # Fast DDS' default discovery server port
DISCOVERY_SERVER_ID = 0         # ROS_DISCOVERY_SERVER's first entry is server 0
ONE_MACHINE_RANGES = ("LOCALHOST", "OFF")
DISCOVERY_SERVER_FILE = "discovery_server.xml"
HOST_NAME = re.compile(r"(?=.{1,253}$)[A-Za-z0-9]([A-Za-z0-9-]{0,61}[A-Za-z0-9])?(\.[A-Za-z0-9]([A-Za-z0-9-]{0,61}[A-Za-z0-9])?)*")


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
    from the base's pose relay; in target_position mode the shield on, since the bridge's position targets
    have no other collision layer, where cmd_vel has the follower's clearance brake). policy, bridge: further
    parameters of each (checkpoint, seed; command_timeout, shield, poses_from: tracker for a base without the
    relay ...)."""
    _check(robots, mode)
    if not (isinstance(robot_id, int) and 0 <= robot_id < robots):
        raise ValueError(f"robot_id must be one of 0 .. {robots - 1}, got {robot_id!r}")
    ns = f"robot_{robot_id}"
    common = {"robots": robots, "robot_id": robot_id, "use_sim_time": False}
    return [GraphNode(f"policy_{robot_id}", "policy_node", ns, _files(config_dir, "policy_node"),
                      {**common, **(policy or {})}),
            GraphNode(f"bridge_{robot_id}", "bridge_node", ns, _files(config_dir, "bridge_node"),
                      {**common, "mode": mode, "poses_from": "relay", "shield": mode == "target_position",
                       **(bridge or {})})]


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


def discovery_mode(requested: str | None, environ=os.environ) -> str:
    """The discovery the swarm's hosts use: requested ('server' or 'simple'), or where None the default:
    'server', except where DDS stays on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE LOCALHOST or OFF), 'simple'."""
    if requested is not None:
        if requested not in DISCOVERY_MODES:
            raise ValueError(f"discovery must be one of {', '.join(DISCOVERY_MODES)}, got {requested!r}")
        return requested
    one_machine = environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "").strip().upper() in ONE_MACHINE_RANGES
    return "simple" if one_machine else "server"


def server_locator(text: str) -> str:
    """'address[:port]' of a discovery server (an IPv4 address or a host name; port DISCOVERY_PORT when
    none is given) as ROS_DISCOVERY_SERVER takes it: 'address:port'. ValueError saying why not."""
    host, sep, port = text.strip().rpartition(":")
    if not sep:
        host, port = text.strip(), str(DISCOVERY_PORT)
    if not port.isdigit() or not 1 <= int(port) <= 65535:
        raise ValueError("the port must be 1 .. 65535")
    try:
        ipaddress.IPv4Address(host)
    except ValueError:
        if not HOST_NAME.fullmatch(host) or host.replace(".", "").isdigit():
            raise ValueError("not an IPv4 address or a host name, with an optional :port") from None
    return f"{host}:{int(port)}"


def client_environment(locator: str) -> dict[str, str]:
    """The environment that makes a host's ROS processes clients of the discovery server at locator
    ('address:port', server_locator)."""
    return {"ROS_DISCOVERY_SERVER": locator}


def server_profile() -> Path:
    """The discovery server's Fast DDS XML profile: config/discovery_server.xml of the installed package."""
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory("lgpf_bringup")) / "config" / DISCOVERY_SERVER_FILE


def discovery_server_command(port: int = DISCOVERY_PORT, environ=os.environ, python: str = sys.executable) -> list[str]:
    """argv of the base host's discovery server (lgpf_bringup.discovery_server: Fast DDS' server 0 on UDP
    `port`, after its lease): on every address of the host, or on 127.0.0.1 alone where DDS stays on this
    machine (ROS_AUTOMATIC_DISCOVERY_RANGE LOCALHOST). ValueError where fast-discovery-server is not on PATH."""
    if not (isinstance(port, int) and 1 <= port <= 65535):
        raise ValueError(f"the discovery port must be an integer 1 .. 65535, got {port!r}")
    exe = shutil.which("fast-discovery-server", path=environ.get("PATH"))
    if exe is None:
        raise ValueError("fast-discovery-server (Fast DDS' discovery server) is not on PATH; install Fast DDS' "
                         "tools, or use discovery:=simple")
    local = environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "").strip().upper() == "LOCALHOST"
    return [python, "-m", "lgpf_bringup.discovery_server", "--port", str(port),
            "--address", "127.0.0.1" if local else "0.0.0.0", "--executable", exe]
