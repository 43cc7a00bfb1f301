"""What watching and recording cost: the same lgpf-up run (K robots, one shape, real time, --stay for a
fixed wall time) plain, with --bag DIR, and with --web PORT (the web_view node, no page open), and then
lgpf-replay of the bag.

Columns:
  cpu_s      CPU seconds of lgpf-up and every node process it started (getrusage of the children)
  graph_%    lgpf-up's graph_cpu_percent (the node processes only, 100 % = one core)
  bag_MB     size of the bag directory; msgs: messages in it; msg/s: per wall second of the run
  state_kB   size of the web view's /state snapshot at the end (what a page receives per update)
  replay_s   wall seconds of `lgpf-replay BAG --json` (read, decode, rebuild, score)
  equal      the replayed four metrics equal lgpf-up's --metrics-json
The machine is shared; run it on an idle one for stable numbers.

    python benchmarks/bench_watch_record.py [--robots 20] [--seconds 40]
"""
import argparse
import json
import os
import resource
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(5 + os.getpid() % 90))

METRICS = ("completion", "collisions", "inter_agent_distance", "time_to_formation")


def children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run(tmp, robots, seconds, extra, port=None):
    metrics = tmp / "metrics.json"
    cmd = [sys.executable, "-m", "lgpf_bringup.up", "--robots", str(robots), "--prompt", "the letter R",
           "--stay", "--timeout", str(seconds), "--metrics-json", str(metrics), *extra]
    state = {}

    def poll_state():   # the web view's snapshot near the end of the run
        import httpx
        deadline = time.monotonic() + seconds - 3
        while time.monotonic() < deadline:
            try:
                state["bytes"] = len(httpx.get(f"http://127.0.0.1:{port}/state", timeout=2).content)
            except Exception:
                pass
            time.sleep(1.0)
    poller = threading.Thread(target=poll_state, daemon=True) if port else None
    cpu0 = children_cpu()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    if poller:
        poller.start()
    proc.wait()
    cpu = children_cpu() - cpu0
    return cpu, json.loads(metrics.read_text()), state.get("bytes")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robots", type=int, default=20)
    p.add_argument("--seconds", type=float, default=40.0)
    args = p.parse_args()
    print(f"K = {args.robots}, 'the letter R', {args.seconds:g} s wall per run (--stay), 1x real time")
    print(f"{'run':8} {'cpu_s':>7} {'graph_%':>8} {'bag_MB':>7} {'msgs':>7} {'msg/s':>6} {'state_kB':>8} "
          f"{'replay_s':>8} {'equal':>5}")
    with tempfile.TemporaryDirectory(prefix="bench-watch-") as d:
        d = Path(d)
        for name in ("plain", "bag", "web"):
            tmp = d / name
            tmp.mkdir()
            port = free_port() if name == "web" else None
            extra = {"plain": [], "bag": ["--bag", str(tmp / "bag")], "web": ["--web", str(port)]}[name]
            cpu, live, state_bytes = run(tmp, args.robots, args.seconds, extra, port)
            bag_mb = msgs = rate = replay_s = equal = None
            if name == "bag":
                files = list((tmp / "bag").iterdir())
                bag_mb = sum(f.stat().st_size for f in files) / 1e6
                import yaml
                info = yaml.safe_load((tmp / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
                msgs = info["message_count"]
                rate = msgs / (info["duration"]["nanoseconds"] * 1e-9)
                t0 = time.monotonic()
                out = subprocess.run([sys.executable, "-m", "lgpf_bringup.replay", str(tmp / "bag"), "--json"],
                                     capture_output=True, text=True, check=True).stdout
                replay_s = time.monotonic() - t0
                again = json.loads(out)
                equal = all(again[m] == live[m] for m in METRICS)

            def f(v, fmt):
                return format("-", ">" + fmt.split(".")[0].rstrip("df")) if v is None else format(v, fmt)
            print(f"{name:8} {cpu:7.1f} {f(live.get('graph_cpu_percent'), '8.1f')} {f(bag_mb, '7.2f')} "
                  f"{f(msgs, '7d')} {f(rate, '6.0f')} {f(state_bytes and state_bytes / 1e3, '8.1f')} "
                  f"{f(replay_s, '8.1f')} {'-' if equal is None else ('yes' if equal else 'no'):>5}", flush=True)


if __name__ == "__main__":
    main()
