"""The graph's Fast DDS profile (lgpf_bringup.dds_profile): the rule that picks it, lgpf-up's processes
really started with it above the threshold and not below it or beside a profile of the user's, a graph
that forms on it, and a participant on it that sends nothing off this host."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from conftest import PYTHON, REPO, wait_for
from helpers import lgpf_up, seeded_config
from netns_lab import HOST_IFACE, NetnsLab
from test_ros_cli import cli_env, start  # noqa: F401  (cli_env: a fixture)
from lgpf_bringup import dds_profile
from lgpf_bringup.dds_profile import LARGE_SWARM_FILE, PROFILE_VARIABLES, choose

CONFIG = Path(REPO) / "src" / "lgpf_bringup" / "config"
LOCAL = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}


# --- the rule ---------------------------------------------------------------------------------------------

def test_chosen_from_the_threshold_on_only(tmp_path):
    at = choose(dds_profile.LARGE_SWARM_ROBOTS, CONFIG, LOCAL, cwd=tmp_path)
    below = choose(dds_profile.LARGE_SWARM_ROBOTS - 1, CONFIG, LOCAL, cwd=tmp_path)
    assert at.source == "large swarm" and Path(at.file) == (CONFIG / LARGE_SWARM_FILE).resolve()
    assert at.environment() == {name: at.file for name in PROFILE_VARIABLES}
    assert below.source == "defaults" and below.file is None and below.environment() == {}
    assert choose(3, CONFIG, LOCAL, threshold=2, cwd=tmp_path).source == "large swarm"
    with pytest.raises(ValueError, match="threshold"):
        choose(3, CONFIG, LOCAL, threshold=0, cwd=tmp_path)


@pytest.mark.parametrize("variable", PROFILE_VARIABLES)
def test_the_users_profile_wins(tmp_path, variable):
    mine = tmp_path / "mine.xml"
    mine.write_text("<dds/>")
    chosen = choose(1000, CONFIG, {**LOCAL, variable: str(mine)}, cwd=tmp_path)
    assert (chosen.source, chosen.file, chosen.environment()) == ("user", str(mine), {})


def test_a_profile_in_the_working_directory_is_the_users(tmp_path):
    (tmp_path / "DEFAULT_FASTRTPS_PROFILES.xml").write_text("<dds/>")
    assert choose(1000, CONFIG, LOCAL, cwd=tmp_path).source == "user"


@pytest.mark.parametrize("environ, source", [
    ({**LOCAL, "RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"}, "other rmw"),
    ({**LOCAL, "RMW_IMPLEMENTATION": "rmw_fastrtps_dynamic_cpp"}, "large swarm"),
    ({"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}, "not local"),
    ({}, "not local"),                                   # Jazzy's default range is SUBNET
    ({"ROS_LOCALHOST_ONLY": "1"}, "large swarm"),
    ({**LOCAL, "ROS_STATIC_PEERS": "192.168.1.7"}, "not local"),
    ({**LOCAL, "ROS_DISCOVERY_SERVER": "127.0.0.1:11811"}, "not local"),
])
def test_only_fast_dds_on_this_host(tmp_path, environ, source):
    assert choose(1000, CONFIG, environ, cwd=tmp_path).source == source


def test_a_missing_profile_is_refused(tmp_path):
    with pytest.raises(FileNotFoundError, match=LARGE_SWARM_FILE):
        choose(1000, tmp_path, LOCAL, cwd=tmp_path)


# --- lgpf-up's processes ----------------------------------------------------------------------------------

def _graph_pids(log_dir: Path) -> dict[str, int]:
    """label -> pid of lgpf-up's node processes (their command lines name <log_dir>/<label>.params.yaml)."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            argv = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        for arg in argv:
            text = arg.decode(errors="replace")
            if text.startswith(str(log_dir)) and text.endswith(".params.yaml"):
                found[Path(text).name[:-len(".params.yaml")]] = int(entry.name)
    return found


def _environ(pid: int) -> dict[str, str]:
    raw = Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
    return dict(item.decode(errors="replace").split("=", 1) for item in raw if b"=" in item)


def _end(proc: subprocess.Popen, log_dir: Path) -> None:
    """Ctrl-C to lgpf-up (it stops its graph), then SIGKILL to any group left: lgpf-up's and each node's."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=5)
    for pid in _graph_pids(log_dir).values():
        try:
            os.killpg(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


@pytest.mark.parametrize("case", ["above", "below", "users"])
def test_lgpf_up_starts_its_nodes_with_the_chosen_profile(tmp_path, ros_domain, case):
    """lgpf-up's first line names the profile, and the swarm-wide nodes' environment holds it (or not)."""
    mine = tmp_path / "mine.xml"
    mine.write_text((CONFIG / LARGE_SWARM_FILE).read_text())   # a valid profile of the user's own
    env = {k: v for k, v in os.environ.items() if k not in PROFILE_VARIABLES}
    env.update(LOCAL)
    threshold = {"above": ["--large-swarm-from", "2"], "below": [], "users": ["--large-swarm-from", "2"]}[case]
    if case == "users":
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(mine)
    log_dir = tmp_path / "logs"
    out = tmp_path / "up.out"
    with open(out, "w") as stdout:
        proc = subprocess.Popen([PYTHON, "-m", "lgpf_bringup.up", "--robots", "3", "--prompt", "a circle",
                                 "--timeout", "120", "--log-dir", str(log_dir),
                                 "--config-dir", str(seeded_config(tmp_path)), *threshold],
                                cwd=tmp_path, env=env, stdout=stdout, stderr=subprocess.STDOUT,
                                start_new_session=True)
    try:
        first = wait_for(lambda: out.read_text().splitlines()[:1], timeout=60, message="lgpf-up's first line")[0]
        pids = wait_for(lambda: (p := _graph_pids(log_dir)) and {"sim_node", "synth_node", "policy_container"} <= p.keys()
                        and p, timeout=60, message="the graph's processes")
        seen = {label: _environ(pid).get("FASTRTPS_DEFAULT_PROFILES_FILE") for label, pid in pids.items()}
    finally:
        _end(proc, log_dir)
    shipped = str((CONFIG / LARGE_SWARM_FILE).resolve())
    if case == "above":
        assert f"the large-swarm Fast DDS profile {shipped} (K = 3 >= 2)" in first, first
        assert set(seen.values()) == {shipped}, seen
    elif case == "below":
        assert f"Fast DDS defaults (K = 3 < {dds_profile.LARGE_SWARM_ROBOTS})" in first, first
        assert set(seen.values()) == {None}, seen
    else:
        assert f"the user's Fast DDS profile {mine}" in first, first
        assert set(seen.values()) == {str(mine)}, seen


def test_a_graph_forms_on_the_large_swarm_profile(tmp_path, ros_domain):
    result, metrics = lgpf_up(tmp_path, "--robots", "10", "--prompt", "a circle", "--large-swarm-from", "5",
                              "--rate-factor", "4", "--lockstep", "--formed-at", "0.9", "--timeout", "150",
                              timeout=200)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert "the large-swarm Fast DDS profile" in result.stdout.splitlines()[0]
    assert metrics["dds_profile"]["source"] == "large swarm", json.dumps(metrics["dds_profile"])
    assert metrics["completion"] >= 0.9


def _children(pid: int) -> list[int]:
    """Every descendant of pid (Linux /proc/<pid>/task/<tid>/children)."""
    out, todo = [], [pid]
    while todo:
        for task in Path(f"/proc/{todo.pop()}/task").glob("*"):
            try:
                kids = [int(c) for c in (task / "children").read_text().split()]
            except OSError:
                continue
            out += kids
            todo += kids
    return out


def _executable_pids(root: int, name: str) -> list[int]:
    found = []
    for pid in _children(root):
        try:
            argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if any(Path(a.decode(errors="replace")).name == name for a in argv[:2]):
            found.append(pid)
    return found


@pytest.mark.parametrize("threshold, expected", [(["large_swarm_from:=2"], "large swarm"), ([], "defaults")])
def test_sim_launch_gives_the_swarm_wide_nodes_the_profile(ros_domain, processes, cli_env, threshold, expected):
    """ros2 launch lgpf_bringup sim.launch.py: the launch log names the profile, and the sim node's and the
    container's environment hold it from large_swarm_from on (and not below: K = 3 < the default)."""
    launch = start(processes, {k: v for k, v in cli_env.items() if k not in PROFILE_VARIABLES}, "launch",
                   "lgpf_bringup", "sim.launch.py", "robots:=3", *threshold, name="sim_launch")
    names = {}

    def started():
        names.update({n: _executable_pids(launch.pid, n) for n in ("sim_node", "policy_container")})
        return all(names.values())
    wait_for(started, timeout=90, message="sim.launch.py's sim node and container")
    seen = {n: _environ(pids[0]).get("FASTRTPS_DEFAULT_PROFILES_FILE") for n, pids in names.items()}
    wait_for(lambda: "DDS:" in processes.log(launch), timeout=30, message="the launch log's DDS line")
    log = processes.log(launch)
    processes.stop(launch)
    shipped = str((CONFIG / LARGE_SWARM_FILE).resolve())
    if expected == "large swarm":
        assert f"the large-swarm Fast DDS profile {shipped} (K = 3 >= 2)" in log, log
        assert set(seen.values()) == {shipped}, seen
    else:
        assert f"Fast DDS defaults (K = 3 < {dds_profile.LARGE_SWARM_ROBOTS})" in log, log
        assert set(seen.values()) == {None}, seen


# --- it stays on this host --------------------------------------------------------------------------------

TALKER = """
import rclpy, time
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node('dds_profile_talker')
pub = node.create_publisher(String, 'dds_profile_probe', 10)
end = time.monotonic() + 4.0
while time.monotonic() < end:
    pub.publish(String(data='x'))
    rclpy.spin_once(node, timeout_sec=0.1)
"""


def _sent_on(lab, host: str) -> int:
    """Packets sent so far on the lab host's one link (its /proc/net/dev, inside its namespace)."""
    out = subprocess.run(["ip", "netns", "exec", lab.namespaces[host], "cat", "/proc/net/dev"], check=True,
                         capture_output=True, text=True, timeout=30).stdout
    for line in out.splitlines()[2:]:
        name, counters = line.split(":", 1)
        if name.strip() == HOST_IFACE:
            return int(counters.split()[9])
    raise AssertionError(f"no {HOST_IFACE} in the lab host's /proc/net/dev:\n{out}")


def _quiet(lab) -> int:
    """The lab host's sent count once its link has been quiet for 1 s (the kernel's own multicast reports
    after a talker left its groups come within a second or two)."""
    def settled():
        before = _sent_on(lab, "talker")
        time.sleep(1.0)   # the span over which the counter must not move
        return (before,) if _sent_on(lab, "talker") == before else None
    return wait_for(settled, timeout=30, message="the lab host's link to fall quiet")[0]


def _talk(lab, log_dir: Path, env: dict) -> int:
    """Packets the lab host sends on its link while a talker with `env` runs there (about 4 s)."""
    before = _quiet(lab)
    proc = lab.start("talker", [PYTHON, "-c", TALKER], log_dir / f"talker-{len(lab.procs)}.log", env)
    proc.wait(timeout=60)
    assert proc.returncode == 0, Path(proc.log_path).read_text()
    return _sent_on(lab, "talker") - before


def test_the_profile_keeps_dds_on_this_host(tmp_path, ros_domain):
    """With the profile a participant sends nothing on its host's network link, even asked for SUBNET
    discovery; without it, SUBNET discovery does (the check can see a leak). The talker runs on a host of its
    own: a network namespace whose one link goes to a switch namespace, never to this machine's interfaces
    (test/netns_lab.py), with IPv6 off there so that the link carries nothing but what the talker sends."""
    reason = NetnsLab.unavailable()
    if reason:
        pytest.skip(f"the host check needs a network namespace: {reason}")
    with NetnsLab(["talker"], tag=f"lgd{os.getpid() % 10000}") as lab:
        subprocess.run(["ip", "netns", "exec", lab.namespaces["talker"], "sysctl", "-qw",
                        "net.ipv6.conf.all.disable_ipv6=1"], check=True, capture_output=True, timeout=30)
        base = {"FASTDDS_BUILTIN_TRANSPORTS": "DEFAULT"}
        plain = {**base, **{name: "" for name in PROFILE_VARIABLES}}
        shipped = {**base, **{name: str(CONFIG / LARGE_SWARM_FILE) for name in PROFILE_VARIABLES}}
        for range_ in ("LOCALHOST", "SUBNET"):
            sent = [_talk(lab, tmp_path, {**shipped, "ROS_AUTOMATIC_DISCOVERY_RANGE": range_}) for _ in range(2)]
            assert max(sent) == 0, f"{range_}: packets sent on the link per window with the profile: {sent}"
        leak = _talk(lab, tmp_path, {**plain, "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"})
        assert leak > 0, "the control: SUBNET discovery without the profile sent nothing on the link"
        lab.check_isolated()
