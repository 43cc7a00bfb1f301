"""Scale of one base host when every robot runs on its own host (docs/DEPLOYMENT.md): K robot hosts and a
base host as network namespaces of this machine (test/netns_lab.py: veth pairs to a switch namespace,
nothing on the machine's own interfaces), each robot host running /robot_i/policy and its one-robot
bridge, the base the synth node, the formation node and the sim node standing in for the robots and the
tracker, DDS discovery over the links (SUBNET, UDPv4 only). Needs root.

Columns:
  start_s      wall s from starting the processes to the last of them running its node (its first
               /diagnostics report reaching the base)
  discovery_s  the same, counted from the moment the last process started (all participants known to the base)
  base_cpu_%   CPU of the base host's node processes (synth, formation, sim) over --seconds after a prompt
               (100 % = one core); each one's CPU seconds over the whole run on the line below
  base_rss_MB  resident memory of those processes
  robot_cpu_%  mean CPU of one robot host (policy + bridge), robot_rss_MB its memory
  formed_s     time from the prompt's goals to completion >= 0.95 (or the completion reached in --form-timeout)
and, on a second line, the bytes each host's link carried over the same --seconds (its veth end's counters:
every byte on the wire, discovery, heartbeats and acknowledgements included): each robot host's in and out
(mean and max over the robots) and the base's, in kbit/s. The simulated robots' commands (target_position)
cross each robot's link to the sim node here; a real robot's stay on its host.

By default (the deployment's default across hosts: lgpf_bringup.deployment.discovery_mode) every host's
participants discover each other through the base host's Fast DDS discovery server
(lgpf_bringup.discovery_server; ROS_DISCOVERY_SERVER on every host: docs/DEPLOYMENT.md); --discovery simple
measures simple discovery's multicast and unicast announcements from every participant to every other.

    sudo python benchmarks/bench_multihost.py [--robots 10 30 50] [--seconds 15] [--form-timeout 90] [--discovery simple]
"""
import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "test"))     # the namespace lab and the base probe the multi-host test uses

import psutil  # noqa: E402
import yaml  # noqa: E402
from netns_lab import HOST_IFACE, NetnsLab, _run  # noqa: E402

from lgpf_bringup.processes import node_commands  # noqa: E402
from lgpf_bringup.deployment import (DISCOVERY_MODES, DISCOVERY_PORT, base_host_nodes, client_environment,  # noqa: E402
                                     discovery_mode, discovery_server_command, robot_host_nodes)


def config_for(robots, tmp):
    """config/ with seeded policies; the arena stays the checkpoints' (half_width 3: a policy node refuses a
    world its checkpoint was not trained for)."""
    out = Path(tmp) / "config"
    out.mkdir()
    for f in (REPO / "config").glob("*.yaml"):
        (out / f.name).write_text(f.read_text())
    policy = yaml.safe_load((out / "policy.yaml").read_text())
    policy["/**"]["ros__parameters"]["seed"] = 0
    (out / "policy.yaml").write_text(yaml.safe_dump(policy, sort_keys=False))
    return out


def events(path):
    if not path.exists():
        return []
    lines = path.read_text().splitlines()
    return [json.loads(line) for line in lines[:-1] if line]   # the last line may be half written


def cpu_times(procs):
    total = 0.0
    for p in procs:
        try:
            ps = psutil.Process(p.pid)
            for q in [ps, *ps.children(recursive=True)]:
                t = q.cpu_times()
                total += t.user + t.system
        except psutil.NoSuchProcess:
            pass
    return total


def rss_mb(procs):
    total = 0
    for p in procs:
        try:
            ps = psutil.Process(p.pid)
            total += sum(q.memory_info().rss for q in [ps, *ps.children(recursive=True)])
        except psutil.NoSuchProcess:
            pass
    return total / 2 ** 20


def link_bytes(lab, hosts):
    """host -> (bytes received, bytes sent) on its link so far."""
    out = {}
    for host in hosts:
        stats = json.loads(_run(lab.namespaces[host], "ip", "-j", "-s", "link", "show", HOST_IFACE).stdout)[0]["stats64"]
        out[host] = (stats["rx"]["bytes"], stats["tx"]["bytes"])
    return out


def rates(before, after, seconds):
    """host -> (in kbit/s, out kbit/s) between two link_bytes readings."""
    return {h: tuple(8 * (b - a) / 1000 / seconds for a, b in zip(before[h], after[h])) for h in before}


def measure(k, seconds, form_timeout, wait_s=600.0, discovery="server"):
    with tempfile.TemporaryDirectory(prefix="lgpf-bench-multihost-") as tmp, \
            NetnsLab(["base"] + [f"robot_{i}" for i in range(k)]) as lab:
        tmp = Path(tmp)
        config, logs = config_for(k, tmp), tmp / "logs"
        logs.mkdir()
        ev, commands = tmp / "events.jsonl", tmp / "commands.jsonl"
        env = {h: {} for h in lab.hosts}
        if discovery == "server":      # the deployment's default across hosts (base.launch.py, robot.launch.py)
            lab.start("base", discovery_server_command(DISCOVERY_PORT, {**os.environ, **lab.env()}),
                      logs / "discovery-server.log")
            env = {h: client_environment(f"{'127.0.0.1' if h == 'base' else lab.addresses['base']}:{DISCOVERY_PORT}")
                   for h in lab.hosts}
        lab.start("base", [sys.executable, str(REPO / "test" / "multihost_probe.py"), "--robots", str(k), "--events",
                           str(ev), "--commands", str(commands)], logs / "probe.log", env["base"])

        def start(host, nodes):
            return [lab.start(host, argv, logs / f"{host}-{label}.log", env[host])
                    for label, argv in node_commands(nodes, logs)]
        t0 = time.time()
        base = start("base", base_host_nodes(k, config))
        robots = [start(f"robot_{i}", robot_host_nodes(i, k, config)) for i in range(k)]
        t_started = time.time()

        def unseen():
            got = {(e["name"], e["hw"]) for e in events(ev) if e["kind"] == "diag"}
            names = {n for n, _ in got}
            return ([f"/robot_{i}/bridge_node" for i in range(k) if ("lgpf_robot_bridge", f"/robot_{i}/bridge_node")
                     not in got] + [f"/robot_{i}/policy" for i in range(k) if f"lgpf_policy robot_{i}" not in names]
                    + sorted({"lgpf_formation", "lgpf_pattern_synth: synth_node"} - names))
        deadline = time.time() + wait_s
        while missing := unseen():
            if time.time() > deadline:
                dead = sum(p.poll() is not None for r in robots for p in r)
                return {"robots": k, "error": f"after {wait_s:.0f} s the base had not seen {len(missing)} of "
                                              f"{2 * k + 2} participants ({', '.join(missing[:8])}); "
                                              f"{dead} robot processes had exited"}
            time.sleep(0.5)
        t_seen = time.time()
        commands.write_text(json.dumps({"prompt": "a circle"}) + "\n")
        time.sleep(2.0)
        hosts = ["base"] + [f"robot_{i}" for i in range(k)]
        b0, c0, r0, w0 = link_bytes(lab, hosts), cpu_times(base), [cpu_times(r) for r in robots], time.time()
        time.sleep(seconds)
        b1, c1, r1, w1 = link_bytes(lab, hosts), cpu_times(base), [cpu_times(r) for r in robots], time.time()
        wire = rates(b0, b1, w1 - w0)
        share = {}
        for proc in base:
            label = Path(proc.log_path).stem.split("-", 1)[1]
            share[label] = cpu_times([proc])
        goals = next((e for e in events(ev) if e["kind"] == "goals" and len(e["goals"]) == k), None)
        formed, best = None, 0.0
        while goals and time.time() < goals["t"] + form_timeout and formed is None:
            done = [e for e in events(ev) if e["kind"] == "completion" and e["t"] > goals["t"] + 1.0]
            best = max([best] + [e["value"] for e in done])
            formed = next((e["t"] for e in done if e["value"] >= 0.95), None)
            time.sleep(1.0)
        return {"robots": k, "start_s": t_seen - t0, "discovery_s": t_seen - t_started,
                "base_cpu": 100 * (c1 - c0) / (w1 - w0), "base_share": share, "base_rss": rss_mb(base),
                "robot_cpu": 100 * sum(b - a for a, b in zip(r0, r1)) / (w1 - w0) / k,
                "robot_rss": sum(rss_mb(r) for r in robots) / k, "wire": wire,
                "formed": None if goals is None else (formed - goals["t"] if formed else f"not in {form_timeout:.0f} s "
                                                                                           f"(best {best:.2f})")}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, nargs="+", default=[10, 30, 50])
    ap.add_argument("--seconds", type=float, default=15.0)
    ap.add_argument("--form-timeout", type=float, default=90.0)
    ap.add_argument("--discovery", choices=DISCOVERY_MODES, default=discovery_mode(None, NetnsLab([]).env()),
                    help="a Fast DDS discovery server on the base host (the deployment's default across hosts), "
                         "or simple discovery")
    args = ap.parse_args(argv)
    reason = NetnsLab.unavailable()
    if reason:
        print(f"bench_multihost needs network namespaces: {reason}")
        return 2
    print(f"machine: {os.cpu_count()} CPUs, {psutil.virtual_memory().total / 2 ** 30:.0f} GiB, "
          f"load {os.getloadavg()[0]:.1f} at the start; {args.discovery} discovery")
    print(f"{'K':>4} {'start_s':>8} {'discovery_s':>11} {'base_cpu_%':>10} {'base_rss_MB':>11} {'robot_cpu_%':>11} "
          f"{'robot_rss_MB':>12}  formed_s")
    for k in args.robots:
        r = measure(k, args.seconds, args.form_timeout, discovery=args.discovery)
        if "error" in r:
            print(f"{k:>4}  {r['error']}", flush=True)
            continue
        formed = (f"{r['formed']:.1f}" if isinstance(r["formed"], float) else
                  "no goals: the circle does not fit K robots" if r["formed"] is None else str(r["formed"]))
        print(f"{k:>4} {r['start_s']:>8.1f} {r['discovery_s']:>11.1f} {r['base_cpu']:>10.0f} {r['base_rss']:>11.0f} "
              f"{r['robot_cpu']:>11.1f} {r['robot_rss']:>12.0f}  {formed}", flush=True)
        robot = [v for h, v in r["wire"].items() if h != "base"]
        print(f"      link kbit/s (wire): each robot host in {sum(v[0] for v in robot) / k:.0f} (max "
              f"{max(v[0] for v in robot):.0f}), out {sum(v[1] for v in robot) / k:.0f} (max {max(v[1] for v in robot):.0f}); "
              f"base in {r['wire']['base'][0]:.0f}, out {r['wire']['base'][1]:.0f}; load {os.getloadavg()[0]:.1f}",
              flush=True)
        print("      base CPU s by process over the run: " + ", ".join(f"{n} {v:.1f}" for n, v in r["base_share"].items()),
              flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
