"""The base host's own link at fault, K robot hosts (the issue's field runs): does the synth node keep
the goals instead of re-planning for robots that are not gone? Hosts are network namespaces of this
machine (test/netns_lab.py, as the multi-host test builds them; needs root); the probe on the base host
sees every goal set the synth node publishes, even while the base's link is down.

  cut    a prompt, and 2 s after its goals (the robots on their way) the base's link down for --cut s
         (ip link set e0 down, then up with its multicast route): every goal set published from the cut
         on (the target: none for fewer than K), and when the shape formed after the link's return
  slow   the base's link shaped to --rate (tc tbf on its egress) for --slow-seconds after a prompt: goal
         sets published (the target: at most 2 changes in 90 s) and whether the shape formed

    sudo -E .venv/bin/python benchmarks/bench_base_outage.py --robots 6 | tee benchmarks/results/bench_base_outage.txt
"""
import argparse
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "test"))

from netns_lab import NetnsLab, _run  # noqa: E402
import test_multihost as mh  # noqa: E402

from lgpf_bringup.deployment import DISCOVERY_MODES, base_host_nodes  # noqa: E402


class Swarm(mh.Swarm):
    """The multi-host test's swarm with K robots."""

    def __init__(self, lab, workdir, robots, discovery=None):
        super().__init__(lab, workdir, robots, discovery)

    def base_nodes(self, sim=None):
        return base_host_nodes(self.k, self.config, sim=sim)      # config/synth.yaml's loss_timeout

    def start_all(self) -> float:
        """The probe, the base and every robot host started; returns once the base has seen every robot's
        policy and the synth node. The time they were started (time.time()) is returned."""
        t0 = time.time()
        self.start_probe()
        self.start_base()
        for i in range(self.k):
            self.start_robot(i)
        mh.wait(lambda: all(self.status(t0, f"lgpf_policy robot_{i}") for i in range(self.k))
                and self.status(t0, "lgpf_pattern_synth"), 300, "every robot's policy seen on the base")
        return t0


def goal_sets(swarm, t0, t1=float("inf")):
    return [(e["t"], len(e["goals"])) for e in swarm.since(t0, "goals") if e["t"] <= t1]


def best_completion(swarm, t0):
    values = [e["value"] for e in swarm.since(t0, "completion")]
    return max(values) if values else None


def completion_at(swarm, t):
    values = [e["value"] for e in swarm.poll() if e["kind"] == "completion" and e["t"] <= t]
    return round(values[-1], 2) if values else None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=int, default=6)
    ap.add_argument("--cut", type=float, default=5.0)
    ap.add_argument("--rate", default="256kbit")
    ap.add_argument("--slow-seconds", type=float, default=90.0)
    ap.add_argument("--scenarios", nargs="+", default=["cut", "slow"], choices=["cut", "slow"])
    ap.add_argument("--discovery", choices=DISCOVERY_MODES, default=None,
                    help="the deployment's default across hosts (the base's discovery server) when not given")
    args = ap.parse_args()
    reason = NetnsLab.unavailable()
    if reason:
        sys.exit(f"bench_base_outage needs network namespaces: {reason}")
    k = args.robots
    with tempfile.TemporaryDirectory(prefix="lgpf-outage-") as tmp, \
            NetnsLab(["base"] + [f"robot_{i}" for i in range(k)]) as lab:
        s = Swarm(lab, tmp, k, args.discovery)
        t0 = s.start_all()
        print(f"# bench_base_outage: K = {k} robot hosts + base in network namespaces, {s.discovery} discovery; every participant seen "
              f"on the base {time.time() - t0:.1f} s after start", flush=True)
        t = s.prompt("a circle")
        first, formed = mh.form(s, t, count=k, what="the circle")
        print(f"circle for {k} formed {formed - first['t']:.1f} s after its goals", flush=True)
        if "cut" in args.scenarios:
            t = s.prompt("the letter L")
            letter = mh.wait(lambda: s.goals_after(t, k), 30, "the letter's goals")
            time.sleep(max(0.0, letter["t"] + 2.0 - time.time()))
            t_cut = time.time()
            lab.cut("base")
            time.sleep(args.cut)
            t_back = time.time()
            lab.restore("base")
            deaf = mh.wait(lambda: [e for e in s.since(t_cut, "diag") if e["name"].startswith("lgpf_pattern_synth")
                                    and e["values"].get("base_deaf") == "true"] or None, 30,
                           "the synth node reporting the base deaf")
            back = mh.wait(lambda: s.formed_after(t_back), 120, "the letter formed after the link's return")
            time.sleep(10.0)    # any late re-plan would come within loss_timeout + replan_interval
            sets = goal_sets(s, t_cut)
            fewer = [n for _, n in sets if n < k]
            print(f"cut: base link down {args.cut:g} s; base_deaf reported {deaf[0]['t'] - t_cut:.1f} s after the cut; "
                  f"goal sets published from the cut to 10 s after re-forming: {[n for _, n in sets]} "
                  f"({len(fewer)} for fewer than {k}); the letter L formed {back - t_back:.1f} s after the link's return "
                  f"(completion at the cut: {completion_at(s, t_cut)})",
                  flush=True)
        if "slow" in args.scenarios:
            ns = lab.namespaces["base"]
            _run(ns, "tc", "qdisc", "add", "dev", "e0", "root", "tbf", "rate", args.rate, "burst", "32kbit",
                 "latency", "400ms")
            try:
                t = s.prompt("a square")
                end = t + args.slow_seconds
                while time.time() < end:
                    time.sleep(1.0)
                sets = goal_sets(s, t, end)
                formed = s.formed_after(sets[0][0] + 1.0) if sets else None
                formed_in = f"formed {formed - sets[0][0]:.1f} s after its goals" if formed and formed <= end else \
                    f"not formed in {args.slow_seconds:g} s (best completion after its goals " \
                    f"{best_completion(s, sets[0][0] + 1.0) if sets else None})"
                print(f"slow: base link at {args.rate} (tbf egress) for {args.slow_seconds:g} s after a prompt: goal "
                      f"sets {[n for _, n in sets]} ({max(0, len(sets) - 1)} changes after the prompt's); the square "
                      f"{formed_in}", flush=True)
            finally:
                _run(ns, "tc", "qdisc", "del", "dev", "e0", "root", check=False)
        lab.stop_all(lab.procs)


if __name__ == "__main__":
    main()
