"""K TurtleBot-class bases in MuJoCo (test/mujoco_world.py, pip `mujoco`) driven only through the bridge's
real topics: `ros2 launch lgpf_bringup bridge.launch.py mode:=cmd_vel`, the policies
(`policies.launch.py processes:=container`) and the synth node (`synth.launch.py`) beside
test/mujoco_node.py, which takes robot_<i>/cmd_vel and publishes robot_<i>/pose (with noise and delay
as options). Per run: whether and when the shape formed (completion 1.0 held --hold s, wall seconds from
the goals), the robot pairs whose chassis touched and the closest centres, the commands the bases had to
clip, and over the --after s after forming: the lowest completion, and from --settle s after forming the
largest drift of a robot (per 10 s),
the median angular speed over robots and samples (true poses, 10 Hz), the policies' offsets |u| and how
many robots drifted more than 2 cm per 10 s, and the fewest robots the bridge held on goals (goal_hold).

    python benchmarks/bench_mujoco_bridge.py [--seeds 0 1 2 3 4] [--prompts "a circle" "the letter E" "a heart"]
        [--noise 0 0.01] [--delay 0.075] [--after 30] [--bridge-args clearance:=0.0 ...] [--keep DIR]

Each run that touched prints which pairs began touching when (s from the goals); --keep DIR keeps each
run's records (the MuJoCo node's true poses and wheel speeds at 10 Hz, the touches; the goals).
"""
import argparse
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(5 + os.getpid() % 90))
REPO = Path(__file__).resolve().parents[1]


def stop(proc):
    try:
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(timeout=20)
    except (ProcessLookupError, subprocess.TimeoutExpired):
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()


def one_run(args, prompt, seed, noise, workdir):
    import rclpy
    from geometry_msgs.msg import PoseArray
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float32, String
    record = Path(workdir) / f"run_{prompt.replace(' ', '_')}_{seed}_{noise}.npz"
    k = args.robots
    commands = [
        [sys.executable, str(REPO / "test" / "mujoco_node.py"), "--robots", str(k), "--start-seed", str(seed),
         "--noise", str(noise), "--delay", str(args.delay if noise else 0.0), "--record", str(record)],
        ["ros2", "launch", "lgpf_bringup", "bridge.launch.py", f"robots:={k}", "mode:=cmd_vel",
         *([f"checkpoint:={args.checkpoint}"] if args.checkpoint else []), *args.bridge_args],
        ["ros2", "launch", "lgpf_bringup", "policies.launch.py", f"robots:={k}", "processes:=container", f"seed:={seed}",
         *([f"checkpoint:={args.checkpoint}"] if args.checkpoint else [])],
        ["ros2", "launch", "lgpf_bringup", "synth.launch.py"],
    ]
    procs = [subprocess.Popen(c, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
             for c in commands]
    rclpy.init(args=[])   # not the benchmark's argv: --bridge-args name:=value would read as remap rules
    node = rclpy.create_node("bench_mujoco_bridge")
    state = {"goals": None, "c": None, "after": []}
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(PoseArray, "/lgpf/goals", lambda m: state.update(
        goals=(time.time(), len(m.poses)), goal_xy=[(q.position.x, q.position.y) for q in m.poses]), latched)

    def on_completion(m):
        state["c"] = m.data
        if state.get("formed_at"):
            state["after"].append(m.data)
    node.create_subscription(Float32, "/lgpf/completion", on_completion, 10)
    from geometry_msgs.msg import TwistStamped
    offsets = []

    def on_offset(m, i):
        if state.get("formed_at"):
            offsets.append(float(np.hypot(m.twist.linear.x, m.twist.linear.y)))
    for i in range(k):
        node.create_subscription(TwistStamped, f"/robot_{i}/velocity_offset", lambda m, i=i: on_offset(m, i),
                                 QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT))
    from diagnostic_msgs.msg import DiagnosticArray

    def on_diagnostics(m):
        for status in m.status:
            if status.name == "lgpf_robot_bridge" and state.get("formed_at"):
                state.setdefault("held", []).append(int({kv.key: kv.value for kv in status.values}["held_on_goals"]))
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 10)
    pub = node.create_publisher(String, "/lgpf/prompt", 10)
    start, sent, above, formed = time.time(), 0.0, None, None
    try:
        while time.time() - start < args.startup + args.timeout:
            rclpy.spin_once(node, timeout_sec=0.05)
            now = time.time()
            if state["goals"] is None:
                if pub.get_subscription_count() and now - sent > 5.0:
                    pub.publish(String(data=prompt))
                    sent = now
                continue
            t0 = state["goals"][0]
            if formed is None:
                if now - t0 > args.timeout:
                    break
                if state["c"] == 1.0:
                    above = above or now
                    if now - above >= args.hold:
                        formed, state["formed_at"] = above - t0, above
                else:
                    above = None
            elif now - state["formed_at"] >= args.after:
                break
    finally:
        node.destroy_node()
        rclpy.shutdown()
        for p in reversed(procs):
            stop(p)
    out = {"formed": formed, "final": state["c"], "goals": state["goals"][1] if state["goals"] else 0}
    if state.get("held"):
        out["held_min"] = min(state["held"])
    if offsets:
        out["offset_median"] = float(np.median(offsets))
        out["offset_p90"] = float(np.percentile(offsets, 90))
    if args.keep:
        np.savez(record.with_suffix(".run.npz"), goals=np.array(state.get("goal_xy", [])).reshape(-1, 2),
                 goals_at=state["goals"][0] if state["goals"] else np.nan, formed_at=state.get("formed_at") or np.nan)
    if record.is_file():
        r = np.load(record)
        out.update(pairs=len(r["pairs"]), closest=float(r["closest"]), clipped=int(r["clipped"]),
                   commands=int(r["commands"]))
        if state["goals"] and "touches" in r:
            out["touches"] = [(float(w - state["goals"][0]), int(a), int(b)) for w, a, b in r["touches"]]
        if formed is not None:
            t, poses = r["t"], r["poses"]
            after = (t >= state["formed_at"] + args.settle) & (t <= state["formed_at"] + args.after)
            if after.sum() > 2:
                p = poses[after]
                span = t[after][-1] - t[after][0]
                drift = np.hypot(*(p[-1, :, :2] - p[0, :, :2]).T) * (10.0 / max(span, 1e-9))   # per 10 s
                turn = np.abs(np.diff(np.unwrap(p[:, :, 2], axis=0), axis=0)) / np.diff(t[after])[:, None]
                out.update(drift_max=float(drift.max()), drifting=int((drift > 0.02).sum()),
                           turn_median=float(np.median(turn)),
                           after_min=min(state["after"]) if state["after"] else None, after_s=float(span))
    return out


def scenario_arguments(p, clock="wall"):
    """The runs' arguments this benchmark and bench_bridge_loop.py share (the same starts, goals and noise)."""
    p.add_argument("--robots", type=int, default=10)
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    p.add_argument("--prompts", nargs="+", default=["a circle", "the letter E", "a heart"])
    p.add_argument("--noise", type=float, nargs="+", default=[0.0, 0.01], help="pose noise, m per axis")
    p.add_argument("--delay", type=float, default=0.075, help="s of pose delay (with noise)")
    p.add_argument("--timeout", type=float, default=60.0, help=f"{clock} s from the goals to form")
    p.add_argument("--hold", type=float, default=1.0)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    scenario_arguments(p)
    p.add_argument("--startup", type=float, default=60.0)
    p.add_argument("--after", type=float, default=30.0, help="wall s watched after forming")
    p.add_argument("--settle", type=float, default=2.0, help="drift and turning counted from this many s after forming")
    p.add_argument("--checkpoint", default="", help="the actor (policies and the bridge's observation); '' = the files'")
    p.add_argument("--bridge-args", nargs="*", default=[], help="more bridge.launch.py arguments")
    p.add_argument("--keep", default="", help="a folder to keep each run's records in (the MuJoCo node's .npz: true "
                                              "poses, wheel speeds, when pairs began touching; .run.npz: goals, times)")
    args = p.parse_args(argv)
    print(f"# MuJoCo bases behind bridge.launch.py mode:=cmd_vel {' '.join(args.bridge_args)}, actor "
          f"{args.checkpoint or 'the default'}, K = {args.robots}, "
          f"formed = completion 1.0 held {args.hold:g} s within {args.timeout:g} s; after: {args.after:g} s watched "
          f"(drift, turning from {args.settle:g} s)",
          flush=True)
    print(f"{'prompt':14s} {'noise':>5s} {'seed':>4s} {'formed_s':>8s} {'pairs':>5s} {'closest':>7s} "
          f"{'clip%':>6s} {'min_c_after':>11s} {'drift/10s':>9s} {'med_w':>6s} {'med|u|':>6s} {'p90|u|':>6s} {'drifting':>8s} {'min_held':>8s}",
          flush=True)
    with tempfile.TemporaryDirectory() as scratch:
        workdir = args.keep or scratch
        Path(workdir).mkdir(parents=True, exist_ok=True)
        for noise in args.noise:
            for prompt in args.prompts:
                rows = []
                for seed in args.seeds:
                    r = one_run(args, prompt, seed, noise, workdir)
                    rows.append(r)
                    f = lambda key, fmt: format(r[key], fmt) if r.get(key) is not None else "-"  # noqa: E731
                    clip = 100.0 * r["clipped"] / max(r["commands"], 1) if "commands" in r else float("nan")
                    print(f"{prompt:14s} {noise:5.3f} {seed:4d} {f('formed', '8.1f')} {f('pairs', '5d')} "
                          f"{f('closest', '7.3f')} {clip:6.2f} {f('after_min', '11.2f')} {f('drift_max', '9.3f')} "
                          f"{f('turn_median', '6.3f')} {f('offset_median', '6.3f')} {f('offset_p90', '6.3f')} {f('drifting', '8d')} {f('held_min', '8d')}",
                          flush=True)
                    if r.get("touches"):
                        print("#   touched: " + ", ".join(f"robots {a}-{b} at {w:.1f} s" for w, a, b in r["touches"]),
                              flush=True)
                formed = [r["formed"] for r in rows if r["formed"] is not None]
                print(f"# {prompt!r} noise {noise}: formed {len(formed)}/{len(rows)}"
                      + (f", median {statistics.median(formed):.1f} s" if formed else ""), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
