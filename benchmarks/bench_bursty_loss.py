"""Bursty packet loss on every robot link (the issue's field run): K robot hosts and a base host in
network namespaces (test/netns_lab.py, as the multi-host test builds them; needs root). Each run
publishes a prompt and, for --seconds, switches --loss random loss (iptables DROP on the host's link, in
and out) on and off on every robot link, each link on its own random schedule (--burst: each on or off
period lasts between those seconds). It reports, per run, the pairs of robots closer than 2R (the sim
node's collision count: pairs closer than 2R at each simulated step, summed over the run's goal sets),
the smallest distance between two robots in the probe's pose snapshots (every 0.1 s on the base), the
packets dropped, and when the shape formed (completion 1.0).

    sudo -E .venv/bin/python benchmarks/bench_bursty_loss.py --robots 6 --runs 5 | tee benchmarks/results/bench_bursty_loss.txt

--bridge name=value sets a bridge parameter on every robot host (shield=false: the shield off, to
compare), otherwise each robot host runs lgpf_bringup.deployment.robot_host_nodes' defaults.
"""
import argparse
import itertools
import os
import random
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "test"))

from netns_lab import NetnsLab  # noqa: E402
import test_multihost as mh  # noqa: E402
from bench_base_outage import Swarm as OutageSwarm  # noqa: E402

from lgpf_bringup.deployment import robot_host_nodes  # noqa: E402

PROMPTS = ("a square", "a circle", "the letter L", "a triangle", "the letter T")
RADIUS = mh.RADIUS


class Swarm(OutageSwarm):
    """bench_base_outage's swarm, its robots' bridges with --bridge's parameters, its probe snapshotting
    the poses every 0.1 s."""

    def __init__(self, lab, workdir, robots, bridge):
        super().__init__(lab, workdir, robots)
        self.bridge = bridge

    def start_robot(self, i):
        self.robots[i] = self.start_nodes(f"robot_{i}", robot_host_nodes(i, self.k, self.config, bridge=self.bridge))

    def start_probe(self):
        super().start_probe("--snapshot-period", "0.1")


def nearest_pair(swarm, t0, t1):
    best = np.inf
    for e in swarm.since(t0, "poses"):
        if e["t"] > t1 or any(p is None for p in e["poses"]):
            continue
        p = np.array(e["poses"])
        d = np.hypot(*(p[:, None, :] - p[None, :, :]).transpose(2, 0, 1))
        d[np.diag_indices(len(p))] = np.inf
        best = min(best, float(d.min()))
    return best


def bursty_run(lab, swarm, prompt, seconds, loss, burst, rng):
    """One run: the prompt, then every robot link's loss switched on and off for `seconds`."""
    t = swarm.prompt(prompt)
    goals = mh.wait(lambda: swarm.goals_after(t), 30, "the prompt's goals")
    t_goals = goals["t"]
    end = t_goals + seconds
    dropped = mh.bursty_loss(lab, [f"robot_{i}" for i in range(swarm.k)], loss, burst, lambda: time.time() >= end, rng)
    formed = swarm.formed_after(t_goals + 1.0, threshold=1.0 - 1e-6)
    sets = [len(e["goals"]) for e in swarm.since(t_goals, "goals") if e["t"] <= end]
    return {"prompt": prompt, "collisions": mh.collisions_since(swarm, t_goals + mh.SETTLE), "goal_sets": sets,
            "nearest": nearest_pair(swarm, t_goals, end), "dropped": dropped,
            "formed": None if formed is None or formed > end else formed - t_goals}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=int, default=6)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=125.0)
    ap.add_argument("--loss", type=float, default=0.3)
    ap.add_argument("--burst", type=float, nargs=2, default=(2.0, 5.0), metavar=("MIN_S", "MAX_S"))
    ap.add_argument("--seed", type=int, default=31)
    ap.add_argument("--prompts", nargs="+", default=list(PROMPTS), help="one a run, in turn")
    ap.add_argument("--bridge", nargs="*", default=[], metavar="NAME=VALUE",
                    help="bridge parameters for every robot host (YAML values)")
    args = ap.parse_args()
    reason = NetnsLab.unavailable() or NetnsLab.loss_unavailable()
    if reason:
        sys.exit(f"bench_bursty_loss needs network namespaces and iptables: {reason}")
    bridge = {name: yaml.safe_load(value) for name, value in (item.split("=", 1) for item in args.bridge)}
    k, rng = args.robots, random.Random(args.seed)
    with tempfile.TemporaryDirectory(prefix="lgpf-bursty-") as tmp, \
            NetnsLab(["base"] + [f"robot_{i}" for i in range(k)]) as lab:
        s = Swarm(lab, tmp, k, bridge)
        t0 = s.start_all()
        print(f"# bench_bursty_loss: K = {k} robot hosts + base in network namespaces, every participant seen on "
              f"the base {time.time() - t0:.1f} s after start; {args.loss:.0%} loss on every robot link in bursts "
              f"({args.burst[0]:g}-{args.burst[1]:g} s on, as long off, each link its own schedule), "
              f"{args.seconds:g} s a run; bridge parameters {bridge or 'the deployment defaults'}; "
              f"load average {os.getloadavg()[0]:.1f}", flush=True)
        print("| run | prompt | pair-steps closer than 2R | nearest pair (2R = 0.30) | formed (s after goals) | "
              "goal sets | packets dropped | load |")
        print("| --- | --- | --- | --- | --- | --- | --- | --- |", flush=True)
        results = []
        for run, prompt in zip(range(1, args.runs + 1), itertools.cycle(args.prompts)):
            r = bursty_run(lab, s, prompt, args.seconds, args.loss, args.burst, rng)
            results.append(r)
            formed = f"{r['formed']:.1f}" if r["formed"] is not None else f"not in {args.seconds:g}"
            print(f"| {run} | {prompt} | {r['collisions']} | {r['nearest']:.3f} | {formed} | {r['goal_sets']} | "
                  f"{r['dropped']} | {os.getloadavg()[0]:.1f} |", flush=True)
        print(f"\nover {len(results)} runs: {sum(r['collisions'] for r in results)} pair-steps closer than 2R, nearest "
              f"pair {min(r['nearest'] for r in results):.3f}, formed in {sum(r['formed'] is not None for r in results)}"
              f" of {len(results)}")
        lab.stop_all(lab.procs)


if __name__ == "__main__":
    main()
