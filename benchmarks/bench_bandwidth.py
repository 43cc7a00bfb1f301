"""What crosses the links of a per-robot deployment: bytes per second per topic, and in and out of each
host, measured on one machine (DDS on localhost) while the swarm forms a shape.

It starts base.launch.py simulate:=true (the base: synth, formation, the sim node standing in for the
robots and the tracker) and K robot.launch.py (each robot's policy and its one-robot bridge), publishes
a prompt, and for --seconds s records every message of every topic the graph publishes, with a probe
node subscribed in raw form with each publisher's QoS (the serialized size, the CDR payload) and the
publisher it came from. A node's host is its namespace: /robot_<i>/... is robot i's host, anything
else the base. A message crosses a link once for each subscribing node on another host (DDS sends
user data unicast, one copy per matched remote participant; each node here is its own process), so

    out(host) = sum over its publishers' messages of (payload + OVERHEAD) x remote subscribing nodes
    in(host)  = sum over messages from other hosts of (payload + OVERHEAD) x its subscribing nodes

OVERHEAD is RTPS (header, INFO_TS, DATA submessage) + UDP + IPv4 headers, about 84 bytes a message.
Discovery, heartbeats and acknowledgements are not counted; neither is the probe's own subscription.
With simulate:=true the sim node on the base stands in for each robot's driver, so a robot's commands
(target_position, cmd_vel) cross its link here; on a real robot they stay on its host: the per-host table
gives both figures. It also reports how long the shape took to form (completion 1.0 after its goals) and
the machine's load average (the machine is shared).

    source .venv/bin/activate && source .venv/opt/ros2cli/setup.bash && source scripts/ros_env.sh
    python benchmarks/bench_bandwidth.py --robots 6 | tee benchmarks/results/bench_bandwidth.txt
"""
LOCAL_ON_REAL_ROBOTS = ("/target_position", "/cmd_vel")
"""A robot's commands: to its own driver on a real robot, to the sim node on the base here."""
import argparse
import collections
import os
import shutil
import signal
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "test"))

from shutdown_check import end, environment, follow_goals, start  # noqa: E402

OVERHEAD = 20 + 12 + 24 + 8 + 20   # RTPS header, INFO_TS, DATA submessage header, UDP, IPv4 (bytes a message)


def host_of(namespace: str) -> str:
    parts = [p for p in namespace.split("/") if p]
    return parts[-1] if parts and parts[-1].startswith("robot_") else "base"


def diagnostics_host(msg) -> str:
    """The host of a /diagnostics message's sender: robot_<i> where its first status names one."""
    for status in msg.status[:1]:
        for text in (status.hardware_id, status.name):
            for part in text.replace("/", " ").split():
                if part.startswith("robot_") and part[6:].isdigit():
                    return part
    return "base"


def measure(probe_node, seconds, lock):  # noqa: C901
    """{topic: {publisher host: [messages, payload bytes]}} over `seconds`, and the topics' endpoints."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.serialization import deserialize_message
    from rosidl_runtime_py.utilities import get_message

    counts = collections.defaultdict(lambda: collections.defaultdict(lambda: [0, 0]))
    endpoints = {}
    me = probe_node.get_name()
    recording = threading.Event()
    for topic, types in probe_node.get_topic_names_and_types():
        pubs = [p for p in probe_node.get_publishers_info_by_topic(topic) if p.node_name != me]
        subs = [s for s in probe_node.get_subscriptions_info_by_topic(topic) if s.node_name != me]
        if not pubs:
            continue
        endpoints[topic] = (pubs, subs)
        reliable = any(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in pubs)
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.VOLATILE)
        hosts = {host_of(p.node_namespace) for p in pubs}
        # rclpy gives no publisher per message: a topic whose publishers share a host is that host's;
        # /diagnostics (every host publishes) is read, and its sender named in its status
        mixed = len(hosts) > 1
        msg_type = get_message(types[0])

        def on_message(data, topic=topic, host=next(iter(hosts)), mixed=mixed, msg_type=msg_type):
            if not recording.is_set():
                return
            if mixed:
                msg = deserialize_message(data, msg_type)
                host = diagnostics_host(msg) if hasattr(msg, "status") else "?"
            with lock:
                entry = counts[topic][host]
                entry[0] += 1
                entry[1] += len(data)
        probe_node.create_subscription(msg_type, topic, on_message, qos, raw=True)
    time.sleep(2.0)     # the new subscriptions match their publishers
    recording.set()
    time.sleep(seconds)
    recording.clear()
    return counts, endpoints


def report(counts, endpoints, seconds, robots):
    rows, out_b, in_b = [], collections.Counter(), collections.Counter()
    real_out, real_in = collections.Counter(), collections.Counter()
    for topic in sorted(counts):
        pubs, subs = endpoints[topic]
        sub_hosts = collections.Counter(host_of(s.node_namespace) for s in subs)
        local_on_robots = topic.endswith(LOCAL_ON_REAL_ROBOTS)
        for pub_host, (n, payload) in counts[topic].items():
            wire = payload + OVERHEAD * n
            remote = {h: c for h, c in sub_hosts.items() if h != pub_host}
            out_b[pub_host] += wire * sum(remote.values())
            for h, c in remote.items():
                in_b[h] += wire * c
            if not local_on_robots:
                real_out[pub_host] += wire * sum(remote.values())
                for h, c in remote.items():
                    real_in[h] += wire * c
            rows.append((topic, pub_host, n / seconds, payload / max(n, 1), payload / seconds,
                         sum(remote.values())))
    print(f"\n## K = {robots}: per topic ({seconds:g} s, payload = serialized CDR bytes)\n")
    print("| topic | from | msgs/s | bytes/msg | payload kbit/s | remote subscribers |")
    print("| --- | --- | --- | --- | --- | --- |")
    merged = collections.defaultdict(lambda: [0.0, 0.0, 0.0, 0])
    for topic, host, rate, size, bps, remote in rows:   # robot hosts' like topics summed: robot_*/x
        key = ("/robot_*/" + topic.split("/", 2)[2] if topic.startswith("/robot_") else topic,
               "robot_*" if host.startswith("robot_") else host)
        m = merged[key]
        m[0] += rate
        m[1] += size * rate
        m[2] += bps
        m[3] = max(m[3], remote)
    for (topic, host), (rate, bytes_rate, bps, remote) in sorted(merged.items(), key=lambda kv: -kv[1][2]):
        print(f"| {topic} | {host} | {rate:.1f} | {bytes_rate / max(rate, 1e-9):.0f} | {bps * 8 / 1000:.1f} | {remote} |")
    for name in ("/robot_0/pose", "/robot_0/neighbours"):
        pubs, subs = endpoints.get(name, ([], []))
        print(f"\n{name}: published by {sorted(p.node_namespace + '/' + p.node_name for p in pubs)}, read by "
              f"{sorted(s.node_namespace + '/' + s.node_name for s in subs)}")
    host_table(out_b, in_b, seconds, robots, "as run here (the robots' commands cross to the sim node on the base)")
    host_table(real_out, real_in, seconds, robots, "real robots (their commands stay on their own hosts)")


def host_table(out_b, in_b, seconds, robots, what):
    print(f"\n## K = {robots}: per host, {what} (payload + {OVERHEAD} B a message, x remote subscribing nodes)\n")
    print("| host | out kbit/s | in kbit/s |")
    print("| --- | --- | --- |")
    robots_out = [out_b[f"robot_{i}"] * 8 / 1000 / seconds for i in range(robots)]
    robots_in = [in_b[f"robot_{i}"] * 8 / 1000 / seconds for i in range(robots)]
    print(f"| base | {out_b['base'] * 8 / 1000 / seconds:.0f} | {in_b['base'] * 8 / 1000 / seconds:.0f} |")
    print(f"| each robot host (mean; max) | {sum(robots_out) / robots:.0f}; {max(robots_out):.0f} | "
          f"{sum(robots_in) / robots:.0f}; {max(robots_in):.0f} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=int, default=6)
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--prompt", default="a circle")
    ap.add_argument("--form-timeout", type=float, default=60.0, help="s after the goals to wait for completion 1.0")
    args = ap.parse_args()
    if shutil.which("ros2") is None:
        sys.exit("ros2 is not on PATH: source .venv/opt/ros2cli/setup.bash first")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    domain = int(os.environ.setdefault("ROS_DOMAIN_ID", "41"))
    from helpers import Probe
    root = Path(tempfile.mkdtemp(prefix="lgpf-bandwidth-"))
    k = args.robots
    launches = [("base", ["ros2", "launch", "lgpf_bringup", "base.launch.py", f"robots:={k}", "simulate:=true"])]
    launches += [(f"robot_{i}", ["ros2", "launch", "lgpf_bringup", "robot.launch.py", f"robot_id:={i}", f"robots:={k}"])
                 for i in range(k)]
    procs = [start(cmd, root / label, environment(domain, root / label)) for label, cmd in launches]
    probe = Probe("bandwidth_probe")
    lock = threading.Lock()
    from geometry_msgs.msg import PoseArray
    from std_msgs.msg import Float32
    from helpers import LATCHED, RELIABLE
    seen = {"goals": None, "formed": None}

    def on_goals(msg):
        if len(msg.poses) == k and seen["goals"] is None:
            seen["goals"] = time.monotonic()

    def on_completion(msg):
        if seen["goals"] is not None and seen["formed"] is None and msg.data >= 1.0 - 1e-6:
            seen["formed"] = time.monotonic()
    probe.subscribe("/lgpf/goals", PoseArray, LATCHED, callback=on_goals)
    probe.subscribe("/lgpf/completion", Float32, RELIABLE, callback=on_completion)
    try:
        follow_goals(probe, k, prompt=args.prompt, timeout=600)
        load = os.getloadavg()
        print(f"# bench_bandwidth: K = {k}, per-robot deployment on one machine (base.launch.py simulate:=true + "
              f"{k} x robot.launch.py), prompt {args.prompt!r}, recorded for {args.seconds:g} s while forming; "
              f"load average {load[0]:.1f} at the start", flush=True)
        counts, endpoints = measure(probe.node, args.seconds, lock)
        with lock:
            report(counts, endpoints, args.seconds, k)
        deadline = seen["goals"] + args.form_timeout
        while seen["formed"] is None and time.monotonic() < deadline:
            time.sleep(0.2)
        formed = (f"formed {seen['formed'] - seen['goals']:.1f} s after its goals" if seen["formed"] is not None
                  else f"not formed within {args.form_timeout:g} s of its goals")
        print(f"\nthe shape {formed}; load average {os.getloadavg()[0]:.1f} at the end")
    finally:
        probe.close()
        for proc in procs:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGINT)   # every launch stops at once, then each is checked
        for proc, (label, _) in zip(procs, launches):
            end(proc, root / label)
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
