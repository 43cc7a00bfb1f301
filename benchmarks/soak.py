"""Soak run: the full simulation graph (synth node, sim node, K policy nodes in one container) at
K = 30 for N minutes of simulated time, a new prompt every simulated minute. Prints, per minute, the
resident memory (RSS) of every process, the missed control cycles, and whether that minute's shape
was formed; then a verdict on the three criteria:

- memory: no process grows by more than --rss-growth-mb (default 20 MiB) from the end of the first
  minute (start-up and first-use allocations) to the end;
- control: at most --missed-bound (default 1 %) of robot-steps miss their cycle, i.e. the robot's
  latest velocity offset is older than one step when the sim steps (lgpf_sim SimWorld.missed_cycles);
- formation: every prompt's shape reaches completion >= 0.95 within its minute.

DDS stays on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, a per-run ROS_DOMAIN_ID).

Run: python benchmarks/soak.py                      # 3 simulated minutes (the short default)
     python benchmarks/soak.py --minutes 30         # the long soak
     python benchmarks/soak.py --checkpoint runs/pic_k30/best.npz --shield --lockstep
     python benchmarks/soak.py --minutes 30 --assist --shield   # the safe configuration (docs/RELIABILITY.md)
     python benchmarks/soak.py --minutes 30 --rate-factor 4 --lockstep --config-dir DIR   # DIR/swarm.yaml: the sensed actor
Exit status 0 when every criterion holds, 1 otherwise, 2 when the graph could not run.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path


os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(5 + os.getpid() % 90))
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
if os.environ.get("VIRTUAL_ENV") and not os.environ.get("AMENT_PREFIX_PATH"):
    os.environ["AMENT_PREFIX_PATH"] = os.environ["VIRTUAL_ENV"]

ROOT = Path(__file__).resolve().parents[1]
for pkg in ("lgpf_ros", "lgpf_sim", "lgpf_policy", "lgpf_pattern_synth", "lgpf_bringup"):
    sys.path.insert(0, str(ROOT / "src" / pkg))

from lgpf_pattern_synth.chain import FormationHold  # noqa: E402
from lgpf_bringup.graph import GraphPlan  # noqa: E402
from lgpf_bringup.processes import (BringupError, ProcessSet, config_dir, interrupt_on_signals,  # noqa: E402
                                    node_commands, raise_if_interrupted, tail)

PROMPTS = ["a circle", "the letter R", "a square", "a heart", "the letter E", "a star", "a triangle",
           "the letter L", "an ellipse", "the letter Z"]
FORMED = 0.95
HOLD = 1.0     # formed = completion >= FORMED for this long (sim s), as the synth node's hold_time


def rss_mib(pid: int) -> float | None:
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


class SoakMonitor:
    """rclpy node: prompts out; sim time, completion, goal sets and the sim's diagnostics in."""

    def __init__(self, robots: int):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseArray
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import Float32, String

        self.rclpy, self.String, self.robots = rclpy, String, robots
        self.node = rclpy.create_node("lgpf_soak")
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.prompt_pub = self.node.create_publisher(String, "/lgpf/prompt", 10)
        self.sim_time, self.completion, self.goal_sets, self.sim_values, self.synth_message = 0.0, None, 0, {}, ""
        # the synth node's own rule, so a stale report about the previous set does not count
        self.hold, self.formed = FormationHold(FORMED, HOLD), False
        self.node.create_subscription(Clock, "/clock", self.on_clock, 10)
        self.node.create_subscription(Float32, "/lgpf/completion", self.on_completion, 10)
        self.node.create_subscription(PoseArray, "/lgpf/goals", self.on_goals, latched)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self.on_diagnostics, 50)

    def on_clock(self, msg):
        self.sim_time = msg.clock.sec + 1e-9 * msg.clock.nanosec

    def on_completion(self, msg):
        self.completion = float(msg.data)
        self.formed = self.hold.update(self.completion, self.sim_time)

    def on_goals(self, msg):
        self.goal_sets += 1
        self.completion, self.formed = None, False
        self.goals_at = self.sim_time
        self.hold.reset(self.sim_time)

    def on_diagnostics(self, msg):
        for s in msg.status:
            if s.name == "lgpf_sim":
                self.sim_values = {kv.key: kv.value for kv in s.values}
            elif s.name.startswith("lgpf_pattern_synth"):
                self.synth_message = s.message

    def ready(self) -> bool:
        n = self.node
        if self.prompt_pub.get_subscription_count() < 1 or n.count_publishers("/clock") < 1:
            return False
        return all(n.count_publishers(f"/robot_{i}/velocity_offset") >= 1 and
                   n.count_subscribers(f"/robot_{i}/velocity_offset") >= 1 for i in range(self.robots))

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.rclpy.spin_once(self.node, timeout_sec=max(0.0, min(0.05, end - time.monotonic())))


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--minutes", type=float, default=3.0, help="simulated minutes (one prompt each)")
    p.add_argument("--robots", type=int, default=30)
    p.add_argument("--checkpoint", default=None, help="actor .npz or shipped name (default: config/policy.yaml)")
    p.add_argument("--rate-factor", type=float, default=1.0, help="simulated seconds per wall second")
    p.add_argument("--shield", action="store_true", help="sim node shield on")
    p.add_argument("--assist", type=float, nargs="?", const=10.0, default=None, metavar="PATIENCE",
                   help="sim node finishing assist on: robots off every goal for PATIENCE simulated s (default 10) "
                        "are pulled to the uncovered goals")
    p.add_argument("--lockstep", action="store_true",
                   help="sim steps wait for every policy's answer (bounded): a loaded machine slows the sim "
                        "(real-time factor) instead of missing cycles")
    p.add_argument("--rss-growth-mb", type=float, default=20.0)
    p.add_argument("--missed-bound", type=float, default=0.01, help="largest share of robot-steps missed")
    p.add_argument("--log-dir", type=Path, default=None)
    p.add_argument("--config-dir", default=None,
                   help="directory with swarm.yaml, sim.yaml, ... (default: the repository's config/), e.g. one "
                        "whose swarm.yaml sets observation: paper for the paper's PIC actors")
    return p.parse_args(argv)


def run_soak(ns):
    """Starts the graph, sends a prompt every simulated minute and samples memory, missed cycles and
    formation at the end of each. Returns (rows, shapes, process names), or None when the graph failed."""
    cdir = config_dir(ns.config_dir)
    plan = GraphPlan(ns.robots, "holonomic", "container", ns.rate_factor, ns.checkpoint, lockstep=ns.lockstep,
                     shield=ns.shield, assist=ns.assist)
    tmp = Path(tempfile.mkdtemp(prefix="lgpf-soak-"))
    log_dir = ns.log_dir or tmp
    log_dir.mkdir(parents=True, exist_ok=True)
    commands = node_commands(plan.nodes(cdir), log_dir)
    minutes = max(1, int(round(ns.minutes)))
    print(f"# soak: {ns.robots} robots, {minutes} simulated minute(s) at {ns.rate_factor:g}x real time, "
          f"a new prompt every simulated minute; checkpoint {ns.checkpoint or '(config/policy.yaml)'}; "
          f"shield {'on' if ns.shield else 'off'}; "
          f"assist {'off' if ns.assist is None else f'after {ns.assist:g} s'}{'; lockstep' if ns.lockstep else ''}; "
          f"ROS_DOMAIN_ID {os.environ['ROS_DOMAIN_ID']}; logs {log_dir}",
          flush=True)

    import rclpy
    from rclpy.signals import SignalHandlerOptions
    procs = ProcessSet(log_dir, dict(os.environ))
    rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
    interrupt_on_signals()
    monitor = None
    rows, shapes, names = [], [], []
    try:
        for name, argv_ in commands:
            procs.start(name, argv_)
        names = [name for name, _ in commands] + ["soak (this process)"]
        monitor = SoakMonitor(ns.robots)
        deadline = time.monotonic() + 60 + 2 * ns.robots
        while not monitor.ready():
            if procs.dead() or time.monotonic() > deadline:
                dead = ", ".join(f"{n} exit {c}" for n, c, _ in procs.dead())
                raise BringupError("the graph did not come up: " + (dead or "timeout"))
            monitor.spin(0.2)
            raise_if_interrupted()
        wall0 = time.monotonic()
        print(f"graph up in {wall0 - (deadline - 60 - 2 * ns.robots):.1f} s: {len(commands)} processes", flush=True)

        def sample(minute, label, formed_at, best):
            pids = procs.pids() + [os.getpid()]
            v = monitor.sim_values
            rows.append({"minute": minute, "sim_time": monitor.sim_time, "wall": time.monotonic() - wall0,
                         "rss": [rss_mib(pid) for pid in pids],
                         "missed": int(v.get("missed_cycles", 0)), "robot_steps": int(v.get("robot_steps", 0)),
                         "rtf": v.get("real_time_factor", "?"), "collisions": v.get("collisions", "?")})
            if label is not None:
                shapes.append({"minute": minute, "prompt": label, "formed_at": formed_at, "best": best,
                               "synth": monitor.synth_message,
                               "collisions": None if v.get("collisions") is None else int(float(v["collisions"]))})

        sample(0, None, None, None)
        for minute in range(1, minutes + 1):
            prompt = PROMPTS[(minute - 1) % len(PROMPTS)]
            sets_before = monitor.goal_sets
            start = monitor.sim_time
            monitor.prompt_pub.publish(monitor.String(data=prompt))
            formed_at, best = None, 0.0
            while monitor.sim_time < start + 60.0:
                monitor.spin(0.1)
                raise_if_interrupted()
                if procs.dead():
                    raise BringupError("a node died: " + ", ".join(f"{n} exit {c}" for n, c, _ in procs.dead()))
                if monitor.goal_sets > sets_before and monitor.completion is not None and monitor.hold.armed:
                    best = max(best, monitor.completion)
                    if formed_at is None and monitor.formed:
                        formed_at = monitor.hold.above_since - monitor.goals_at
            sample(minute, prompt, formed_at, best)
            r = rows[-1]
            print(f"minute {minute}: {prompt!r}: " + (f"formed after {formed_at:.1f} s" if formed_at is not None
                                                        else f"not formed (best completion {best:.2f})")
                  + f"; missed {r['missed'] - rows[-2]['missed']} of {r['robot_steps'] - rows[-2]['robot_steps']} "
                  f"robot-steps; wall {r['wall']:.0f} s", flush=True)
    except BringupError as e:
        print(f"soak: {e}", file=sys.stderr)
        for name, code, log in procs.dead()[:3]:
            print(f"--- {name} (exit {code}):\n{tail(log)}", file=sys.stderr)
        return None
    except KeyboardInterrupt:
        print("soak: interrupted", file=sys.stderr)
    finally:
        if monitor is not None:
            monitor.node.destroy_node()
        rclpy.try_shutdown()
        procs.stop()
    return rows, shapes, names


def report(ns, rows, shapes, names) -> int:
    """The tables and the verdict; 0 when every criterion holds, else 1."""
    print("\n## memory (RSS, MiB) at the end of each simulated minute")
    print("| minute | sim s | wall s | " + " | ".join(names) + " |")
    print("|" + " --- |" * (3 + len(names)))
    for r in rows:
        print(f"| {r['minute']} | {r['sim_time']:.0f} | {r['wall']:.0f} | "
              + " | ".join("-" if v is None else f"{v:.1f}" for v in r["rss"]) + " |")
    base = rows[1] if len(rows) > 2 else rows[0]
    growth = [None if a is None or b is None else b - a for a, b in zip(base["rss"], rows[-1]["rss"])]
    worst = max((g for g in growth if g is not None), default=0.0)
    missed = rows[-1]["missed"] - rows[0]["missed"]
    steps = rows[-1]["robot_steps"] - rows[0]["robot_steps"]
    share = missed / steps if steps else 1.0
    formed = sum(s["formed_at"] is not None for s in shapes)
    print("\n## shapes")
    print("| minute | prompt | formed (completion >= 0.95) | time to formation (sim s) | best completion "
          "| collision pair-steps |")
    print("| --- | --- | --- | --- | --- | --- |")
    for s in shapes:
        t = "-" if s["formed_at"] is None else f"{s['formed_at']:.1f}"
        print(f"| {s['minute']} | {s['prompt']} | {'yes' if s['formed_at'] is not None else 'no'} | {t} "
              f"| {s['best']:.2f} | {'?' if s['collisions'] is None else s['collisions']} |")
    ok_mem = worst <= ns.rss_growth_mb
    ok_missed = share <= ns.missed_bound
    ok_formed = formed == len(shapes)
    print(f"\nmemory: largest growth from minute {base['minute']} to the end {worst:+.1f} MiB "
          f"(bound {ns.rss_growth_mb:g} MiB) -> {'ok' if ok_mem else 'EXCEEDED'}")
    print(f"control: {missed} missed cycles of {steps} robot-steps = {100 * share:.2f} % "
          f"(bound {100 * ns.missed_bound:g} %) -> {'ok' if ok_missed else 'EXCEEDED'}; "
          f"sim real-time factor at the end {rows[-1]['rtf']}")
    print(f"formation: {formed} of {len(shapes)} shapes formed -> {'ok' if ok_formed else 'NOT all formed'}; "
          f"collision pair-steps over all goal sets (sim metric, as last reported in each minute): "
          f"{sum(s['collisions'] for s in shapes if s['collisions'] is not None)}")
    return 0 if ok_mem and ok_missed and ok_formed else 1


def main(argv=None) -> int:
    ns = parse_args(argv)
    result = run_soak(ns)
    if result is None or len(result[0]) < 2:
        return 2
    return report(ns, *result)


if __name__ == "__main__":
    sys.exit(main())
