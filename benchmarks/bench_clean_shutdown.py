"""How often a running LGPF graph stops cleanly on Ctrl-C: N runs of each launch (real `ros2 launch`)
and of lgpf-up, each with a prompt, the robots moving for --move seconds, then SIGINT to the process
group as a terminal sends it; a run is clean when every process it started exits 0, no traceback is in
any output or ROS log file, and no process is left (test/shutdown_check.py reads the runs).

    source .venv/bin/activate && source .venv/opt/ros2cli/setup.bash && source scripts/ros_env.sh
    python benchmarks/bench_clean_shutdown.py --runs 10 | tee benchmarks/results/bench_clean_shutdown.txt

--pythonpath DIR puts DIR first on the nodes' PYTHONPATH (e.g. a copy of an older lgpf_ros, to measure
the same runs against it).
"""
import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "test"))    # the run reader and the probe node the tests use

from shutdown_check import end, environment, follow_goals, lgpf_up_command, signal_and_read, start  # noqa: E402

DISCOVERY_PORT_FROM = 11811
SCENARIOS = {   # name -> (launches: [(label, command)], robots, prompt published here)
    "sim diff_drive": ([("sim", ["ros2", "launch", "lgpf_bringup", "sim.launch.py", "robots:=7", "dynamics:=diff_drive"])],
                       7, True),
    "sim holonomic": ([("sim", ["ros2", "launch", "lgpf_bringup", "sim.launch.py", "robots:=7"])], 7, True),
    "base + 2 robots": ([("base", ["ros2", "launch", "lgpf_bringup", "base.launch.py", "robots:=2", "simulate:=true"]),
                         *[(f"robot_{i}", ["ros2", "launch", "lgpf_bringup", "robot.launch.py", f"robot_id:={i}",
                                           "robots:=2"]) for i in range(2)]], 2, True),
    # the field deployment's default discovery (a discovery server on the base, every node its client), on
    # loopback: DISCOVERY_PORT_FROM + the domain id keeps each user's server apart on a shared machine
    "base + 2 robots, discovery server": (
        [("base", ["ros2", "launch", "lgpf_bringup", "base.launch.py", "robots:=2", "simulate:=true", "discovery:=server",
                   "discovery_port:={port}"]),
         *[(f"robot_{i}", ["ros2", "launch", "lgpf_bringup", "robot.launch.py", f"robot_id:={i}", "robots:=2",
                           "base_address:=127.0.0.1:{port}"]) for i in range(2)]], 2, True),
    "lgpf-up": ([("lgpf-up", lgpf_up_command("--robots", "7", "--prompt", "a circle", "--stay", "--timeout", "600"))], 7, False),
}


def one_run(scenario, run_dir, domain, move, pythonpath):
    from helpers import Probe
    launches, robots, prompt = SCENARIOS[scenario]
    procs = []
    port = DISCOVERY_PORT_FROM + domain
    server = "discovery:=server" in " ".join(c for _, cmd in launches for c in cmd)
    if server:      # the probe too: a client of the base's server
        os.environ["ROS_DISCOVERY_SERVER"] = f"127.0.0.1:{port}"
    else:
        os.environ.pop("ROS_DISCOVERY_SERVER", None)
    for label, cmd in launches:
        cmd = [c.format(port=port) for c in cmd]
        env = environment(domain, run_dir / label)
        if pythonpath:
            env["PYTHONPATH"] = f"{pythonpath}:{env.get('PYTHONPATH', '')}"
        if label == "lgpf-up":
            cmd = [*cmd, "--log-dir", str(run_dir / label / "nodes")]
        procs.append((start(cmd, run_dir / label, env), run_dir / label))
    probe = Probe("shutdown_bench")
    try:
        follow_goals(probe, robots, prompt="a circle" if prompt else None, timeout=180)
        time.sleep(move)
        return [signal_and_read(proc, d, "sigint-group") for proc, d in procs]
    finally:
        probe.close()
        for proc, d in procs:
            end(proc, d)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--scenarios", nargs="+", default=list(SCENARIOS), choices=list(SCENARIOS))
    ap.add_argument("--move", type=float, default=8.0, help="s the robots move before the Ctrl-C")
    ap.add_argument("--pythonpath", default="")
    ap.add_argument("--keep", type=Path, default=None, help="keep the runs' logs here")
    args = ap.parse_args()
    servers = {"discovery:=server" in " ".join(c for _, cmd in SCENARIOS[name][0] for c in cmd) for name in args.scenarios}
    if len(servers) > 1:     # Fast DDS reads ROS_DISCOVERY_SERVER once a process: this process's probe keeps the first
        sys.exit("a discovery server scenario runs alone (its probe is a discovery client for the rest of the process): "
                 "give it its own --scenarios")
    if shutil.which("ros2") is None:
        sys.exit("ros2 is not on PATH: source .venv/opt/ros2cli/setup.bash first")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    domain = int(os.environ.setdefault("ROS_DOMAIN_ID", "41"))
    root = args.keep or Path(tempfile.mkdtemp(prefix="lgpf-shutdown-"))
    print(f"# bench_clean_shutdown: {args.runs} runs per scenario, Ctrl-C (SIGINT to the process group) after "
          f"goals + {args.move:g} s of motion; ROS_DOMAIN_ID {domain}"
          f"{'; PYTHONPATH first: ' + args.pythonpath if args.pythonpath else ''}", flush=True)
    rows = []
    for scenario in args.scenarios:
        clean, processes, stop_s, problems = 0, 0, [], []
        for n in range(args.runs):
            stopped = one_run(scenario, root / scenario.replace(" ", "_") / f"run{n}", domain, args.move,
                              args.pythonpath)
            labels = [label for label, _ in SCENARIOS[scenario][0]]   # lgpf-up's own status on Ctrl-C: 130
            ok = all(s.clean and s.launcher_status == (130 if label == "lgpf-up" else 0)
                     for label, s in zip(labels, stopped))
            clean += ok
            processes += sum(len(s.started) for s in stopped)
            stop_s += [s.stop_s for s in stopped]
            print(f"{scenario} run {n + 1}: {'clean' if ok else 'NOT clean'}: "
                  + " | ".join(s.summary() for s in stopped), flush=True)
            if not ok:
                problems += [p for s in stopped for p in s.unclean + s.tracebacks]
        rows.append((scenario, clean, args.runs, processes, statistics.median(stop_s), max(stop_s), problems))
    print("\n| scenario | clean runs | processes stopped | stop s median | stop s max | what was not clean |")
    print("| --- | --- | --- | --- | --- | --- |")
    for scenario, clean, runs, processes, med, worst, problems in rows:
        print(f"| {scenario} | {clean} of {runs} | {processes} | {med:.2f} | {worst:.2f} | "
              f"{'; '.join(sorted(set(problems)))[:300] or '-'} |")
    if args.keep is None:
        shutil.rmtree(root, ignore_errors=True)
    return 0 if all(r[1] == r[2] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
