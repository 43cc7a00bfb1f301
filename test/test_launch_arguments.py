"""Every launch argument of every launch file accepts what its description says and refuses the rest
with a reason (test/launch_walk.py runs each launch file's own code in a launch context, in the ROS CLI's
environment), and the issue's cases through the real `ros2 launch`: `assist:=true` turns the bridge's
assist on (off by default), `assist:=0` is refused, the follower's parameters and the cmd_vel type reach the node."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO, wait_for
from test_ros_cli import cli_env, param, ros2, start, wait_for_nodes  # noqa: F401  (cli_env: a fixture)

from lgpf_ros import launch_support as ls

LAUNCH_FILES = sorted(p.name for p in Path(REPO).glob("src/*/launch/*.launch.py"))


@pytest.fixture(scope="module")
def walk(cli_env):
    out = subprocess.run([sys.executable, str(Path(REPO) / "test" / "launch_walk.py")], capture_output=True,
                         text=True, timeout=600, env={**cli_env, "ROS_DOMAIN_ID": os.environ["ROS_DOMAIN_ID"]})
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout)


def test_every_launch_file_is_walked_and_every_argument_is_typed(walk):
    assert {r["file"] for r in walk} == set(LAUNCH_FILES)
    untyped = [(r["file"], r["arg"]) for r in walk if r.get("typed") is False]
    assert not untyped, f"launch arguments without a kind: {untyped}"
    unsampled = [(r["file"], r["arg"]) for r in walk if "problem" in r]
    assert not unsampled, f"arguments the walk has no values for: {unsampled}"
    for r in walk:
        if "accepts" in r:    # what --show-args prints says what the argument takes
            assert r["description"] == r["arg_description"] and r["accepts"] in r["description"], r


def test_each_argument_accepts_what_it_says_and_refuses_the_rest_with_a_reason(walk):
    trials = [r for r in walk if "expect" in r]
    assert len(trials) > 500
    wrong = [(r["file"], r["arg"], r["value"], r.get("message")) for r in trials
             if (r["outcome"] == "accepted") != r["expect"]]
    assert not wrong, f"{len(wrong)} values taken wrongly: {wrong[:10]}"
    for r in trials:
        if r["outcome"] == "refused":   # the argument, the value typed, and why
            assert r["error_type"] == "LaunchArgumentError", r
            assert f"{r['arg']}:={r['value']!r}" in r["message"] and len(r["message"]) > len(r["arg"]) + 20, r
        else:
            assert r["nodes"] >= 1, r


def test_every_bridge_parameter_reaches_the_bridge_from_its_launch_files(walk):
    from lgpf_robot_bridge.parameters import parameter_table
    for launch in ("bridge.launch.py", "robot.launch.py"):
        args = {r["arg"] for r in walk if r["file"] == launch and "accepts" in r}
        assert set(parameter_table()) <= args, f"{launch} lacks {sorted(set(parameter_table()) - args)}"
        assert {"checkpoint", "observation", "sensing_radius", "assist", "shield"} <= args
        passed = [r for r in walk if r["file"] == launch and "bridge_value" in r]
        assert len(passed) > 50
        for r in passed:
            if r["arg"] == "assist":
                on = r["parsed"] is not False
                assert r["bridge_value"] is on, r      # never the opposite of what was typed
                if not isinstance(r["parsed"], bool):
                    assert r["bridge_patience"] == r["parsed"], r
            else:
                assert r["bridge_value"] == r["parsed"], r


@pytest.mark.parametrize("text, value", [("true", True), ("FALSE", False), ("2.5", 2.5)])
def test_the_assist_argument_parses_each_of_its_forms(text, value):
    assert ls.ASSIST.parse(text) == value
    assert ls.assist_parameters(value) == ({"assist": value} if isinstance(value, bool)
                                           else {"assist": True, "assist_patience": 2.5})


@pytest.mark.parametrize("text", ["0", "0.0", "-3", "yes", "off", "1e999"])
def test_the_assist_argument_refuses_what_could_mean_off_or_nothing(text):
    with pytest.raises(ls.LaunchArgumentError, match=rf"assist:='{text}' is none of true \| false"):
        ls.parse_arguments({"assist": ls.ASSIST}, {"assist": text})


@pytest.mark.ros_cli
def test_bridge_launch_assist_true_and_the_follower_through_ros2_launch(ros_domain, processes, cli_env):
    start(processes, cli_env, "launch", "lgpf_bringup", "bridge.launch.py", "robots:=2", "mode:=cmd_vel",
          "assist:=true", "max_wheel_speed:=0.3", "wheel_base:=0.2", "enable_stamped_cmd_vel:=false",
          "checkpoint:=pic_k10", name="bridge")
    wait_for_nodes(cli_env, ["/bridge_node"])
    assert param(cli_env, "/bridge_node", "assist") == "True"      # off by default (bridge.yaml)
    assert param(cli_env, "/bridge_node", "max_wheel_speed") == "0.3"
    assert param(cli_env, "/bridge_node", "wheel_base") == "0.2"
    assert param(cli_env, "/bridge_node", "observation") == "paper"          # pic_k10's observation
    info = []

    def cmd_vel_seen():
        info[:] = ros2(cli_env, "topic", "info", "--no-daemon", "--spin-time", "2", "/robot_1/cmd_vel")
        return info[0] == 0
    wait_for(cmd_vel_seen, 60, interval=0.5, message="ros2 topic info /robot_1/cmd_vel")
    assert "Type: geometry_msgs/msg/Twist\n" in info[1] + "\n", info[1]


@pytest.mark.ros_cli
def test_the_readme_bridge_commands_as_written(ros_domain, processes, cli_env):
    """README, real robots: the bridge with the base's geometry (the assist off by default), and --show-args."""
    code, out = ros2(cli_env, "launch", "lgpf_bringup", "bridge.launch.py", "--show-args")
    assert code == 0 and "'max_wheel_accel':" in out and "[true | false | a number > 0 (s)" in out, out
    start(processes, cli_env, *"launch lgpf_bringup bridge.launch.py robots:=10 mode:=cmd_vel wheel_base:=0.16 "
          "max_wheel_speed:=0.22".split(), name="bridge")
    wait_for_nodes(cli_env, ["/bridge_node"])
    assert param(cli_env, "/bridge_node", "assist") == "False"
    assert param(cli_env, "/bridge_node", "wheel_base") == "0.16"


@pytest.mark.ros_cli
def test_bridge_launch_refuses_assist_0_naming_it(cli_env):
    code, out = ros2(cli_env, "launch", "lgpf_bringup", "bridge.launch.py", "assist:=0", timeout=120)
    assert code != 0
    assert "assist:='0' is none of true | false" in out and "false turns the assist off" in out, out
    code, out = ros2(cli_env, "launch", "lgpf_bringup", "robot.launch.py", "robot_id:=1", "shield:=yes", timeout=120)
    assert code != 0 and "shield:='yes' must be true or false" in out, out
