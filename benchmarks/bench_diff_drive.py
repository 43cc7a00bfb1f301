"""Diff-drive robots behind the robot bridge: how often, and how fast, K robots form a shape completely
through the whole ROS graph (`lgpf-up --dynamics diff_drive`), in both bridge modes.

Each run is one `lgpf-up` (its own process group, its own temporary log dir, --metrics-json read back)
with --seed s --start-seed s for s = first_seed .. first_seed + runs - 1, formed at completion 1.0 held
for the synth hold time. Columns:
  mode       bridge mode (target_position: position targets; cmd_vel: the bridge drives the robots)
  runs       runs made
  formed     runs formed completely within --within seconds of the goals' arrival (wall clock)
  med_s / max_s  median / largest wall seconds to formation over the runs that formed at all
  completions    each run's final completion (seed order); * marks a run that formed but after --within,
                 ! a run whose goal set did not have K goals (reported, still counted)

    python benchmarks/bench_diff_drive.py [--runs 10] [--first-seed 0] [--modes target_position cmd_vel]
        [--robots 10] [--prompt "a circle"] [--timeout 90] [--within 60] [--config-dir DIR] [--assist [P]]
        [--lgpf-up-arg ...]

Run it with the venv and scripts/ros_env.sh sourced (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST). Every
lgpf-up is killed by process group on exit (also on Ctrl-C), and the temporary logs are removed
(kept with --keep-logs).
"""
import argparse
import json
import re
import os
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(5 + os.getpid() % 90))

RUNNING: list[subprocess.Popen] = []


def kill_group(p: subprocess.Popen, grace: float = 10.0) -> None:
    """SIGINT to the run's process group (lgpf-up stops its graph), SIGKILL to what is left."""
    if p.poll() is None:
        try:
            os.killpg(p.pid, signal.SIGINT)
        except ProcessLookupError:
            pass
        try:
            p.wait(timeout=grace)
        except subprocess.TimeoutExpired:
            pass
    try:
        os.killpg(p.pid, signal.SIGKILL)   # nodes lgpf-up left behind, if any
    except (ProcessLookupError, PermissionError):
        pass
    p.wait()


def cleanup(*_):
    for p in list(RUNNING):
        kill_group(p, grace=3.0)
    RUNNING.clear()


def one_run(args, mode: str, seed: int, tmp: Path) -> dict:
    log_dir = tmp / f"{mode}_{seed}"
    metrics = log_dir / "metrics.json"
    cmd = ["lgpf-up", "--robots", str(args.robots), "--prompt", args.prompt, "--dynamics", "diff_drive",
           "--bridge-mode", mode, "--timeout", str(args.timeout), "--formed-at", str(args.formed_at),
           "--seed", str(seed), "--start-seed", str(seed), "--metrics-json", str(metrics),
           "--log-dir", str(log_dir)]
    if args.config_dir:
        cmd += ["--config-dir", args.config_dir]
    if args.assist is not None:
        cmd += ["--assist", str(args.assist)]
    cmd += args.lgpf_up_arg
    log_dir.mkdir(parents=True)
    t0 = time.monotonic()
    with open(log_dir / "lgpf_up.out", "w") as out:
        p = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
        RUNNING.append(p)
        try:
            p.wait(timeout=args.timeout + 120)
        except subprocess.TimeoutExpired:
            pass
        finally:
            kill_group(p)
            RUNNING.remove(p)
    row = {"mode": mode, "seed": seed, "rc": p.returncode, "formed": False, "seconds": None,
           "completion": None, "elapsed": round(time.monotonic() - t0, 1)}
    try:
        m = json.loads(metrics.read_text())
        shape = m["shapes"][-1] if m.get("shapes") else {}
        row["formed"] = bool(shape.get("formed"))
        row["seconds"] = shape.get("wall_seconds")
        row["completion"] = m.get("completion")
        row["collisions"] = m.get("collisions")
        if m.get("status") not in ("formed", "timeout"):   # the graph did not come up or broke
            row["error"] = f"lgpf-up: {m.get('status')}"
    except (OSError, ValueError, KeyError, IndexError) as e:
        row["error"] = f"no metrics ({e}); last output: " + (log_dir / "lgpf_up.out").read_text()[-400:]
    # a goal set of another size than K (a synth node configured for another K) is not this benchmark
    counts = re.findall(r": (\d+) goals$", (log_dir / "lgpf_up.out").read_text(), re.M)
    if counts and int(counts[-1]) != args.robots:
        row["error"] = f"{counts[-1]} goals for {args.robots} robots"
    return row


def table(rows, within: float) -> str:
    lines = [f"{'mode':16s} {'runs':>4s} {'formed<=%gs' % within:>11s} {'med_s':>6s} {'max_s':>6s}  completions"]
    for mode in dict.fromkeys(r["mode"] for r in rows):
        rs = [r for r in rows if r["mode"] == mode]
        times = [r["seconds"] for r in rs if r["formed"] and r["seconds"] is not None]
        ok = sum(r["formed"] and r["seconds"] is not None and r["seconds"] <= within for r in rs)
        comps = " ".join("-" if r["completion"] is None else ("!" if "error" in r else "") +
                         f"{r['completion']:.1f}" + ("*" if r["formed"] and (r["seconds"] or 0) > within else "")
                         for r in rs)
        med = f"{statistics.median(times):6.1f}" if times else f"{'-':>6s}"
        mx = f"{max(times):6.1f}" if times else f"{'-':>6s}"
        lines.append(f"{mode:16s} {len(rs):4d} {ok:>8d}/{len(rs):<2d} {med} {mx}  {comps}")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--first-seed", type=int, default=0)
    p.add_argument("--modes", nargs="+", default=["target_position", "cmd_vel"],
                   choices=["target_position", "cmd_vel"])
    p.add_argument("--robots", type=int, default=10)
    p.add_argument("--prompt", default="a circle")
    p.add_argument("--timeout", type=float, default=90.0, help="lgpf-up --timeout (wall s)")
    p.add_argument("--within", type=float, default=60.0, help="formed within this many wall s counts")
    p.add_argument("--formed-at", type=float, default=1.0)
    p.add_argument("--config-dir", default=None)
    p.add_argument("--assist", type=float, nargs="?", const=10.0, default=None)
    p.add_argument("--lgpf-up-arg", action="append", default=[], help="one more argument for lgpf-up")
    p.add_argument("--keep-logs", action="store_true")
    p.add_argument("--json", type=Path, default=None, help="also write every run's row here")
    args = p.parse_args(argv)

    signal.signal(signal.SIGTERM, lambda *_: (cleanup(), sys.exit(143)))
    tmp = Path(tempfile.mkdtemp(prefix="bench_diff_drive_"))
    rows = []
    try:
        for mode in args.modes:
            for seed in range(args.first_seed, args.first_seed + args.runs):
                row = one_run(args, mode, seed, tmp)
                rows.append(row)
                print(f"{mode} seed {seed}: formed {row['formed']} in {row['seconds']} s, completion "
                      f"{row['completion']}, collisions {row.get('collisions')} ({row['elapsed']} s)"
                      + (f"  {row['error']}" if 'error' in row else ""), flush=True)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
    finally:
        cleanup()
        if args.keep_logs:
            print(f"logs in {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    print()
    print(f"K = {args.robots}, {args.prompt!r}, formed at {args.formed_at:g}, lgpf-up timeout {args.timeout:g} s"
          + (f", assist {args.assist:g} s" if args.assist is not None else "")
          + (f", config {args.config_dir}" if args.config_dir else ""))
    print(table(rows, args.within))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
