"""The synth node's cost of watching K robots: this script plays the swarm (robot_<i>/pose and
robot_<i>/velocity_offset for every robot at --rate Hz, and a policy container's K-status array on
/diagnostics once a second, all pre-serialized), runs the synth node (lgpf_pattern_synth.synth_node,
robots:=K, no prompt) for --seconds, and prints the node's CPU over that time (from /proc), the robots it
heard and lost (its own /diagnostics), this script's own CPU and the load average.

    python benchmarks/bench_synth_liveness.py --robots 1000 --seconds 30

--pythonpath runs another tree's synth node (e.g. an older commit's src/lgpf_pattern_synth, unpacked with
git archive) against the same streams. Results: benchmarks/results/lgpf_up_k1000.txt.
"""
from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np


def cpu_seconds(pid: int) -> float:
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robots", type=int, default=1000)
    p.add_argument("--seconds", type=float, default=30.0)
    p.add_argument("--rate", type=float, default=10.0, help="Hz of each robot's pose and offset")
    p.add_argument("--pythonpath", default=None, help="put this first on the synth node's PYTHONPATH")
    args = p.parse_args(argv)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped, TwistStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.serialization import serialize_message

    from lgpf_ros import diagnostics
    from lgpf_ros.qos import BEST_EFFORT, RELIABLE
    from lgpf_sim.node.wire import pose_payloads, twist_stamped_payload

    k = args.robots
    env = dict(os.environ)
    if args.pythonpath:
        env["PYTHONPATH"] = args.pythonpath + os.pathsep + env.get("PYTHONPATH", "")
    log = tempfile.NamedTemporaryFile(prefix="synth_liveness_", suffix=".log", delete=False)
    half_width = 3.0 * max(1.0, (k / 30) ** 0.5)   # the arena at the density it has at 30 robots, as lgpf-up grows it
    node = subprocess.Popen([sys.executable, "-m", "lgpf_pattern_synth.synth_node", "--ros-args", "-p",
                             f"robots:={k}", "-p", f"half_width:={half_width}"], env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    rclpy.init()
    swarm = rclpy.create_node("bench_swarm")
    poses = [swarm.create_publisher(PoseStamped, f"/robot_{i}/pose", BEST_EFFORT) for i in range(k)]
    offsets = [swarm.create_publisher(TwistStamped, f"/robot_{i}/velocity_offset", BEST_EFFORT) for i in range(k)]
    diag = swarm.create_publisher(DiagnosticArray, "/diagnostics", RELIABLE)
    heard = []

    def on_diag(msg):
        for s in msg.status:
            if s.name.startswith("lgpf_pattern_synth"):
                v = {kv.key: kv.value for kv in s.values}
                heard.append((time.monotonic(), v.get("heard_robots"), v.get("lost_robots", ""),
                              v.get("live_robots")))
    swarm.create_subscription(DiagnosticArray, "/diagnostics", on_diag, RELIABLE)
    executor = SingleThreadedExecutor()
    executor.add_node(swarm)
    try:
        deadline = time.monotonic() + 120.0
        while sum(p.get_subscription_count() > 0 for p in poses + offsets) < 2 * k:
            if time.monotonic() > deadline or node.poll() is not None:
                print(f"the synth node did not subscribe to every robot (log {log.name})", file=sys.stderr)
                return 1
            executor.spin_once(timeout_sec=0.2)
        rng = np.random.default_rng(0)
        pos = rng.uniform(-10.0, 10.0, (k, 2))
        policies = serialize_message(diagnostics.diagnostic_array(swarm, [
            diagnostics.status(f"lgpf_policy robot_{i}", diagnostics.OK, "answering with imitation_claims",
                               {"answered": 1234, "rejected": 0, "mean_inference_ms": "0.012"},
                               hardware_id=f"/robot_{i}/policy") for i in range(k)]))
        offset = twist_stamped_payload(0, 0, "world", 0.1, 0.0)
        warm_until = time.monotonic() + 5.0   # the node's first steps (seeing every robot) left out
        period, t_next, t_diag = 1.0 / args.rate, time.monotonic(), 0.0
        start, bursts = None, 0
        while True:
            now = time.monotonic()
            if start is None and now >= warm_until:
                start, cpu0, own0 = now, cpu_seconds(node.pid), time.process_time()
            if start is not None and now - start >= args.seconds:
                break
            sec, nsec = divmod(int(now * 1e9), 1_000_000_000)
            for pub, data in zip(poses, pose_payloads(sec, nsec, "world", pos, np.zeros(k))):
                pub.publish(data)
            for pub in offsets:
                pub.publish(offset)
            bursts += start is not None
            if now - t_diag >= 1.0:
                diag.publish(policies)
                t_diag = now
            t_next += period
            while time.monotonic() < t_next:
                executor.spin_once(timeout_sec=max(0.0, t_next - time.monotonic()))
        wall = time.monotonic() - start
        node_cpu, own_cpu = cpu_seconds(node.pid) - cpu0, time.process_time() - own0
        window = [h for h in heard if h[0] >= start]
        heard_counts = [int(h[1]) for h in window if h[1]]
        lost = {r for h in window for r in h[2].split(",") if r}
        load = " ".join(open("/proc/loadavg").read().split()[:3])
        print(f"synth node ({args.pythonpath or 'this tree'}), K = {k}, {2 * k} topics at {args.rate:g} Hz "
              f"({2 * k * args.rate:.0f} messages/s) and a {k}-status /diagnostics array at 1 Hz, {wall:.0f} s:")
        print(f"  synth node CPU {100 * node_cpu / wall:.1f} % of a core; heard robots per status "
              f"min {min(heard_counts, default=0)} median {int(np.median(heard_counts)) if heard_counts else 0} of {k}; "
              f"robots ever lost {len(lost)}")
        print(f"  the streams at {bursts / wall:.1f} Hz; this script (the swarm) {100 * own_cpu / wall:.1f} % of a core; "
              f"load average {load}")
        return 0
    finally:
        if node.poll() is None:
            os.killpg(node.pid, signal.SIGINT)
            try:
                node.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(node.pid, signal.SIGKILL)
                node.wait()
        executor.shutdown()
        swarm.destroy_node()
        rclpy.shutdown()


if __name__ == "__main__":
    sys.exit(main())
