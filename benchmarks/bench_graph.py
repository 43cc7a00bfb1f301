"""How fast the policy side of the ROS graph runs on this machine, for K = 10, 30, 100 robots, with the
policy nodes in one container process and in one process per robot.

Columns:
  infer_us   policy inference per observation inside the node (numpy actor, one observation per call)
  rate_hz    control rate the graph sustains: lock-step cycles per second in which a driver (standing in
             for the sim node) publishes all K observations and receives all K velocity offsets
  lat_med/p99_ms  observation -> velocity offset latency over DDS at a 10 Hz control rate
  cpu_%      CPU of the policy processes during the measurement (100 % = one core), the driver's own in ()
  rss_MB     resident memory of the policy processes
Observations are real ones (lgpf_sim.world.observation.observe of Poisson-disc robots and goals). DDS stays on
this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST).

--graph K ...: the simulation graph itself instead, the sim node (lgpf_sim.node.sim_node.SimNode, in this
process) and one policy container process, the shipped actor, arena grown to K = 30's density, 10 Hz of
simulated control at rate_factor 1 (not lockstep). Columns:
  rtf        real-time factor: simulated s per wall s over the measurement
  lat_med/p99_ms  a step's observations going out -> each robot's velocity offset handled in the sim node, over the
             offsets handled before the next step's observations went out (a robot's first offset handled after
             that counts for the next step)
  p99all     the p99 over every robot-step, a lost offset taken as later than the step: '>100' where over 1 % are lost
  lost       offsets that had not come back when the next step's observations went out
  missed     the sim node's own missed_cycles share (a robot stepped with a command older than one step)
  step_ms    the sim node's step callback (world step, K poses, K observations, completion), median and p99
  cpu_%      the container's CPU (the sim node's in ()); cpu_s/sim_s the same per simulated second, the CPU
             the graph needs to keep real time whatever else runs on the machine
  rss_MB     the container's resident memory (the sim node's process in ())
Each K runs in a process of its own, on the Fast DDS profile lgpf-up picks for that K (lgpf_bringup.dds_profile).
--profile DIR writes the sim node's cProfile and (py-spy on PATH) the container's py-spy samples.

    python benchmarks/bench_graph.py [--robots 10 30 100] [--max-per-robot 30] [--seconds 4]
    python benchmarks/bench_graph.py --graph 100 300 1000 [--executor events|single_threaded] [--profile DIR]
"""
import argparse
import array
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(5 + os.getpid() % 90))

import numpy as np  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "config"


def checkpoint(tmp):
    """The shipped checkpoint, or (said in the output) an untrained one of the same shape."""
    from lgpf_policy.checkpoint import CheckpointError, default_checkpoint, make_spec, save_actor
    from lgpf_sim.world.config import WorldConfig
    try:
        name = default_checkpoint(10)
        return name, name
    except CheckpointError:
        pass
    rng = np.random.default_rng(0)
    d, h = 24, 128
    w = {"l0.weight": rng.normal(0, .1, (h, d)), "l0.bias": np.zeros(h), "l1.weight": rng.normal(0, .1, (h, h)),
         "l1.bias": np.zeros(h), "l2.weight": rng.normal(0, .1, (5, h)), "l2.bias": np.zeros(5)}
    return str(save_actor(Path(tmp) / "untrained_128", w, make_spec(WorldConfig(), d, h, [10]))), "untrained 24-128-128-5"


def world_observations(k, rng):
    from lgpf_sim.world.config import WorldConfig
    from lgpf_sim.world.observation import observe
    from lgpf_sim.world.sampling import poisson_disc
    cfg = WorldConfig(half_width=max(3.0, 0.5 * np.sqrt(k)))
    pos = poisson_disc(k, cfg.start_spacing, cfg.half_width - cfg.radius, rng)
    goals = poisson_disc(k, cfg.goal_spacing, cfg.half_width - cfg.radius, rng)
    return np.asarray(observe(pos, rng.normal(0, 0.3, pos.shape), goals, cfg.k_nearest), np.float32)


def inference_us(actor, obs, repeats=3000):
    one = obs[:1]
    for _ in range(50):
        actor.offset(one)
    t = time.perf_counter()
    for _ in range(repeats):
        actor.offset(one)
    return 1e6 * (time.perf_counter() - t) / repeats


def proc_stats(pids):
    """(cpu seconds, rss MB) summed over pids."""
    tick = os.sysconf("SC_CLK_TCK")
    cpu = rss = 0.0
    for pid in pids:
        try:
            f = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            cpu += (int(f[11]) + int(f[12])) / tick
            for line in Path(f"/proc/{pid}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    rss += int(line.split()[1]) / 1024
        except (OSError, IndexError, ValueError):
            pass
    return cpu, rss


def start_policies(k, mode, ckpt, log_dir):
    params = ["--ros-args", "--params-file", str(CONFIG / "swarm.yaml"), "--params-file", str(CONFIG / "policy.yaml"),
              "-p", f"robots:={k}", "-p", f"checkpoint:={ckpt}"]
    if mode == "container":
        cmds = [[sys.executable, "-m", "lgpf_policy.policy_node", "--container", *params]]
    else:
        cmds = [[sys.executable, "-m", "lgpf_policy.policy_node", *params, "-r", f"__ns:=/robot_{i}",
                 "-p", f"robot_id:={i}"] for i in range(k)]
    procs = []
    for n, cmd in enumerate(cmds):
        with open(Path(log_dir) / f"{mode}_{k}_{n}.log", "w") as log:
            procs.append(subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True))
    return procs


def stop(procs):
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


class Driver:
    """Publishes observations, records when each robot's velocity offset comes back."""

    def __init__(self, k):
        import rclpy
        from geometry_msgs.msg import TwistStamped
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from std_msgs.msg import Float32MultiArray
        self.rclpy = rclpy
        self.node = rclpy.create_node(f"bench_driver_{k}")
        qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.Msg = Float32MultiArray
        self.pubs = [self.node.create_publisher(Float32MultiArray, f"/robot_{i}/observation", qos) for i in range(k)]
        self.reply = np.full(k, np.nan)
        for i in range(k):
            self.node.create_subscription(TwistStamped, f"/robot_{i}/velocity_offset",
                                          lambda m, i=i: self._on_reply(i), QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
        self.k = k

    def _on_reply(self, i):
        if np.isnan(self.reply[i]):
            self.reply[i] = time.perf_counter()

    def ready(self):
        n = self.node
        return all(p.get_subscription_count() >= 1 and n.count_publishers(f"/robot_{i}/velocity_offset") >= 1
                   for i, p in enumerate(self.pubs))

    def cycle(self, obs, wait_all, timeout):
        """Publish one observation per robot; returns per-robot latency (s, nan if no reply)."""
        self.reply[:] = np.nan
        sent = np.empty(self.k)
        for i, pub in enumerate(self.pubs):
            msg = self.Msg()
            msg.data = array.array("f", obs[i].tobytes())
            sent[i] = time.perf_counter()
            pub.publish(msg)
        deadline = time.perf_counter() + timeout
        while time.perf_counter() < deadline:
            self.rclpy.spin_once(self.node, timeout_sec=0.002)
            if wait_all and not np.isnan(self.reply).any():
                break
        return self.reply - sent

    def close(self):
        self.node.destroy_node()


def measure(k, mode, ckpt, obs, seconds, log_dir):
    t0 = time.monotonic()
    procs = start_policies(k, mode, ckpt, log_dir)
    driver = Driver(k)
    try:
        while not driver.ready():
            if any(p.poll() is not None for p in procs):
                raise RuntimeError(f"a policy process exited; see {log_dir}")
            if time.monotonic() - t0 > 60 + 2 * k:
                raise RuntimeError("policy nodes were not discovered in time")
            driver.rclpy.spin_once(driver.node, timeout_sec=0.1)
        startup = time.monotonic() - t0
        for _ in range(5):                                  # warm-up (first messages, discovery tails)
            driver.cycle(obs, True, 1.0)
        pids = [p.pid for p in procs]
        cpu0, _ = proc_stats(pids)
        me0 = time.process_time()
        w0 = time.monotonic()
        # latency at the 10 Hz control rate the policy was trained for
        lat = []
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            start = time.monotonic()
            lat.append(driver.cycle(obs, True, 0.1))
            time.sleep(max(0.0, 0.1 - (time.monotonic() - start)))
        lat = np.concatenate(lat)
        # lock-step: as fast as all K replies come back
        cycles, answered = 0, 0
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            r = driver.cycle(obs, True, 1.0)
            cycles += 1
            answered += int(np.isfinite(r).sum())
        rate = cycles / seconds
        wall = time.monotonic() - w0
        cpu1, rss = proc_stats(pids)
        me = time.process_time() - me0
        ok = np.isfinite(lat)
        return {"startup_s": startup, "rate_hz": rate, "answered": answered / max(1, cycles * k),
                "lat_med_ms": 1e3 * np.median(lat[ok]) if ok.any() else float("nan"),
                "lat_p99_ms": 1e3 * np.percentile(lat[ok], 99) if ok.any() else float("nan"),
                "lost": 1 - ok.mean(), "cpu": 100 * (cpu1 - cpu0) / wall, "driver_cpu": 100 * me / wall, "rss": rss}
    finally:
        driver.close()
        stop(procs)


def graph_world(k):
    """The deployed world (config/swarm.yaml) grown to K = 30's density beyond K = 30, as lgpf-eval
    --density-robots 30 grows it."""
    from lgpf_sim.world.config import deployed_world
    return deployed_world(k).for_robots(k, 30)


class GraphRun:
    """The sim node (lgpf_sim.node.sim_node.SimNode, in this process, spun as its executable spins it) and
    one policy container process: the deployed graph of the simulation. Records when each step's
    observations go out and when each robot's velocity offset comes back into the sim node."""

    def __init__(self, k, log_dir, container_prefix=(), executor="events"):
        import rclpy
        from rclpy.parameter import Parameter
        from lgpf_sim.node.sim_node import SimNode
        from lgpf_sim.world.sampling import poisson_disc
        self.k, self.cfg = k, graph_world(k)
        overrides = [Parameter("robots", value=k), Parameter("half_width", value=float(self.cfg.half_width)),
                     Parameter("publish_clock", value=True), Parameter("executor", value=executor)]
        run = self

        class TimedSim(SimNode):
            def publish_observations(self, observations):
                run.sent_observations()
                super().publish_observations(observations)

            def on_step(self):
                t = time.perf_counter()
                super().on_step()
                run.step_s.append(time.perf_counter() - t)

        self.sim = TimedSim(parameter_overrides=overrides)
        world = self.sim.world
        set_offset = world.set_offset

        def timed_set_offset(i, u):
            if math.isnan(self.arrived[i]):
                self.arrived[i] = time.perf_counter()
            set_offset(i, u)
        world.set_offset = timed_set_offset
        self.arrived = np.full(k, np.nan)
        self.sent = None
        self.latencies, self.step_s = [], []
        self.goals = poisson_disc(k, self.cfg.goal_spacing, self.cfg.half_width - self.cfg.radius,
                                  np.random.default_rng(1))
        params = ["--ros-args", "--params-file", str(CONFIG / "swarm.yaml"), "--params-file",
                  str(CONFIG / "policy.yaml"), "-p", f"robots:={k}", "-p", f"half_width:={self.cfg.half_width}",
                  "-p", "use_sim_time:=true"]    # as lgpf-up and sim.launch.py run it (lgpf_bringup.graph)
        with open(Path(log_dir) / f"graph_{k}.log", "w") as log:
            self.container = subprocess.Popen([*container_prefix, sys.executable, "-m", "lgpf_policy.policy_node",
                                               "--container", *params, "-p", f"executor:={executor}"],
                                              stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        from lgpf_ros.node_runner import make_executor
        self.executor = make_executor(self.sim.parameters["executor"])
        self.executor.add_node(self.sim)
        self.rclpy = rclpy

    def sent_observations(self):
        if self.sent is not None:
            self.latencies.append(self.arrived - self.sent)
        self.arrived = np.full(self.k, np.nan)
        self.sent = time.perf_counter()

    def spin(self, seconds):
        """Spins the sim node for seconds as lgpf_ros.node_runner.run_nodes spins it (the EventsExecutor's events
        run in C++ turns of at most EVENTS_TURN)."""
        from lgpf_ros.node_runner import EVENTS_TURN, turn_timeout
        from rclpy.task import Future
        end = time.monotonic() + seconds
        in_cpp, turn = turn_timeout(self.executor) is not None, Future()
        while (left := end - time.monotonic()) > 0:
            if in_cpp:
                self.executor.spin_until_future_complete(turn, timeout_sec=min(EVENTS_TURN, left))
            else:
                self.executor.spin_once(timeout_sec=min(0.05, left))

    def ready(self):
        sim = self.sim
        return all(p.get_subscription_count() >= 1 for p in sim.obs_pubs) and all(
            sim.count_publishers(f"/robot_{i}/velocity_offset") >= 1 for i in range(self.k))

    def measure(self, seconds, profile=None):
        t0 = time.monotonic()
        while not self.ready():
            if self.container.poll() is not None:
                raise RuntimeError("the policy container exited; see its log")
            if time.monotonic() - t0 > 120 + 0.3 * self.k:
                raise RuntimeError("policy nodes were not discovered in time")
            self.spin(1.0)
        startup = time.monotonic() - t0
        self.sim.world.set_goals(self.goals)
        self.spin(3.0)                                     # warm-up: first messages, discovery tails
        world = self.sim.world
        cpu0, _ = proc_stats([self.container.pid])
        me0, w0, sim0 = time.process_time(), time.monotonic(), world.time
        missed0, steps0 = world.missed_cycles, world.robot_steps
        self.latencies, self.step_s, self.sent = [], [], None
        if profile is not None:
            profile.enable()
        self.spin(seconds)
        if profile is not None:
            profile.disable()
        wall = time.monotonic() - w0
        cpu1, rss_container = proc_stats([self.container.pid])
        _, rss_sim = proc_stats([os.getpid()])
        lat = np.concatenate(self.latencies) if self.latencies else np.full(1, np.nan)
        ok = np.isfinite(lat)
        return {"startup_s": startup, "rtf": (world.time - sim0) / wall,
                "lat_med_ms": 1e3 * np.median(lat[ok]) if ok.any() else float("nan"),
                "lat_p99_ms": 1e3 * np.percentile(lat[ok], 99) if ok.any() else float("nan"),
                "lat_p99_all_ms": 1e3 * np.percentile(np.where(ok, lat, np.inf), 99, method="higher"),
                "lost": 1 - ok.mean(), "missed": (world.missed_cycles - missed0) / max(1, world.robot_steps - steps0),
                "step_ms": 1e3 * np.median(self.step_s) if self.step_s else float("nan"),
                "step_p99_ms": 1e3 * np.percentile(self.step_s, 99) if self.step_s else float("nan"),
                "cpu": 100 * (cpu1 - cpu0) / wall, "sim_cpu": 100 * (time.process_time() - me0) / wall,
                "rss": rss_container, "sim_rss": rss_sim}

    def close(self):
        stop([self.container])
        self.executor.shutdown(timeout_sec=5.0)
        self.sim.destroy_node()


GRAPH_HEADER = (f"{'K':>5} {'rtf':>5} {'lat_med_ms':>10} {'lat_p99_ms':>10} {'p99all':>6} {'lost':>5} {'missed':>6} "
                f"{'step_ms':>7} "
                f"{'step_p99':>8} {'cpu_%':>13} {'cpu_s/sim_s':>13} {'rss_MB':>13} {'start_s':>7}")


def graph_row(k, r):
    per_sim = [c / 100 / max(r['rtf'], 1e-9) for c in (r['cpu'], r['sim_cpu'])]
    p99_all = f"{r['lat_p99_all_ms']:.1f}" if math.isfinite(r['lat_p99_all_ms']) else ">100"
    return (f"{k:>5} {r['rtf']:>5.2f} {r['lat_med_ms']:>10.2f} {r['lat_p99_ms']:>10.2f} {p99_all:>6} {r['lost']:>5.1%} "
            f"{r['missed']:>6.1%} {r['step_ms']:>7.1f} {r['step_p99_ms']:>8.1f} {r['cpu']:>6.0f} ({r['sim_cpu']:>4.0f})"
            f" {per_sim[0]:>6.2f} ({per_sim[1]:>4.2f}) {r['rss']:>6.0f} ({r['sim_rss']:>4.0f}) {r['startup_s']:>7.1f}")


def graph_table(robots, args):
    """The graph table: one line per K, each K measured in a process of its own on the DDS profile lgpf-up picks
    for that K (lgpf_bringup.dds_profile; Fast DDS reads its profile once per process)."""
    from lgpf_bringup import dds_profile
    from lgpf_bringup.processes import config_dir
    profiles = {k: dds_profile.choose(k, config_dir()) for k in robots}
    print(f"bench_graph: {os.cpu_count()} CPUs, load average {' '.join(f'{x:.1f}' for x in os.getloadavg())}; "
          f"ROS_DOMAIN_ID {os.environ['ROS_DOMAIN_ID']}")
    for k, dds in profiles.items():
        print(f"  K = {k}: {dds.describe()}")
    print(f"graph: sim node (the benchmark's process for that K, its figures in ()) + one policy container process, "
          f"both on the {args.executor} executor, 10 Hz of simulated control at rate_factor 1, arena at K = 30's "
          "density; latency from the step's observations going out to each robot's offset handled in the sim node")
    print(GRAPH_HEADER)
    print("-" * len(GRAPH_HEADER), flush=True)
    for k, dds in profiles.items():
        argv = [sys.executable, str(Path(__file__).resolve()), "--graph-row", str(k), "--seconds", str(args.seconds),
                "--executor", args.executor, *(["--profile", args.profile] if args.profile else [])]
        done = subprocess.run(argv, env={**os.environ, **dds.environment()})   # the sim node and its container
        if done.returncode:
            print(f"{k:>5} failed: exit status {done.returncode}", flush=True)


def run_graph(robots, seconds, profile_dir, executor):
    """The rows of the graph table, one per K, measured in this process."""
    for k in robots:
        with tempfile.TemporaryDirectory(prefix="bench_graph_") as tmp:
            prefix, profile = (), None
            if profile_dir:
                import cProfile
                profile = cProfile.Profile()
                spy = shutil.which("py-spy")
                if spy:
                    prefix = (spy, "record", "-r", "50", "-f", "raw", "-o", str(Path(profile_dir) / f"container_{k}.txt"),
                              "--")
            run = GraphRun(k, tmp, prefix, executor)
            try:
                r = run.measure(seconds, profile)
            except RuntimeError as e:
                print(f"{k:>5} failed: {e}; {Path(tmp, f'graph_{k}.log').read_text()[-400:]}")
                continue
            finally:
                run.close()
            print(graph_row(k, r), flush=True)
            if profile is not None:
                import pstats
                with open(Path(profile_dir) / f"sim_{k}.txt", "w") as f:
                    pstats.Stats(profile, stream=f).sort_stats("cumulative").print_stats(40)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=int, nargs="+", default=[10, 30, 100])
    ap.add_argument("--modes", nargs="+", default=["container", "per-robot"], choices=["container", "per-robot"])
    ap.add_argument("--max-per-robot", type=int, default=30,
                    help="largest K run with one process per robot (each process holds rclpy + numpy)")
    ap.add_argument("--seconds", type=float, default=4.0, help="seconds per measurement phase")
    ap.add_argument("--graph", type=int, nargs="*", default=None, metavar="K",
                    help="instead: the sim node and one policy container at these K (default 100 300 1000)")
    ap.add_argument("--executor", default="events", choices=["events", "single_threaded"],
                    help="--graph: the executor of the sim node and of the container (their 'executor' parameter)")
    ap.add_argument("--profile", default="", metavar="DIR",
                    help="--graph: the sim node's cProfile (sim_<K>.txt) and, where py-spy is on PATH, the container's "
                         "py-spy samples (container_<K>.txt) into DIR")
    ap.add_argument("--graph-row", type=int, default=None, help=argparse.SUPPRESS)   # one K's row, in this process
    args = ap.parse_args()
    if args.graph is not None:
        graph_table(args.graph or [100, 300, 1000], args)
        return
    import rclpy
    from lgpf_policy.checkpoint import load_actor
    rclpy.init()
    if args.graph_row is not None:   # the graph of one K, on the DDS profile its parent set for it
        if args.profile:
            Path(args.profile).mkdir(parents=True, exist_ok=True)
        run_graph([args.graph_row], args.seconds, args.profile, args.executor)
        rclpy.try_shutdown()
        return
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory(prefix="bench_graph_") as tmp:
        ckpt, label = checkpoint(tmp)
        actor = load_actor(ckpt)
        print(f"bench_graph: actor {label}; {os.cpu_count()} CPUs, load average "
              f"{' '.join(f'{x:.1f}' for x in os.getloadavg())}; ROS_DOMAIN_ID {os.environ['ROS_DOMAIN_ID']}")
        header = (f"{'K':>4} {'mode':>10} {'infer_us':>9} {'rate_hz':>8} {'lat_med_ms':>10} {'lat_p99_ms':>10} "
                  f"{'lost':>5} {'cpu_%':>13} {'rss_MB':>7} {'start_s':>7}")
        print(header)
        print("-" * len(header))
        per_robot_rss = None
        for k in args.robots:
            obs = world_observations(k, rng)
            infer = inference_us(actor, obs)
            for mode in args.modes:
                if mode == "per-robot" and k > args.max_per_robot:
                    est = f" (about {per_robot_rss * k / 1024:.1f} GB RSS by the K={args.max_per_robot} figure)" \
                        if per_robot_rss else ""
                    print(f"{k:>4} {mode:>10} skipped: {k} policy processes{est} and their start-up CPU on "
                          f"{os.cpu_count()} shared cores; run with --max-per-robot {k}")
                    continue
                try:
                    r = measure(k, mode, ckpt, obs, args.seconds, tmp)
                except RuntimeError as e:
                    print(f"{k:>4} {mode:>10} failed: {e}")
                    continue
                if mode == "per-robot":
                    per_robot_rss = r["rss"] / k
                print(f"{k:>4} {mode:>10} {infer:>9.1f} {r['rate_hz']:>8.1f} {r['lat_med_ms']:>10.2f} "
                      f"{r['lat_p99_ms']:>10.2f} {r['lost']:>5.1%} {r['cpu']:>6.0f} ({r['driver_cpu']:>3.0f})"
                      f" {r['rss']:>7.0f} {r['startup_s']:>7.1f}", flush=True)
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
