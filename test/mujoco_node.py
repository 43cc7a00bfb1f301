"""The MuJoCo world (test/mujoco_world.py) as the robots and the tracking system of a ROS graph: K bases
driven only through robot_<i>/cmd_vel (TwistStamped, or Twist with --twist), whose chassis poses go out
on robot_<i>/pose (PoseStamped, frame world, stamped with the capture time) at --pose-rate Hz, with
Gaussian noise (m per axis, and rad on the yaw) and a delay, in real time on the wall clock. With --record,
the true poses and the wheel speeds last commanded (10 Hz), the pairs that touched (and when each touch
began), the closest centres and the clipped commands are written to
an .npz when it stops (SIGINT or SIGTERM).

    python test/mujoco_node.py --robots 10 --noise 0.01 --delay 0.075 --record run.npz
"""
from __future__ import annotations

import argparse
import collections
import os
import signal
import sys
import time

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mujoco_world import BaseSpec, MujocoBases  # noqa: E402

from lgpf_sim.world.sampling import poisson_disc  # noqa: E402

BEST_EFFORT = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


class MujocoNode(Node):

    def __init__(self, args):
        super().__init__('mujoco_bases')
        rng = np.random.default_rng(args.start_seed)
        spec = BaseSpec()
        starts = poisson_disc(args.robots, 3.0 * spec.radius, args.half_width - 2 * spec.radius, rng)
        self.world = MujocoBases(starts, rng.uniform(-np.pi, np.pi, args.robots), spec, args.half_width)
        self.args, self.rng = args, rng
        kind = Twist if args.twist else TwistStamped
        for i in range(args.robots):
            self.create_subscription(kind, f'robot_{i}/cmd_vel', lambda m, i=i: self.on_cmd_vel(i, m), RELIABLE)
        self.pose_pubs = [self.create_publisher(PoseStamped, f'robot_{i}/pose', BEST_EFFORT)
                          for i in range(args.robots)]
        self.queue = collections.deque()        # (release wall time, capture wall time, poses [K, 3])
        self.start = self.last = time.time()
        self.record_t, self.record_poses, self.record_contacts, self.record_rims = [], [], [], []
        self.touches = []   # (wall s, a, b): a pair starts touching
        self.create_timer(0.005, self.on_physics)
        self.create_timer(1.0 / args.pose_rate, self.on_capture)
        self.create_timer(0.1, self.on_record)

    def on_cmd_vel(self, i, msg):
        twist = msg if isinstance(msg, Twist) else msg.twist
        self.world.set_command(i, twist.linear.x, twist.angular.z, time.time())

    def on_physics(self):
        now = time.time()
        seen = len(self.world.touch_starts)
        self.world.step(min(now - self.last, 0.05))      # real time (a slow tick loses time, not stability)
        self.touches += [(now, a, b) for _, a, b in self.world.touch_starts[seen:]]
        self.last = now
        while self.queue and self.queue[0][0] <= now:
            _, captured, poses = self.queue.popleft()
            stamp = rclpy.time.Time(nanoseconds=int(captured * 1e9)).to_msg()
            for i, (x, y, yaw) in enumerate(poses):
                msg = PoseStamped()
                msg.header.stamp, msg.header.frame_id = stamp, 'world'
                msg.pose.position.x, msg.pose.position.y = float(x), float(y)
                msg.pose.orientation.z, msg.pose.orientation.w = float(np.sin(yaw / 2)), float(np.cos(yaw / 2))
                self.pose_pubs[i].publish(msg)

    def on_capture(self):
        poses = self.world.poses()
        if self.args.noise > 0:
            poses = poses + self.rng.normal(0.0, self.args.noise, poses.shape)
        now = time.time()
        self.queue.append((now + self.args.delay, now, poses))

    def on_record(self):
        self.record_t.append(time.time())
        self.record_poses.append(self.world.poses())
        self.record_contacts.append(len(self.world.contacts()))
        self.record_rims.append([rims for _, rims in self.world.last_command])

    def save(self, path):
        w = self.world
        np.savez(path, t=np.array(self.record_t), poses=np.array(self.record_poses),
                 contacts_now=np.array(self.record_contacts), touches=np.array(self.touches).reshape(-1, 3),
                 rims=np.array(self.record_rims), pairs=np.array(sorted(w.pairs_seen)).reshape(-1, 2),
                 contact_steps=w.contact_steps, closest=w.closest, commands=w.commands, clipped=w.clipped,
                 sim_time=w.time(), wall_time=time.time() - self.start)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--robots', type=int, default=10)
    p.add_argument('--start-seed', type=int, default=0)
    p.add_argument('--noise', type=float, default=0.0)
    p.add_argument('--delay', type=float, default=0.0)
    p.add_argument('--pose-rate', type=float, default=30.0)
    p.add_argument('--half-width', type=float, default=3.0)
    p.add_argument('--twist', action='store_true', help='cmd_vel as geometry_msgs/Twist')
    p.add_argument('--record', default='')
    args = p.parse_args(argv)
    rclpy.init()
    node = MujocoNode(args)
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    try:
        while rclpy.ok() and not stop:
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        if args.record:
            node.save(args.record)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
