"""What one robot host's link carries, split by kind: DDS discovery announcements (multicast, and unicast
to each participant's metatraffic port) against user data (the participants' user-data ports), with the
per-port counters of iptables rules on robot_0's link, over --seconds while a circle forms. K robot hosts
and a base in network namespaces (test/netns_lab.py; needs root), the deployment's defaults.

Fast DDS's well-known ports for domain d (RTPS): 7400 + 250 d multicast discovery, + 1 multicast user
data; 7410 + 250 d + 2 p unicast discovery of participant p, 7411 + 250 d + 2 p its unicast user data.
The swarm discovers as the multi-host test's does (the deployment's default: the base's discovery server, UDP
11811 on the base, which these port classes do not name; benchmarks/results/bench_link_breakdown.txt was
measured with simple discovery, before the server became the default).

    sudo -E .venv/bin/python benchmarks/bench_link_breakdown.py --robots 6
"""
import argparse
import os
import re
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "test"))

from netns_lab import HOST_IFACE, NetnsLab, _run  # noqa: E402
from bench_base_outage import Swarm  # noqa: E402

PARTICIPANTS = 24   # participant ids counted on each host (a host here has at most 6)


def rules(ns, base):
    for chain, flag in (("INPUT", "-i"), ("OUTPUT", "-o")):
        _run(ns, "iptables", "-A", chain, flag, HOST_IFACE, "-d", "224.0.0.0/4")
        for port in range(base + 10, base + 10 + 2 * PARTICIPANTS):
            _run(ns, "iptables", "-A", chain, flag, HOST_IFACE, "-p", "udp", "--dport", str(port))   # unicast only
        _run(ns, "iptables", "-A", chain, flag, HOST_IFACE)


def read(ns, base):
    """{(chain, kind): bytes} with kind multicast / unicast discovery / user data / all."""
    out, chain = {}, None
    for line in _run(ns, "iptables", "-L", "-v", "-n", "-x").stdout.splitlines():
        if line.startswith("Chain"):
            chain = line.split()[1]
            continue
        fields = line.split()
        if not fields or not fields[0].isdigit():
            continue
        port = re.search(r"dpt:(\d+)", line)
        kind = ("multicast discovery" if "224.0.0.0/4" in line and not port else
                "all" if not port else
                "unicast discovery" if (int(port.group(1)) - base) % 2 == 0 else "user data")
        out[(chain, kind)] = out.get((chain, kind), 0) + int(fields[1])
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=int, default=6)
    ap.add_argument("--seconds", type=float, default=15.0)
    args = ap.parse_args()
    reason = NetnsLab.unavailable() or NetnsLab.loss_unavailable()
    if reason:
        sys.exit(f"bench_link_breakdown needs network namespaces and iptables: {reason}")
    k, base = args.robots, 7400 + 250 * int(os.environ.get("ROS_DOMAIN_ID", "0"))
    with tempfile.TemporaryDirectory(prefix="lgpf-breakdown-") as tmp, \
            NetnsLab(["base"] + [f"robot_{i}" for i in range(k)]) as lab:
        s = Swarm(lab, tmp, k)
        s.start_all()
        ns = lab.namespaces["robot_0"]
        rules(ns, base)
        s.prompt("a circle")
        time.sleep(2.0)
        _run(ns, "iptables", "-Z")
        time.sleep(args.seconds)
        got = read(ns, base)
        print(f"# bench_link_breakdown: K = {k} robot hosts + base ({2 * k + 5} DDS participants with the probe), "
              f"robot_0's link over {args.seconds:g} s while a circle forms; load average {os.getloadavg()[0]:.1f}\n")
        print("| robot_0's link | multicast discovery | unicast discovery | user data | all |")
        print("| --- | --- | --- | --- | --- |")
        for chain, name in (("INPUT", "in"), ("OUTPUT", "out")):
            cells = [8 * got.get((chain, kind), 0) / 1000 / args.seconds
                     for kind in ("multicast discovery", "unicast discovery", "user data", "all")]
            print(f"| {name} kbit/s | " + " | ".join(f"{c:.1f}" for c in cells) + " |")
        lab.stop_all(lab.procs)


if __name__ == "__main__":
    main()
