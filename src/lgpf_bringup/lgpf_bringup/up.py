"""lgpf-up: bring the LGPF ROS graph up for simulation on a machine without the ROS CLI.

Starts the same executables `ros2 launch lgpf_bringup sim.launch.py` starts (synth node, sim node, policy
nodes in one container or one process per robot, and the bridge in diff-drive mode), with the same
parameter files, each in its own process group; waits for the graph; publishes the prompt; prints
completion over time; exits 0 once the (last) shape of the chain is formed (1 on timeout), writing the
metrics (lgpf_sim.world.metrics on the trajectory recorded from the sim node's /lgpf/poses, or from each
/robot_<i>/pose when --bag records them) and a GIF/PNG recorded from the same poses. Ctrl-C stops everything.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from lgpf_bringup import dds_profile
from lgpf_bringup.graph import GraphPlan
from lgpf_bringup.options import add_arguments, argparse_type, argument_type
from lgpf_bringup.monitor import FormationWatch, GraphMonitor, announce_web, open_bag, wait_for_graph
from lgpf_bringup.processes import (BringupError, ProcessSet, check_alive, config_dir, cpu_seconds, interrupt_on_signals,
                                    local_dds_environment, node_commands, raise_if_interrupted, tail)
from lgpf_ros.launch_support import Number
from lgpf_ros.parameter_files import NODE_FILES, SWARM_FILE, read_parameters
from lgpf_sim.world.config import ROBOTS, deployed_world
from lgpf_sim.world.recording import TrajectoryRecorder, print_shape_metrics, write_recording

WORLD = deployed_world()   # the world defaults where swarm.yaml leaves one out


UP_HELPS = {   # lgpf-up's wording where its flag differs from the launch argument's
    "robots": "K robots (default: config/swarm.yaml)",
    "checkpoint": "actor checkpoint name or .npz (default: config/policy.yaml)",
    "action": "how the policies act (default: config/policy.yaml, auto: as the checkpoint declares)",
    "seed": "sampled policies: robot i draws from SEED + i, for a repeatable run (default: config/policy.yaml)",
    "rate_factor": "simulated seconds per wall second (default: config/sim.yaml, real time)",
    "mode": "diff_drive: the bridge sends position targets, or drives the robots with cmd_vel",
}
POSITIVE, AT_LEAST_ZERO = Number(0.0, low_open=True, unit="s"), Number(0.0, unit="s")


def parse_args(argv):
    p = argparse.ArgumentParser(prog="lgpf-up", description=__doc__.split("\n\n")[0])
    p.add_argument("--prompt", required=True, help='shape description, e.g. "the letter R, then a heart"')
    p.add_argument("--timeout", type=argparse_type(POSITIVE), default=None,
                   help="seconds (wall clock, from start) before giving up with exit status 1")
    p.add_argument("--metrics-json", type=Path, default=None, help="write the final metrics here")
    p.add_argument("--record", type=Path, default=None,
                   help="write the recorded formation (the robots' poses): out.gif (+ out.png) or out.png")
    p.add_argument("--bag", type=Path, default=None, metavar="DIR",
                   help="record the run's topics into the new directory DIR as a rosbag2 bag (MCAP storage; "
                        "lgpf-replay DIR draws and scores it again)")
    p.add_argument("--web", type=argument_type("web"), nargs="?", const=True, default=None, metavar="PORT",
                   help="serve the live web view on http://127.0.0.1:PORT/ while the graph runs (default: "
                        "config/web.yaml's port, 8088, or the next free one of its port_tries; an explicit "
                        "PORT must be free)")
    p.add_argument("--backend", choices=("builtin", "openai"), default=None,
                   help="the synth node's back end: builtin shapes, or openai, any OpenAI-compatible LLM "
                        "server such as lgpf-llm-serve (default: config/synth.yaml)")
    p.add_argument("--base-url", default=None,
                   help="openai: the server up to /v1 (default: config/synth.yaml, where lgpf-llm-serve listens)")
    p.add_argument("--model", default=None, help="openai: the model name sent (default: config/synth.yaml)")
    p.add_argument("--llm-mode", choices=("coordinates", "program"), default=None,
                   help="openai: the LLM lists box centres, or writes a shape program (default: config/synth.yaml)")
    add_arguments(p, ("robots", "dynamics", "mode", "processes", "rate_factor"), UP_HELPS)
    p.add_argument("--lockstep", action="store_true",
                   help="holonomic: the sim waits for every policy's answer before each step (a loaded machine "
                        "then runs slower than --rate-factor instead of delaying commands)")
    p.add_argument("--shield", action="store_true",
                   help="collision shield on (lgpf_sim.safety.shield; on the sim node, or the bridge for diff_drive)")
    p.add_argument("--assist", type=argument_type("assist"), nargs="?", const=10.0, default=None,
                   metavar="PATIENCE",
                   help="finishing assist on (lgpf_sim.safety.assist): robots off every goal for PATIENCE simulated s "
                        "(default 10) are pulled to the uncovered goals (default: off, config/sim.yaml and, behind "
                        "the bridge, config/bridge.yaml)")
    p.add_argument("--no-assist", dest="assist", action="store_false", help="finishing assist off")
    add_arguments(p, ("checkpoint", "action", "seed"), UP_HELPS)
    p.add_argument("--formed-at", type=argparse_type(Number(0.0, 1.0, low_open=True)), default=None,
                   help="completion that counts as formed, also the chain's threshold (default: config/synth.yaml)")
    p.add_argument("--hold", type=argparse_type(AT_LEAST_ZERO), default=None,
                   help="simulated seconds completion must stay there (default: config/synth.yaml)")
    add_arguments(p, ("start_seed", "half_width", "large_swarm_from"), UP_HELPS)
    p.add_argument("--config-dir", default=None, help="directory with swarm.yaml, sim.yaml, ...")
    p.add_argument("--log-dir", type=Path, default=None, help="node logs (default: a temporary directory)")
    p.add_argument("--stay", action="store_true", help="keep the graph running after formation until Ctrl-C")
    p.add_argument("--startup-timeout", type=argparse_type(POSITIVE), default=None,
                   help="seconds to wait for the graph to come up (default 30 + 0.5 s per process + 0.25 s per robot)")
    args = p.parse_args(argv)
    if args.bag is not None and args.bag.exists():
        p.error(f"--bag {args.bag}: exists; the bag is written into a new directory")
    return args


@dataclass
class RunSetup:
    """What the parameter files and the flags make of a run."""
    config_dir: Path
    robots: int
    dt: float
    radius: float
    half_width: float
    threshold: float
    """completion that counts as formed (also the chain's threshold)"""
    hold: float
    """simulated seconds completion must stay at the threshold"""
    rate_factor: float
    labels: list
    """the chain's shapes, in order"""
    plan: GraphPlan
    actor: str = ""
    """the checkpoint the policies run: --checkpoint, policy.yaml's, or the shipped actor for K (and swarm.yaml's
    observation, when it names one)"""
    dds: dds_profile.DdsProfile | None = None
    """the Fast DDS profile of the swarm-wide processes and lgpf-up's own monitor (lgpf_bringup.dds_profile)"""


def read_setup(args, cdir: Path, env: dict | None = None) -> RunSetup:
    """The run of these flags and files, its DDS profile chosen for the nodes' environment `env` (default:
    this process's). Raises
    ValueError, TypeError or yaml.YAMLError when the files or the flags make no graph, FileNotFoundError
    when the chosen DDS profile is missing."""
    from lgpf_pattern_synth.synthesis import split_chain

    swarm = read_parameters(cdir / SWARM_FILE)
    synth = read_parameters(cdir / NODE_FILES["synth_node"])
    sim = read_parameters(cdir / NODE_FILES["sim_node"])
    robots = args.robots or int(swarm.get("robots", ROBOTS))
    dt, radius = (float(swarm.get(k, getattr(WORLD, k))) for k in ("dt", "radius"))
    threshold = args.formed_at if args.formed_at is not None else float(synth.get("completion_threshold", 0.95))
    hold = args.hold if args.hold is not None else float(synth.get("hold_time", 1.0))
    rate_factor = args.rate_factor if args.rate_factor is not None else float(sim.get("rate_factor", 1.0))
    labels = split_chain(args.prompt)
    plan = GraphPlan(robots, args.dynamics, args.processes, args.rate_factor, args.checkpoint, threshold, hold,
                     {} if args.start_seed is None else {"start_seed": args.start_seed}, args.mode,
                     args.lockstep, args.action, args.seed, args.shield, args.assist,
                     web=False if args.web is None else args.web,
                     synth_overrides={k: v for k, v in (("backend", args.backend), ("base_url", args.base_url),
                                                        ("model", args.model), ("llm_mode", args.llm_mode))
                                      if v is not None},
                     half_width=args.half_width)
    half_width = plan.arena_half_width(cdir)
    return RunSetup(cdir, robots, dt, radius, half_width, threshold, hold, rate_factor, labels, plan,
                    running_actor(args.checkpoint, swarm, read_parameters(cdir / NODE_FILES["policy_node"]), robots),
                    dds_profile.choose(robots, config_dir(), os.environ if env is None else env,
                                       args.large_swarm_from))


def running_actor(checkpoint: str | None, swarm: dict, policy: dict, robots: int) -> str:
    """The name of the checkpoint the policy nodes load (as lgpf_policy.policy_node picks it)."""
    from lgpf_policy.checkpoint import default_checkpoint   # the graph runs lgpf_policy's nodes
    name = checkpoint or policy.get("checkpoint") or ""
    if name:
        return Path(str(name)).stem
    return default_checkpoint(robots, observation=swarm.get("observation") or None)   # '': the shipped one for K


def announce(args, run: RunSetup, processes: int, log_dir: Path) -> None:
    labels = run.labels
    print(f"lgpf-up: actor {run.actor}; {run.robots} robots in a {2 * run.half_width:g} m arena, {args.dynamics}, "
          f"policies in "
          f"{'one container' if args.processes == 'container' else f'{run.robots} processes'}, "
          f"{run.rate_factor:g}x real time; prompt {args.prompt!r} ({len(labels)} shape{'s' * (len(labels) > 1)}); "
          f"formed at completion >= {run.threshold:g} for {run.hold:g} s"
          f"{'; shield on' if args.shield else ''}"
          f"{'; assist off' if args.assist is False else ''}"
          f"{f'; assist after {args.assist:g} s' if isinstance(args.assist, float) else ''}"
          f"; {run.dds.describe()}", flush=True)
    print(f"lgpf-up: parameters from {run.config_dir} and <node>.params.yaml, node logs in {log_dir}", flush=True)


def run_graph(args, run: RunSetup, commands, procs, recorder, t_start: float):
    """Starts the processes, waits for the graph, follows the chain. Returns (status, reason, monitor,
    graph CPU seconds, wall seconds since the prompt); the processes are left to the caller to stop."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    os.environ.update(run.dds.environment())   # the monitor takes the whole swarm's poses too
    rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)   # Ctrl-C is a KeyboardInterrupt here
    interrupt_on_signals()
    monitor = bag = None
    dead_policies: set = set()
    try:
        for name, argv_, extra_env in commands:
            procs.start(name, argv_, extra_env)
        if args.bag is not None:
            bag = open_bag(args.bag, run.robots, run.dt, run.radius, run.half_width, run.actor)
        monitor = GraphMonitor(run.robots, recorder, run.labels, run.plan.required_nodes(), tap=bag and bag.tap)
        if bag is not None:
            bag.subscribe_rest(monitor.node, monitor.topics)
        wait_for_graph(monitor, procs, dead_policies, len(commands), run.robots, args, t_start)
        print(f"[{time.monotonic() - t_start:6.1f} s] graph up: {len(commands)} processes; "
              f"publishing the prompt", flush=True)
        watch = FormationWatch(args, run, monitor, recorder, t_start)
        cpu0 = cpu_seconds(procs.pids())
        while True:
            monitor.spin_once(0.05)
            raise_if_interrupted()
            check_alive(procs, dead_policies)
            announce_web(monitor)
            ended = watch.step(time.monotonic())
            if ended:
                break
        return (*ended, monitor, cpu_seconds(procs.pids()) - cpu0, time.monotonic() - watch.prompt_time)
    except KeyboardInterrupt:
        return 130, "interrupted", monitor, None, None
    except BringupError as e:
        print(f"lgpf-up: {e}", file=sys.stderr, flush=True)
        return 2, str(e), monitor, None, None
    except Exception:  # a bug here must still stop the graph and say what happened
        import traceback
        traceback.print_exc()
        return 2, "internal error", monitor, None, None
    finally:
        if monitor is not None:
            monitor.close()
        rclpy.try_shutdown()
        # a node of K robots needs time to close its K topics (the container of 1000 about 28 s); one that SIGTERM or
        # SIGKILL ends leaves its Fast DDS shared-memory segment in /dev/shm (16 MB on the large-swarm profile)
        procs.stop(grace=5.0 + 0.05 * run.robots)
        if bag is not None:
            bag.writer.close()
            print(f"lgpf-up: {bag.writer.count} messages recorded in {args.bag} (rosbag2, MCAP)")


def report(args, run: RunSetup, status, reason, monitor, procs, recorder, t_start, graph_cpu, graph_wall) -> None:
    """The final metrics on stdout, in --metrics-json and as the --record pictures."""
    if status == 2:
        for name, code, log in procs.dead()[:3]:
            print(f"--- {name} (exit {code}), last lines of {log}:\n{tail(log)}", file=sys.stderr)
    result = summarize(recorder, run.radius, status, reason, args, run.robots, t_start, graph_cpu, graph_wall)
    result["actor"] = run.actor
    result["dds_profile"] = run.dds.as_json()
    sim_status = monitor.sim_status if monitor is not None else {}
    if sim_status.get("robot_steps", "0") not in ("0", ""):
        # robot-steps whose command was not the answer to the previous observation (machine load)
        result["missed_control_cycles"] = round(int(sim_status["missed_cycles"]) / int(sim_status["robot_steps"]), 4)
    if "real_time_factor" in sim_status:
        result["real_time_factor"] = float(sim_status["real_time_factor"])
    if "missed_control_cycles" in result:
        print(f"  control: {result['missed_control_cycles']:.1%} of robot-steps without a fresh answer, "
              f"sim at {result.get('real_time_factor', float('nan')):.2f}x real time")
    if args.metrics_json:
        args.metrics_json.parent.mkdir(parents=True, exist_ok=True)
        args.metrics_json.write_text(json.dumps(result, indent=1) + "\n")
        print(f"lgpf-up: metrics written to {args.metrics_json}")
    if args.record and recorder.segments:
        for path in write_recording(recorder, args.record, run.half_width, run.radius):
            print(f"lgpf-up: recording written to {path}")


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    t_start = time.monotonic()
    env = local_dds_environment()
    try:
        cdir = config_dir(args.config_dir)
    except BringupError as e:
        print(f"lgpf-up: {e}", file=sys.stderr)
        return 2
    from lgpf_pattern_synth.errors import SynthesisError
    try:
        run = read_setup(args, cdir, env)
    except SynthesisError as e:   # --prompt refused before any node starts (empty, a chain step left empty)
        print(f"lgpf-up: --prompt: {e}", file=sys.stderr)
        return 2
    except (ValueError, TypeError, yaml.YAMLError) as e:
        print(f"lgpf-up: the parameter files in {cdir} or the flags make no graph: {e}", file=sys.stderr)
        return 2
    except FileNotFoundError as e:
        print(f"lgpf-up: {e}", file=sys.stderr)
        return 2
    tmp = None if args.log_dir else Path(tempfile.mkdtemp(prefix="lgpf-up-"))
    log_dir = args.log_dir or tmp
    log_dir.mkdir(parents=True, exist_ok=True)
    nodes = run.plan.nodes(cdir)
    commands = [(label, argv_, run.dds.environment() if dds_profile.swarm_wide(node.executable) else {})
                for node, (label, argv_) in zip(nodes, node_commands(nodes, log_dir))]
    announce(args, run, len(commands), log_dir)
    procs = ProcessSet(log_dir, env)
    recorder = TrajectoryRecorder(run.robots, run.dt)
    status, reason, monitor, graph_cpu, graph_wall = run_graph(args, run, commands, procs, recorder, t_start)
    report(args, run, status, reason, monitor, procs, recorder, t_start, graph_cpu, graph_wall)
    if tmp is not None and status in (0, 1, 130):   # after a failure its node logs are kept for reading
        shutil.rmtree(tmp, ignore_errors=True)
    if status == 130:
        print("lgpf-up: interrupted, graph stopped")
    return status


def summarize(recorder, radius, status, reason, args, robots, t_start, graph_cpu, graph_wall) -> dict:
    shapes = [recorder.metrics(k, radius) for k in range(len(recorder.segments))]
    last = shapes[-1] if shapes else {}
    result = {
        "status": reason,
        "prompt": args.prompt,
        "robots": robots,
        "dynamics": args.dynamics,
        "processes": args.processes,
        "completion": last.get("completion"),
        "collisions": last.get("collisions"),
        "inter_agent_distance": last.get("inter_agent_distance"),
        "time_to_formation": last.get("time_to_formation"),
        "shapes": shapes,
        "wall_seconds": round(time.monotonic() - t_start, 1),
        "graph_cpu_percent": (None if not graph_wall else round(100 * graph_cpu / graph_wall, 1)),
    }
    print("lgpf-up: " + {"formed": "formed", "timeout": "timed out", "interrupted": "interrupted"}.get(reason, "failed"))
    print_shape_metrics(shapes)
    return result


if __name__ == "__main__":
    sys.exit(main())
