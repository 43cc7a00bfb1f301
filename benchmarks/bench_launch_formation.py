"""K robots form a shape through `ros2 launch lgpf_bringup sim.launch.py` (the real ROS 2 CLI), as a ROS
user starts the graph: how often, and how fast, per arrangement. Needs the CLI on PATH (on this
machine: source "$VIRTUAL_ENV/opt/ros2cli/setup.bash" after scripts/ros_env.sh).

Each run: `ros2 launch ... seed:=s start_seed:=s` in its own process group, the prompt published once
the synth node listens, then /lgpf/completion watched: formed = completion 1.0 held for --hold wall s;
seconds are wall seconds from the first goal set. The launch is stopped by process group after each run.

    python benchmarks/bench_launch_formation.py [--runs 10] [--robots 10] [--prompt "a circle"]
        [--within 60] [--arrangements diff_drive:target_position diff_drive:cmd_vel holonomic:-] [--assist false]
        [--checkpoint imitation_assigned]
"""
import argparse
import os
import signal
import statistics
import subprocess
import sys
import time

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(5 + os.getpid() % 90))


def one_run(args, dynamics, mode, seed):
    import rclpy
    from std_msgs.msg import Float32, String
    from geometry_msgs.msg import PoseArray
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    cmd = ["ros2", "launch", "lgpf_bringup", "sim.launch.py", f"robots:={args.robots}", f"dynamics:={dynamics}",
           f"seed:={seed}", f"start_seed:={seed}"] + ([f"mode:={mode}"] if mode != "-" else []) \
        + ([f"assist:={args.assist}"] if args.assist else []) \
        + ([f"checkpoint:={args.checkpoint}"] if args.checkpoint else [])
    launch = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    rclpy.init()
    node = rclpy.create_node("bench_launch_formation")
    state = {"goals": None, "c": None}
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(PoseArray, "/lgpf/goals", lambda m: state.update(goals=(time.monotonic(), len(m.poses))),
                             latched)
    node.create_subscription(Float32, "/lgpf/completion", lambda m: state.update(c=m.data), 10)
    prompt = node.create_publisher(String, "/lgpf/prompt", 10)
    start, sent, above, formed = time.monotonic(), 0.0, None, None
    try:
        while time.monotonic() - start < args.startup + args.timeout:
            rclpy.spin_once(node, timeout_sec=0.05)
            now = time.monotonic()
            if state["goals"] is None:
                if prompt.get_subscription_count() and now - sent > 5.0:
                    prompt.publish(String(data=args.prompt))
                    sent = now
                continue
            t0 = state["goals"][0]
            if now - t0 > args.timeout:
                break
            if state["c"] == 1.0:
                above = above or now
                if now - above >= args.hold:
                    formed = above - t0
                    break
            else:
                above = None
    finally:
        node.destroy_node()
        rclpy.shutdown()
        try:
            os.killpg(launch.pid, signal.SIGINT)
            launch.wait(timeout=15)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            os.killpg(launch.pid, signal.SIGKILL)
            launch.wait()
    goals = state["goals"][1] if state["goals"] else 0
    return formed, state["c"], goals


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--first-seed", type=int, default=0)
    p.add_argument("--robots", type=int, default=10)
    p.add_argument("--prompt", default="a circle")
    p.add_argument("--within", type=float, default=60.0)
    p.add_argument("--timeout", type=float, default=90.0, help="wall s from the goals before a run gives up")
    p.add_argument("--startup", type=float, default=60.0, help="wall s for the graph to take the prompt")
    p.add_argument("--hold", type=float, default=1.0)
    p.add_argument("--assist", default="", help="the launch file's assist argument (true, false or a patience); "
                                                 "default: the parameter files' choice")
    p.add_argument("--checkpoint", default="", help="the launch file's checkpoint argument (a shipped name or an .npz "
                                                     "path; its observation goes to every node); default: policy.yaml's")
    p.add_argument("--arrangements", nargs="+", default=["diff_drive:target_position", "diff_drive:cmd_vel"])
    args = p.parse_args(argv)
    print(f"# ros2 launch lgpf_bringup sim.launch.py, K = {args.robots}, {args.prompt!r}, formed = completion 1.0 "
          f"held {args.hold:g} s, seeds {args.first_seed}..{args.first_seed + args.runs - 1}"
          + (f", assist:={args.assist}" if args.assist else "")
          + (f", checkpoint:={args.checkpoint}" if args.checkpoint else ", checkpoint: policy.yaml's"), flush=True)
    print(f"{'dynamics':11s} {'mode':16s} {'runs':>4s} {'formed<=' + format(args.within, 'g') + 's':>12s} "
          f"{'med_s':>6s} {'max_s':>6s}  completions", flush=True)
    for arrangement in args.arrangements:
        dynamics, mode = arrangement.split(":")
        times, finals = [], []
        for s in range(args.first_seed, args.first_seed + args.runs):
            formed, final, goals = one_run(args, dynamics, mode, s)
            times.append(formed)
            mark = "" if goals == args.robots else "!"
            finals.append(f"{final if final is not None else float('nan'):.1f}{mark}"
                          + ("*" if formed is not None and formed > args.within else ""))
        ok = [t for t in times if t is not None]
        within = sum(t <= args.within for t in ok)
        print(f"{dynamics:11s} {mode:16s} {args.runs:4d} {within:>8d}/{args.runs:<3d} "
              f"{statistics.median(ok) if ok else float('nan'):6.1f} {max(ok) if ok else float('nan'):6.1f}  "
              f"{' '.join(finals)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
