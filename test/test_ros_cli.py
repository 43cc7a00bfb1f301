"""The README's ROS-host commands run verbatim with the real ROS 2 CLI (`ros2 launch`, `ros2 run`,
`ros2 topic`, `ros2 node`, `ros2 param`): each launch argument and -p value checked to have taken effect,
no duplicate node names in any mode, good and bad `ros2 param set`, a prompt formed, and two namespaced
swarms side by side without cross-talk. Marked `ros_cli`; skipped where ../shared/ros2cli is absent."""
import os
import socket
import subprocess
from collections import Counter
from pathlib import Path

import httpx
import pytest
from geometry_msgs.msg import PoseArray
from std_msgs.msg import Float32

from conftest import REPO, wait_for
from helpers import LATCHED, RELIABLE, Probe

pytestmark = pytest.mark.ros_cli
ROS2CLI = Path(REPO).parent / "shared" / "ros2cli"
CONFIG = Path(REPO) / "config"


@pytest.fixture(scope="module")
def cli_env():
    """The environment of a shell that sourced the ROS CLI's and the workspace's setup.bash."""
    if not (ROS2CLI / "install.sh").is_file():
        pytest.skip(f"the ROS 2 CLI is not here ({ROS2CLI} absent): these tests need `ros2`")
    venv = Path(os.environ.get("VIRTUAL_ENV") or Path(os.sys.executable).parents[1])
    setup = venv / "opt" / "ros2cli" / "setup.bash"
    if not setup.is_file():
        subprocess.run([str(ROS2CLI / "install.sh")], check=True, capture_output=True, timeout=600,
                       env={**os.environ, "VIRTUAL_ENV": str(venv), "PATH": f"{venv}/bin:{os.environ['PATH']}"})
    out = subprocess.run(["bash", "-c", f"set +u; source '{setup}'; source '{REPO}/install/setup.bash'; env -0"],
                         check=True, capture_output=True, timeout=60).stdout
    env = dict(item.split("=", 1) for item in out.decode().split("\0") if "=" in item)
    return {k: v for k, v in env.items() if k not in ("ROS_DOMAIN_ID",)}


def ros2(cli_env, *args, timeout=60):
    """One `ros2 ...` command in this test's domain: (exit status, stdout + stderr)."""
    env = {**cli_env, "ROS_DOMAIN_ID": os.environ["ROS_DOMAIN_ID"],
           "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    out = subprocess.run(["ros2", *args], capture_output=True, text=True, timeout=timeout, env=env)
    return out.returncode, out.stdout + out.stderr


def node_names(cli_env):
    code, out = ros2(cli_env, "node", "list", "--no-daemon", "--spin-time", "2")
    return [line.strip() for line in out.splitlines() if line.startswith("/")] if code == 0 else []


def wait_for_nodes(cli_env, names, timeout=90):
    """Waits until `ros2 node list` shows every name; returns the whole list (duplicates included)."""
    seen = []

    def ready():
        seen[:] = node_names(cli_env)
        return set(names) <= set(seen)
    wait_for(ready, timeout, interval=0.5, message=f"ros2 node list to show {sorted(set(names) - set(seen))}")
    return seen


def param(cli_env, node, name):
    """`ros2 param get` (retried while discovery of the node's services is still under way)."""
    result = []

    def got():
        code, out = ros2(cli_env, "param", "get", "--no-daemon", "--spin-time", "2", node, name)
        result[:] = [code, out]
        return code == 0 or "Node not found" not in out
    wait_for(got, 30, interval=0.5, message=f"ros2 param get {node} {name}")
    assert result[0] == 0, result[1]
    return result[1].strip().split("value is: ")[-1]


def param_set(cli_env, node, name, value):
    """`ros2 param set` (retried while discovery of the node's services is still under way): its output."""
    result = []

    def answered():
        result[:] = [ros2(cli_env, "param", "set", "--no-daemon", "--spin-time", "2", node, name, value)[1]]
        return "Node not found" not in result[0]
    wait_for(answered, 30, interval=0.5, message=f"ros2 param set {node} {name} {value}")
    return result[0]


def start(processes, cli_env, *args, name):
    env = {**cli_env, "ROS_DOMAIN_ID": os.environ["ROS_DOMAIN_ID"], "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    return processes.start(["ros2", *args], name=name, env=env)


def publish_prompt(cli_env, topic, prompt, goals, robots, attempts=4):
    """`ros2 topic pub --once -w 1 <topic> std_msgs/String "data: '<prompt>'"`, as a user types it, again
    until `robots` goals arrive: -w counts the publisher's match only, and a subscriber that has not yet
    matched the short-lived publisher loses the one message (the same prompt again is harmless)."""
    for _ in range(attempts):
        code, out = ros2(cli_env, "topic", "pub", "--once", "-w", "1", topic, "std_msgs/String", f"data: '{prompt}'")
        assert code == 0, out
        try:
            return wait_for(lambda: goals and len(goals[-1].poses) == robots, 15, message=f"{robots} goals")
        except pytest.fail.Exception:
            continue
    pytest.fail(f"no {robots} goals after {attempts} prompts on {topic}")


def formed(completion, timeout, what):
    """Waits for completion 1.0; the failure names the last completion seen."""
    try:
        wait_for(lambda: completion and completion[-1].data == 1.0, timeout, message=what)
    except pytest.fail.Exception:
        pytest.fail(f"{what}: not formed within {timeout} s; last completion "
                    f"{completion[-1].data if completion else None}")


def no_duplicates(names):
    dup = [n for n, c in Counter(names).items() if c > 1]
    assert not dup, f"duplicate node names: {dup}"


def test_sim_launch_container_arguments_take_effect_and_a_prompt_forms(ros_domain, processes, cli_env):
    with socket.socket() as s:   # a free port for the live view
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    start(processes, cli_env, "launch", "lgpf_bringup", "sim.launch.py", "robots:=6", "rate_factor:=2.0", "seed:=0",
          f"web:={port}", name="launch")
    names = wait_for_nodes(cli_env, ["/sim_node", "/synth_node", "/policy_container", "/web_view"]
                           + [f"/robot_{i}/policy" for i in range(6)])
    no_duplicates(names)
    assert param(cli_env, "/sim_node", "rate_factor") == "2.0"
    assert param(cli_env, "/sim_node", "robots") == "6"
    assert param(cli_env, "/synth_node", "robots") == "6"
    out = param_set(cli_env, "/policy_container", "action", "deterministic")   # for every hosted robot
    assert "Set parameter successful" in out, out
    probe = Probe()
    try:
        completion = probe.subscribe("/lgpf/completion", Float32, RELIABLE)
        goals = probe.subscribe("/lgpf/goals", PoseArray, LATCHED)
        publish_prompt(cli_env, "/lgpf/prompt", "a circle", goals, 6)
        formed(completion, 120, "the circle")
        view = httpx.get(f"http://127.0.0.1:{port}/state", timeout=10).json()   # the launch's web view
        assert len(view["robots"]) == 6 and len(view["goals"]) == 6 and view["goal_sets"] >= 1, view
    finally:
        probe.close()


def test_sim_launch_diff_drive_per_robot_behind_the_bridge(ros_domain, processes, cli_env):
    start(processes, cli_env, "launch", "lgpf_bringup", "sim.launch.py", "robots:=3", "dynamics:=diff_drive",
          "processes:=per-robot", "mode:=cmd_vel", "shield:=true", "rate_factor:=2.0", name="launch")
    names = wait_for_nodes(cli_env, ["/sim_node", "/synth_node", "/bridge_node"]
                           + [f"/robot_{i}/policy" for i in range(3)])
    no_duplicates(names)
    assert param(cli_env, "/sim_node", "dynamics") == "diff_drive"
    assert param(cli_env, "/sim_node", "diff_drive.drive_input") == "cmd_vel"
    assert param(cli_env, "/bridge_node", "mode") == "cmd_vel"
    assert param(cli_env, "/bridge_node", "shield") == "True"
    assert param(cli_env, "/sim_node", "shield") == "False"     # in diff_drive the bridge shields
    for topic in ("/robot_0/observation", "/lgpf/completion", "/robot_0/cmd_vel"):
        info = []
        # discovery of every endpoint takes a while on a loaded machine: wait for one publisher at least
        wait_for(lambda: info.append(ros2(cli_env, "topic", "info", "--no-daemon", "--spin-time", "2", topic))
                 or (info[-1][0] == 0 and "Publisher count: 0" not in info[-1][1]), 30, interval=0.5,
                 message=f"ros2 topic info {topic} to show its publisher")
        assert "Publisher count: 1" in info[-1][1], (topic, info[-1])   # the bridge alone


def test_ros2_run_of_each_node_with_the_parameter_files_and_p_overrides(ros_domain, processes, cli_env):
    files = ["--params-file", str(CONFIG / "swarm.yaml")]
    start(processes, cli_env, "run", "lgpf_sim", "sim_node", "--ros-args", *files, "--params-file",
          str(CONFIG / "sim.yaml"), "-p", "robots:=6", "-p", "shield:=true", "-p", "rate_factor:=2", name="sim")
    start(processes, cli_env, "run", "lgpf_robot_bridge", "bridge_node", "--ros-args", *files, "--params-file",
          str(CONFIG / "bridge.yaml"), "-p", "shield:=true", "-r", "__ns:=/other", name="bridge")
    for i in range(3):
        start(processes, cli_env, "run", "lgpf_policy", "policy_node", "--ros-args", "-p", f"robot_id:={i}",
              name=f"policy_{i}")
    start(processes, cli_env, "run", "lgpf_pattern_synth", "synth_node", name="synth")
    names = wait_for_nodes(cli_env, ["/sim_node", "/other/bridge_node", "/synth_node"]
                           + [f"/robot_{i}/policy" for i in range(3)])
    no_duplicates(names)
    assert param(cli_env, "/sim_node", "shield") == "True"
    assert param(cli_env, "/sim_node", "rate_factor") == "2.0"      # an integer for a float parameter
    assert param(cli_env, "/other/bridge_node", "shield") == "True"
    assert [param(cli_env, f"/robot_{i}/policy", "robot_id") for i in range(3)] == ["0", "1", "2"]
    probe = Probe()
    try:
        goals = probe.subscribe("/lgpf/goals", PoseArray, LATCHED)
        # the synth node started alone learns K = 6 from the running sim
        publish_prompt(cli_env, "/lgpf/prompt", "a circle", goals, 6)
    finally:
        probe.close()
    # ros2 param set: takes effect, or is refused with a reason
    for node, name, value, words in [("/sim_node", "robots", "50", "read-only"),
                                     ("/sim_node", "rate_factor", "-5.0", "rate_factor"),
                                     ("/sim_node", "dynamics", "warp", "read-only"),
                                     ("/other/bridge_node", "mode", "cmd_vel", "read-only"),
                                     ("/other/bridge_node", "velocity_smoothing", "2.0", "velocity_smoothing"),
                                     ("/robot_1/policy", "robot_id", "7", "read-only"),
                                     ("/synth_node", "robots", "banana", "robots must be an integer")]:
        out = param_set(cli_env, node, name, value)
        assert "Setting parameter failed" in out and words in out, (node, name, out)
    out = param_set(cli_env, "/sim_node", "rate_factor", "3")
    assert "Set parameter successful" in out, out
    assert param(cli_env, "/sim_node", "rate_factor") == "3.0"
    assert param(cli_env, "/sim_node", "robots") == "6"


def test_each_package_launch_file_and_its_arguments(ros_domain, processes, cli_env):
    start(processes, cli_env, "launch", "lgpf_bringup", "bridge.launch.py", "robots:=3", "mode:=cmd_vel",
          "assist:=5.0", name="bridge")
    start(processes, cli_env, "launch", "lgpf_bringup", "policies.launch.py", "robots:=3", "action:=deterministic",
          name="policies")
    start(processes, cli_env, "launch", "lgpf_bringup", "synth.launch.py", "robots:=7", "hold_time:=2.0",
          name="synth")
    names = wait_for_nodes(cli_env, ["/bridge_node", "/synth_node"] + [f"/robot_{i}/policy" for i in range(3)])
    no_duplicates(names)
    assert param(cli_env, "/bridge_node", "mode") == "cmd_vel"
    assert param(cli_env, "/bridge_node", "robots") == "3"
    assert param(cli_env, "/bridge_node", "assist") == "True"
    assert param(cli_env, "/bridge_node", "assist_patience") == "5.0"
    assert param(cli_env, "/robot_2/policy", "action") == "deterministic"
    assert param(cli_env, "/synth_node", "robots") == "7"
    assert param(cli_env, "/synth_node", "hold_time") == "2.0"
    out = param_set(cli_env, "/bridge_node", "assist_patience", "3")       # takes effect live
    assert "Set parameter successful" in out, out


def test_two_namespaced_swarms_side_by_side(ros_domain, processes, cli_env):
    for ns, k in (("swarm_a", 4), ("swarm_b", 5)):
        start(processes, cli_env, "launch", "lgpf_bringup", "sim.launch.py", f"namespace:={ns}", f"robots:={k}",
              "rate_factor:=2.0", "seed:=0", name=ns)
    names = wait_for_nodes(cli_env, [f"/{ns}/{n}" for ns in ("swarm_a", "swarm_b")
                                     for n in ("sim_node", "synth_node", "policy_container", "robot_3/policy")])
    no_duplicates(names)
    assert "/swarm_b/robot_4/policy" in names and "/swarm_a/robot_4/policy" not in names
    probe = Probe()
    try:
        goals = {ns: probe.subscribe(f"/{ns}/lgpf/goals", PoseArray, LATCHED) for ns in ("swarm_a", "swarm_b")}
        completion = {ns: probe.subscribe(f"/{ns}/lgpf/completion", Float32, RELIABLE) for ns in ("swarm_a", "swarm_b")}
        publish_prompt(cli_env, "/swarm_a/lgpf/prompt", "a circle", goals["swarm_a"], 4)
        formed(completion["swarm_a"], 120, "swarm_a's circle")
        assert not goals["swarm_b"], "swarm_b received swarm_a's goals"
        assert not completion["swarm_b"], "swarm_b reports completion without goals of its own"
        assert probe.publishers("/lgpf/goals") == 0 and probe.publishers("/robot_0/observation") == 0
    finally:
        probe.close()


def test_robot_and_base_launch_files_of_a_per_robot_deployment(ros_domain, processes, cli_env):
    """README: `ros2 launch lgpf_bringup robot.launch.py robot_id:=3 robots:=10` on a robot's host and
    `base.launch.py robots:=10` on the base (here both on this host, simulate:=true)."""
    start(processes, cli_env, "launch", "lgpf_bringup", "robot.launch.py", "robot_id:=3", "robots:=4", "mode:=cmd_vel",
          name="robot")
    start(processes, cli_env, "launch", "lgpf_bringup", "base.launch.py", "robots:=4", "simulate:=true", "mode:=cmd_vel",
          "loss_timeout:=5.0", name="base")
    names = wait_for_nodes(cli_env, ["/robot_3/policy", "/robot_3/bridge_node", "/synth_node", "/formation_node",
                                     "/sim_node"])
    no_duplicates(names)
    assert param(cli_env, "/robot_3/bridge_node", "robot_id") == "3"
    assert param(cli_env, "/robot_3/bridge_node", "mode") == "cmd_vel"
    assert param(cli_env, "/robot_3/bridge_node", "use_sim_time") == "False"
    assert param(cli_env, "/sim_node", "diff_drive.drive_input") == "cmd_vel"
    assert param(cli_env, "/synth_node", "loss_timeout") == "5.0"
    assert param(cli_env, "/formation_node", "robots") == "4"
