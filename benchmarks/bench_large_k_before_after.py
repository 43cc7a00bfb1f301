"""Before/after at K = 1000, B = 1 in one run: the vec env step (paper observation, fixed actions: bench_env's cell)
and (--claims) the sensed_claims observation + imitation_claims actor step, and (--cells) the vec env step of other
cells (K, B, observation), timed by CPU time and the wall clock,
alternating between the code at --before (git archive into a temp dir) and the working tree, each in its own
subprocess with one BLAS and one torch thread. The dense claims step of the old code takes tens of seconds at
K = 1000 (a [K, K, G] array), so --claims runs long.

    python benchmarks/bench_large_k_before_after.py --before 774d487
    python benchmarks/bench_large_k_before_after.py --before e733c13 --cells 30:64:paper 30:1024:paper 30:64:sensed_claims
"""
import argparse, json, subprocess, sys, tempfile
from pathlib import Path
CODE = r'''
import os, sys, time, json
os.environ["OPENBLAS_NUM_THREADS"] = "1"
sys.path[:0] = [sys.argv[1] + "/src/lgpf_sim", sys.argv[1] + "/src/lgpf_policy"]
import numpy as np, torch
torch.set_num_threads(1)
from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.vec_env import VecFormationEnv
from lgpf_sim.world.observation import WorldObserver
from lgpf_sim.world.dynamics import mpe_step
from lgpf_sim.world.episodes import episode_sets
from lgpf_policy.checkpoint import load_actor
what = sys.argv[2]
def timed(f, seconds):
    f(); n = 0; w = time.perf_counter(); c = time.process_time()
    while time.perf_counter() - w < seconds:
        f(); n += 1
    return (time.perf_counter() - w) / n * 1e3, (time.process_time() - c) / n * 1e3
if what.startswith("vec"):
    _, k, b, obs = ("vec:1000:1:paper" if what == "vec" else what).split(":")
    k, b = int(k), int(b)
    cfg = WorldConfig(observation=obs, sensing_radius=4.0).for_robots(k, 30)
    env = VecFormationEnv(b, k, cfg, seed=0, pool_size=2); env.reset()
    a = torch.rand(b, k, 5, generator=torch.Generator().manual_seed(0))
    out = timed(lambda: env.step(a), 3.0 if what == "vec" else 1.0)
else:
    cfg = WorldConfig(observation="sensed_claims", sensing_radius=4.0).for_robots(1000, 30)
    _, pos, goals = episode_sets(1000, 1, cfg, 0)[0]
    st = {"p": pos, "v": np.zeros_like(pos)}; ob = WorldObserver(cfg); actor = load_actor("imitation_claims")
    def one():
        u = actor.offset(ob.observe(st["p"], st["v"], goals)).astype(np.float64)
        st["p"], st["v"] = mpe_step(st["p"], st["v"], np.clip(u, -1, 1), cfg)
    out = timed(one, 1.0)
print(json.dumps(out))
'''
ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
ap.add_argument("--before", default="774d487", help="the commit to compare with")
ap.add_argument("--claims", action="store_true", help="also the sensed_claims + actor step (slow before)")
ap.add_argument("--cells", nargs="*", default=[], metavar="K:B:OBSERVATION",
                help="also the vec env step of these cells (1 s each), e.g. 30:64:paper 30:64:sensed_claims")
args = ap.parse_args()
repo = Path(__file__).resolve().parent.parent
old = tempfile.mkdtemp(prefix="lgpf_before_")
archive = subprocess.run(["git", "-C", str(repo), "archive", args.before, "src/lgpf_sim", "src/lgpf_policy"],
                         capture_output=True, check=True).stdout
subprocess.run(["tar", "-x", "-C", old], input=archive, check=True)
roots = {f"before ({args.before})": old, "after (working tree)": str(repo)}
cases = [("vec", "vec env K=1000 B=1, paper observation, fixed actions")]
if args.claims:
    cases.append(("claims", "sensed_claims observation + imitation_claims actor + dynamics, K=1000"))
cases += [(f"vec:{cell}", f"vec env K={cell.split(':')[0]} B={cell.split(':')[1]}, {cell.split(':')[2]} observation, "
                          "fixed actions") for cell in args.cells]
for what, label in cases:
    best = {}
    for turn in range(2):
        for name, root in roots.items():
            wall, cpu = json.loads(subprocess.run([sys.executable, "-c", CODE, root, what], capture_output=True,
                                                  text=True, check=True).stdout.strip().splitlines()[-1])
            b = best.get(name, (1e9, 1e9)); best[name] = (min(b[0], wall), min(b[1], cpu))
    print(label)
    for name, (wall, cpu) in best.items():
        print(f"  {name:22s} {1e3 / cpu:8.1f} steps/s by CPU time ({cpu:.2f} ms), {1e3 / wall:8.1f} by the wall "
              f"clock ({wall:.2f} ms)")
