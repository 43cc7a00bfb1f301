"""A running LGPF graph stopped by a signal, and whether it stopped cleanly (no tests here:
test_clean_shutdown.py and benchmarks/bench_clean_shutdown.py use it).

One run: start `ros2 launch ...` (or lgpf-up) in a process group of its own, with its ROS log files in
a directory of the run's; wait until it follows goals and the robots move; send the signal as a
terminal's Ctrl-C does (SIGINT to the whole process group: the launch and every node at once) or as
`kill` does (to the launch process alone, which passes it on); wait for the launch to exit; then read
every process's exit from the launch's own lines ("process has finished cleanly" / "process has died
... exit code N") and look for a traceback in every output and log file of the run.

lgpf-up prints no exit status of its nodes, so it runs under LGPF_UP_REPORTING: lgpf_bringup.up.main with
ProcessSet.stop followed by one line per node, 'lgpf-up node NAME pid PID exit CODE' (the statuses the
real ProcessSet collected; nothing else of lgpf-up changes).

lgpf-up starts each node in a session of its own, and SIGKILL to a launcher leaves its nodes running, so
a run's nodes are found (and, when a run goes wrong, ended) by the pids printed for them, not only by
the launcher's process group.
"""
from __future__ import annotations

import dataclasses
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
TRACEBACK = "Traceback (most recent call last)"
STARTED = re.compile(r"\[INFO\] \[([^\]]+)\]: process started with pid \[(\d+)\]")
CLEAN = re.compile(r"\[INFO\] \[([^\]]+)\]: process has finished cleanly \[pid (\d+)\]")
DIED = re.compile(r"\[ERROR\] \[([^\]]+)\]: process has died \[pid (\d+), exit code (-?\d+)")
LGPF_UP_NODE = re.compile(r"^lgpf-up node (\S+) pid (\d+) exit (-?\d+|None)$", re.M)
HOWS = ("sigint-group", "sigterm-group", "sigint-launch", "sigterm-launch")

LGPF_UP_REPORTING = """
import sys
from lgpf_bringup import processes, up
stop = processes.ProcessSet.stop
def reporting_stop(self, *args, **kwargs):
    stop(self, *args, **kwargs)
    for name, proc, _ in self.procs:
        print(f"lgpf-up node {name} pid {proc.pid} exit {proc.poll()}", flush=True)
processes.ProcessSet.stop = reporting_stop
sys.exit(up.main(sys.argv[1:]))
"""


@dataclasses.dataclass
class Stopped:
    """What one signalled run left behind."""
    how: str
    started: dict[str, int]               # process name -> pid
    exits: dict[str, int | None]          # process name -> exit status (None: never seen to exit)
    tracebacks: list[str]                 # 'file: the line after Traceback' for each one found
    launcher_status: int | None           # the launch's (or lgpf-up's) own exit status
    stop_s: float                         # signal to the launcher's exit
    leftover: bool                        # a process of the run still alive after the launcher exited

    @property
    def unclean(self) -> list[str]:
        return sorted(name for name in self.started if self.exits.get(name) != 0)

    @property
    def clean(self) -> bool:
        return bool(self.started) and not self.unclean and not self.tracebacks and not self.leftover

    def summary(self) -> str:
        bad = ", ".join(f"{n} exit {self.exits.get(n)}" for n in self.unclean) or "none"
        return (f"{self.how}: {len(self.started)} processes, unclean: {bad}; tracebacks: {len(self.tracebacks)}"
                f"{' (' + self.tracebacks[0] + ')' if self.tracebacks else ''}; launcher exit {self.launcher_status}, "
                f"stopped in {self.stop_s:.1f} s{'; processes left over' if self.leftover else ''}")


def environment(domain: int, run_dir: Path, base: dict | None = None) -> dict:
    env = dict(os.environ if base is None else base)
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               ROS_LOG_DIR=str(run_dir / "ros_log"), PYTHONUNBUFFERED="1")
    return env


def start(cmd: list[str], run_dir: Path, env: dict) -> subprocess.Popen:
    """cmd in a new session (its own process group), its stdout and stderr in run_dir/out.log."""
    run_dir.mkdir(parents=True, exist_ok=True)
    with open(run_dir / "out.log", "w") as out:
        return subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True, cwd=REPO, env=env)


def lgpf_up_command(*args: str) -> list[str]:
    return [sys.executable, "-c", LGPF_UP_REPORTING, *args]


def signal_and_read(proc: subprocess.Popen, run_dir: Path, how: str, timeout: float = 40.0) -> Stopped:
    """Sends the signal `how` (HOWS), waits up to timeout s for the launcher to exit (then SIGKILLs the
    group), and reads the run."""
    if how not in HOWS:
        raise ValueError(f"how must be one of {HOWS}, got {how!r}")
    sig = signal.SIGINT if how.startswith("sigint") else signal.SIGTERM
    t0 = time.monotonic()
    if how.endswith("group"):
        os.killpg(proc.pid, sig)
    else:
        proc.send_signal(sig)
    try:
        status = proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        status = None
    stop_s = time.monotonic() - t0
    deadline = time.monotonic() + 5.0   # a node may finish a moment after the launcher
    while alive(proc, run_dir) and time.monotonic() < deadline:
        time.sleep(0.05)
    leftover = bool(alive(proc, run_dir))
    end(proc, run_dir)
    return read_run(run_dir, how, status, stop_s, leftover)


def started_pids(run_dir: Path) -> list[int]:
    """The pids the launch (or lgpf-up's reporting stop) printed for its nodes."""
    try:
        out = (run_dir / "out.log").read_text(errors="replace")
    except OSError:
        return []
    return [int(pid) for _, pid in STARTED.findall(out)] + [int(pid) for _, pid, _ in LGPF_UP_NODE.findall(out)]


def alive(proc: subprocess.Popen, run_dir: Path) -> list[int]:
    """The launcher's group and the run's node pids still alive (a pid is checked to be ours: its
    environment names this run's ROS_LOG_DIR)."""
    out = [proc.pid] if _group_alive(proc.pid) else []
    for pid in started_pids(run_dir):
        try:
            environ = Path(f"/proc/{pid}/environ").read_bytes()
        except OSError:
            continue
        if f"ROS_LOG_DIR={run_dir / 'ros_log'}".encode() in environ.split(b"\0"):
            out.append(pid)
    return out


def end(proc: subprocess.Popen, run_dir: Path, grace: float = 30.0) -> None:
    """Ends whatever of the run is still alive: a launcher still running gets SIGINT first (it stops its
    nodes) and grace s; then SIGKILL for the launcher's group and each node left; reaped."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout=grace)
        except subprocess.TimeoutExpired:
            pass
    for pid in alive(proc, run_dir):
        try:
            if pid == proc.pid:
                os.killpg(pid, signal.SIGKILL)
            else:
                os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    if proc.poll() is None:
        proc.wait(timeout=10)


def read_run(run_dir: Path, how: str, status: int | None, stop_s: float, leftover: bool) -> Stopped:
    out = (run_dir / "out.log").read_text(errors="replace")
    started, exits = {}, {}
    for name, pid in STARTED.findall(out):
        started[name], exits[name] = int(pid), None
    for name, _ in CLEAN.findall(out):
        exits[name] = 0
    for name, _, code in DIED.findall(out):
        exits[name] = int(code)
    for name, pid, code in LGPF_UP_NODE.findall(out):   # lgpf-up: its nodes, as the reporting stop printed them
        started.setdefault(name, int(pid))
        exits[name] = None if code == "None" else int(code)
    return Stopped(how, started, exits, find_tracebacks(run_dir), status, stop_s, leftover)


def find_tracebacks(run_dir: Path) -> list[str]:
    """'path: the exception line' of every Python traceback in any file under run_dir."""
    found = []
    for path in sorted(p for p in run_dir.rglob("*") if p.is_file()):
        lines = path.read_text(errors="replace").splitlines()
        for i, line in enumerate(lines):
            if TRACEBACK in line:
                tail = next((l for l in lines[i + 1:i + 60] if re.search(r"(Error|Exception|Interrupt)\b", l)
                             and not l.lstrip("[] -0123456789a-z_").startswith("File")), "")
                found.append(f"{path.relative_to(run_dir)}: {tail.strip()[:200]}")
    return found


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
        return True
    except (ProcessLookupError, PermissionError):
        return False


def follow_goals(probe, robots: int, prompt: str | None = "a circle", timeout: float = 120.0,
                 completions: int = 5) -> None:
    """Publishes prompt on /lgpf/prompt (again every 10 s until an answer: a publisher that has not
    matched the synth node yet loses it) and waits until /lgpf/goals holds `robots` goals and
    /lgpf/completion has been published `completions` times since, with a velocity offset seen from every
    robot's policy: the graph runs a formation, every process of it up.
    prompt None: someone else (lgpf-up) publishes it. TimeoutError past timeout s."""
    from geometry_msgs.msg import PoseArray, TwistStamped
    from std_msgs.msg import Float32, String

    from helpers import BEST_EFFORT, LATCHED, RELIABLE

    goals = probe.subscribe("/lgpf/goals", PoseArray, LATCHED)
    completion = probe.subscribe("/lgpf/completion", Float32, RELIABLE)
    offsets = [probe.subscribe(f"/robot_{i}/velocity_offset", TwistStamped, BEST_EFFORT, keep=1)
               for i in range(robots)]
    pub = probe.publisher("/lgpf/prompt", String, RELIABLE) if prompt is not None else None
    deadline, sent, seen = time.monotonic() + timeout, -1e9, None
    while time.monotonic() < deadline:
        # every robot's policy answering (and, per robot, its bridge observing): each process is up
        if seen is None and goals and len(goals[-1].poses) == robots and all(offsets):
            seen = probe.count("/lgpf/completion")
        if seen is not None and probe.count("/lgpf/completion") >= seen + completions:
            return
        if pub is not None and seen is None and pub.get_subscription_count() > 0 and time.monotonic() - sent > 10:
            pub.publish(String(data=prompt))
            sent = time.monotonic()
        time.sleep(0.05)
    raise TimeoutError(f"no formation running within {timeout:.0f} s: {len(goals[-1].poses) if goals else 0} goals, "
                       f"{len(completion)} completion messages, offsets from {sum(map(bool, offsets))} robots")
