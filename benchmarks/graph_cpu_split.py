"""Where the whole simulated graph's CPU goes: `lgpf-up --robots K --prompt P --stay` under `nice -n 5`, and once
the graph is up and the goals are out, a window of wall time over which each process's CPU and each of its
threads' (/proc/<pid>/task/<tid>/stat, threads grouped by name with digits as '#': dds.shm.# is Fast DDS'
shared-memory receive thread, the node's own name its Python main thread) is read, and the simulated time that
passed (lgpf-up's "(sim t ...)" lines). CPU divided by simulated time (core-s per sim-s) is what a process needs
for real time, whatever share of a loaded machine it got. Then SIGINT to lgpf-up (it stops its nodes) and
SIGKILL to every process group left.

    source .venv/bin/activate && source scripts/ros_env.sh
    python benchmarks/graph_cpu_split.py --robots 300 --window 60 --out /tmp/split_300

--tree DIR runs DIR/src/*'s packages (PYTHONPATH), e.g. `git archive <commit> src | tar -x -C DIR` for the
same run against an older commit. ROS_DOMAIN_ID is this shell's (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST).
"""
import argparse
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

CLK = os.sysconf("SC_CLK_TCK")
NODES = ("synth_node", "sim_node", "policy_container", "policy_node", "web_view", "bridge_node")
SIM_LINE = re.compile(r"\[\s*([\d.]+) s\] shape .*?\(sim t ([\d.]+) s\)")


def children(pid):
    """Pids whose parent is pid."""
    out = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                stat = (p / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(p.name))
    return out


def node_name(pid):
    for part in Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0"):
        text = part.decode(errors="replace")
        for name in NODES:
            if name in text:
                return name
    return f"pid {pid}"


def thread_cpu(pid):
    """{thread name, digits as '#': CPU seconds} of a process."""
    out = {}
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            stat = (task / "stat").read_text()
        except OSError:
            continue
        name = re.sub(r"\d+", "#", stat[stat.index("(") + 1:stat.rindex(")")])
        fields = stat.rsplit(")", 1)[1].split()
        out[name] = out.get(name, 0.0) + (int(fields[11]) + int(fields[12])) / CLK
    return out


def rss_mb(pid):
    return int(re.search(r"VmRSS:\s+(\d+)", Path(f"/proc/{pid}/status").read_text()).group(1)) / 1024


def load():
    return Path("/proc/loadavg").read_text().split()[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=int, required=True)
    ap.add_argument("--prompt", default="a heart")
    ap.add_argument("--window", type=float, default=60.0, help="wall seconds measured")
    ap.add_argument("--warmup", type=float, default=10.0, help="wall seconds after the goals before the window")
    ap.add_argument("--out", type=Path, required=True, help="new directory: lgpf-up's output and the node logs")
    ap.add_argument("--tree", type=Path, default=None, help="run DIR/src/*'s packages (PYTHONPATH)")
    ap.add_argument("--startup-timeout", type=float, default=600.0)
    ap.add_argument("--rate-factor", type=float, default=None, help="lgpf-up --rate-factor (default: sim.yaml's)")
    ap.add_argument("--lockstep", action="store_true", help="lgpf-up --lockstep")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=False)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    if args.tree is not None:
        env["PYTHONPATH"] = ":".join(str(p.resolve()) for p in sorted((args.tree / "src").iterdir()))
    out_file = args.out / "lgpf_up.log"
    argv = ["nice", "-n", "5", sys.executable, "-m", "lgpf_bringup.up", "--robots", str(args.robots), "--prompt",
            args.prompt, "--stay", "--startup-timeout", str(args.startup_timeout), "--log-dir", str(args.out / "logs"),
            *(["--rate-factor", str(args.rate_factor)] if args.rate_factor else []),
            *(["--lockstep"] if args.lockstep else [])]
    t0 = time.monotonic()
    with open(out_file, "w") as log:
        up = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True,
                              cwd=args.out)

    def text():
        return out_file.read_text(errors="replace")

    def sim_times():
        return [(float(a), float(b)) for a, b in SIM_LINE.findall(text())]

    nodes = set()   # every node pid seen, gathered while lgpf-up lives (once it dies they are no longer its children)

    def alive(what):
        nodes.update(children(up.pid))
        if up.poll() is not None:
            raise SystemExit(f"lgpf-up exited before {what}:\n" + text()[-2000:])

    print(f"{time.strftime('%H:%M:%S', time.gmtime())} UTC, load {load()}: lgpf-up --robots {args.robots} --prompt "
          f"{args.prompt!r} --stay{f' --rate-factor {args.rate_factor:g}' if args.rate_factor else ''}"
          f"{' --lockstep' if args.lockstep else ''}"
          f"{f' (packages of {args.tree})' if args.tree else ''}", flush=True)
    try:
        while "graph up" not in text():
            alive("the graph was up")
            if time.monotonic() - t0 > args.startup_timeout + 60:
                raise SystemExit(f"no graph within {args.startup_timeout + 60:g} s")
            time.sleep(2)
        nodes.update(children(up.pid))
        up_at = re.search(r"\[\s*([\d.]+) s\] graph up", text()).group(1)
        print(f"graph up at {up_at} s, load {load()}", flush=True)
        while len(sim_times()) < 2:
            alive("the goals")
            time.sleep(1)
        time.sleep(args.warmup)
        pids = {node_name(p): p for p in children(up.pid)}
        pids["lgpf-up"] = up.pid
        cpu0, (wall0, sim0), w0, load0 = ({n: thread_cpu(p) for n, p in pids.items()}, sim_times()[-1],
                                          time.monotonic(), load())
        time.sleep(args.window)
        cpu1, (wall1, sim1), w1, load1 = ({n: thread_cpu(p) for n, p in pids.items()}, sim_times()[-1],
                                          time.monotonic(), load())
        rss = {n: rss_mb(p) for n, p in pids.items()}
        if sim1 <= sim0 or wall1 <= wall0:
            raise SystemExit(f"the simulated clock did not advance in the {args.window:g} s window "
                             f"(lgpf-up's lines: {wall0:.1f} -> {wall1:.1f} s wall, {sim0:.1f} -> {sim1:.1f} s sim)")
        rtf, window = (sim1 - sim0) / (wall1 - wall0), w1 - w0
        print(f"window {window:.0f} s wall (load {load0} -> {load1}); lgpf-up's lines {wall0:.1f} -> {wall1:.1f} s: "
              f"{sim1 - sim0:.1f} s simulated in {wall1 - wall0:.1f} s (rtf {rtf:.2f})")
        total = 0.0
        for name in pids:
            per = {t: c - cpu0[name].get(t, 0.0) for t, c in cpu1[name].items()}
            cpu = sum(per.values())
            total += cpu
            top = ", ".join(f"{t} {100 * c / window:.0f}%" for t, c in sorted(per.items(), key=lambda kv: -kv[1])[:2])
            print(f"  {name:<17} {100 * cpu / window:5.1f}% of a core, {cpu / (rtf * window):5.2f} core-s per sim-s "
                  f"[{top}]  rss {rss[name]:.0f} MB")
        print(f"  {'all':<17} {100 * total / window:5.1f}% of a core, {total / (rtf * window):5.2f} core-s per "
              f"sim-s, rss {sum(rss.values()):.0f} MB", flush=True)
    finally:
        nodes.update(children(up.pid))
        if up.poll() is None:
            os.killpg(up.pid, signal.SIGINT)
            try:
                up.wait(timeout=60 + 0.1 * args.robots)
            except subprocess.TimeoutExpired:
                pass
        for pid in (up.pid, *nodes):   # every node runs in a session (process group) of its own
            try:
                os.killpg(pid, signal.SIGKILL)
            except OSError:
                pass
        up.wait()
        for line in text().splitlines():
            if "completion" in line and "collisions" in line or "control:" in line:
                print(line)
        print(f"{time.strftime('%H:%M:%S', time.gmtime())} UTC: done after {time.monotonic() - t0:.0f} s", flush=True)


if __name__ == "__main__":
    main()
