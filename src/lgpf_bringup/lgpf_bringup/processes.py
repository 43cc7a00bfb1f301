"""The graph's processes on this machine (ROS-free): where the parameter files and the executables are,
each node's command line, the children in their own process groups, and the signals that stop them."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml

from lgpf_ros.parameter_files import SWARM_FILE, installed_config_dir
from lgpf_bringup.graph import GraphNode

PACKAGE_DIR = Path(__file__).resolve().parents[1]   # src/lgpf_bringup in a source checkout
REPO_CONFIG = PACKAGE_DIR / "config"     # the swarm's parameter files (source checkout)
REPO_INSTALL = PACKAGE_DIR.parents[1] / "install"

# executable -> (package, python -m module [, extra argument]) for hosts without the install tree
EXECUTABLES = {
    "synth_node": ("lgpf_pattern_synth", ["lgpf_pattern_synth.synth_node"]),
    "sim_node": ("lgpf_sim", ["lgpf_sim.node.sim_node"]),
    "policy_node": ("lgpf_policy", ["lgpf_policy.policy_node"]),
    "policy_container": ("lgpf_policy", ["lgpf_policy.policy_node", "--container"]),
    "bridge_node": ("lgpf_robot_bridge", ["lgpf_robot_bridge.bridge_node"]),
    "web_view": ("lgpf_sim", ["lgpf_sim.node.web_node"]),
    "formation_node": ("lgpf_robot_bridge", ["lgpf_robot_bridge.formation_node"]),
    "pose_relay": ("lgpf_robot_bridge", ["lgpf_robot_bridge.pose_relay_node"]),
}


class BringupError(RuntimeError):
    """The graph could not be started (missing files, a node that died, a graph that never formed)."""


def config_dir(explicit: str | None = None) -> Path:
    """Where the parameter files are: --config-dir, else the installed share/lgpf_bringup/config, else
    the source checkout's src/lgpf_bringup/config."""
    if explicit:
        if not (Path(explicit) / SWARM_FILE).is_file():
            raise BringupError(f"--config-dir {explicit}: no {SWARM_FILE} there")
        return Path(explicit)
    candidates = [Path(c) for c in (installed_config_dir(), REPO_CONFIG) if c]
    for c in candidates:
        if (c / SWARM_FILE).is_file():
            return c
    raise BringupError(f"no {SWARM_FILE} in {', '.join(map(str, candidates))}; pass --config-dir")


def executable(name: str) -> list[str]:
    """argv prefix of a node executable: install/<pkg>/lib/<pkg>/<name> when built, else python -m."""
    package, module = EXECUTABLES[name]
    prefixes = []
    try:
        from ament_index_python.packages import get_package_prefix
        prefixes.append(Path(get_package_prefix(package)))
    except Exception:
        pass
    prefixes.append(REPO_INSTALL / package)
    for prefix in prefixes:
        path = prefix / "lib" / package / name
        if path.is_file() and os.access(path, os.X_OK):
            return [str(path)]
    return [sys.executable, "-m", *module]


def nested(parameters: dict) -> dict:
    """{'diff_drive.substep': 0.02} -> {'diff_drive': {'substep': 0.02}} (the parameter-file layout)."""
    out: dict = {}
    for name, value in parameters.items():
        *path, last = name.split(".")
        d = out
        for part in path:
            d = d.setdefault(part, {})
        d[last] = value
    return out


def node_commands(nodes: list[GraphNode], log_dir: Path) -> list[tuple[str, list[str]]]:
    """(label, argv) of each node process: its files, then its values in <log_dir>/<label>.params.yaml."""
    cmds = []
    for node in nodes:
        values = log_dir / f"{node.label}.params.yaml"
        values.write_text(yaml.safe_dump({"/**": {"ros__parameters": nested(node.parameters)}}, sort_keys=False))
        argv = executable(node.executable) + ["--ros-args"]
        if node.namespace:
            argv += ["-r", f"__ns:=/{node.namespace}"]
        for f in [*node.files, values]:
            argv += ["--params-file", str(f)]
        cmds.append((node.label, argv))
    return cmds


_signalled = [False]
"""Whether a stop signal came since interrupt_on_signals: a plain flag, which the handler sets without a lock (a
signal handler runs between any two bytecodes of the main thread, so also inside a lock the signal before it holds,
as threading.Event.set's)."""


def interrupt_on_signals() -> None:
    """SIGINT (Ctrl-C) and SIGTERM (kill, a CI timeout) raise KeyboardInterrupt, so the caller's finally
    stops the graph's process groups instead of leaving the nodes running. Installed explicitly: a
    process started in the background by a shell inherits SIGINT ignored, and Python then keeps it so.
    The signal is also remembered, for raise_if_interrupted: a KeyboardInterrupt raised while Python runs
    a callback it guards (an import lock's, a weakref's) is printed as ignored and lost."""
    _signalled[0] = False

    def on_signal(signum, frame):
        _signalled[0] = True
        raise KeyboardInterrupt
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)


def raise_if_interrupted() -> None:
    """KeyboardInterrupt if a signal came since interrupt_on_signals, in case its own one was lost;
    the loops that wait on the graph call it every turn."""
    if _signalled[0]:
        raise KeyboardInterrupt


class ProcessSet:
    """Children in their own process groups; stop() sends SIGINT, then SIGTERM, then SIGKILL."""

    def __init__(self, log_dir: Path, env: dict):
        self.log_dir, self.env = log_dir, env
        self.procs: list[tuple[str, subprocess.Popen, Path]] = []

    def start(self, name: str, argv: list[str], extra_env: dict | None = None) -> None:
        """Starts argv in its own process group, in the set's environment with extra_env on top."""
        log = self.log_dir / f"{name}.log"
        with open(log, "w") as out:
            proc = subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                    start_new_session=True, env={**self.env, **(extra_env or {})})
        self.procs.append((name, proc, log))

    def dead(self) -> list[tuple[str, int, Path]]:
        return [(n, p.returncode, log) for n, p, log in self.procs if p.poll() is not None]

    def pids(self) -> list[int]:
        return [p.pid for _, p, _ in self.procs if p.poll() is None]

    def stop(self, grace: float = 5.0) -> None:
        for sig, wait in ((signal.SIGINT, grace), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
            alive = [p for _, p, _ in self.procs if p.poll() is None]
            if not alive:
                return
            for p in alive:
                try:
                    os.killpg(p.pid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + wait
            for p in alive:
                try:
                    p.wait(timeout=max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    pass


def tail(path: Path, lines: int = 15) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return ""


def cpu_seconds(pids: list[int]) -> float:
    """User + system CPU seconds of the processes (Linux /proc)."""
    total = 0.0
    tick = os.sysconf("SC_CLK_TCK")
    for pid in pids:
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            total += (int(fields[11]) + int(fields[12])) / tick
        except (OSError, IndexError, ValueError):
            pass
    return total


def local_dds_environment() -> dict:
    """The environment of the nodes: DDS on this machine, this run's domain id (also set here)."""
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")   # DDS stays on this machine
    env.setdefault("ROS_DOMAIN_ID", str(5 + os.getpid() % 90))
    os.environ.update({k: env[k] for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_DOMAIN_ID")})
    return env


def check_alive(procs: ProcessSet, reported: set) -> None:
    """Raises BringupError when a process the graph cannot do without has exited. A robot's own policy
    process (per-robot mode) may die: that robot holds still (the sim's command timeout) and the others
    carry on, as in a hand-started graph; it is reported once, and only all of them dead is fatal."""
    dead = procs.dead()
    policies = [name for name, _, _ in procs.procs if name.startswith("policy_") and name != "policy_container"]
    some_policies_alive = sum(name in policies for name, _, _ in dead) < len(policies)
    for name, code, log in dead:
        if name in policies and some_policies_alive:
            if name not in reported:
                reported.add(name)
                print(f"lgpf-up: {name} exited with status {code} (log: {log}); robot_{name.split('_')[1]} "
                      f"holds still, the others carry on", file=sys.stderr, flush=True)
            continue
        raise BringupError(f"{name} exited with status {code} (log: {log})")
