"""The multi-host test's eyes on the base host (run there, in its namespace; no tests here): records the
goals, completion, every /diagnostics status and the robots' poses as JSON lines with wall-clock times,
and publishes the prompts the test appends to a command file.

    python test/multihost_probe.py --robots 10 --events events.jsonl --commands commands.jsonl
"""
import argparse
import json
import os
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray, PoseStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float32, String

RELIABLE = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
BEST_EFFORT = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)


class MultihostProbe(Node):
    def __init__(self, robots, events, commands, snapshot_period=0.5):
        super().__init__("multihost_probe")
        self.out = open(events, "a", buffering=1)
        self.commands, self.done = commands, 0
        self.poses = [None] * robots
        self.prompt_pub = self.create_publisher(String, "lgpf/prompt", RELIABLE)
        self.create_subscription(PoseArray, "lgpf/goals", self.on_goals, LATCHED)
        self.create_subscription(Float32, "lgpf/completion", self.on_completion, RELIABLE)
        self.create_subscription(DiagnosticArray, "diagnostics", self.on_diagnostics, RELIABLE)
        for i in range(robots):
            self.create_subscription(PoseStamped, f"robot_{i}/pose", lambda m, i=i: self.on_pose(i, m), BEST_EFFORT)
        self.create_timer(snapshot_period, self.on_snapshot)
        self.create_timer(0.2, self.on_commands)
        self.write("probe", pid=os.getpid())

    def write(self, kind, **data):
        self.out.write(json.dumps({"t": time.time(), "kind": kind, **data}) + "\n")

    def on_goals(self, msg):
        self.write("goals", goals=[[p.position.x, p.position.y] for p in msg.poses])

    def on_completion(self, msg):
        self.write("completion", value=float(msg.data))

    def on_diagnostics(self, msg):
        for s in msg.status:
            self.write("diag", name=s.name, hw=s.hardware_id, level=int.from_bytes(s.level, "little")
                       if isinstance(s.level, bytes) else int(s.level), message=s.message,
                       values={kv.key: kv.value for kv in s.values})

    def on_pose(self, i, msg):
        self.poses[i] = [msg.pose.position.x, msg.pose.position.y]

    def on_snapshot(self):
        self.write("poses", poses=self.poses)

    def on_commands(self):
        if not os.path.exists(self.commands):
            return
        with open(self.commands) as f:
            lines = f.read().splitlines()
        for line in lines[self.done:]:
            prompt = json.loads(line)["prompt"]
            self.prompt_pub.publish(String(data=prompt))
            self.write("prompt", prompt=prompt, subscribers=self.prompt_pub.get_subscription_count())
        self.done = len(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, required=True)
    ap.add_argument("--events", required=True)
    ap.add_argument("--commands", required=True)
    ap.add_argument("--snapshot-period", type=float, default=0.5, help="s between pose snapshots")
    args = ap.parse_args()
    rclpy.init()
    node = MultihostProbe(args.robots, args.events, args.commands, args.snapshot_period)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
