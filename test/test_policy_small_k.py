"""Small swarms form with the shipped default actor alone (issue 29's small-K defect: at K = 3 and 4 it left robots
standing off their goals, or wandering out of the arena, for the whole episode).

Offline (lgpf_sim's episode runner, the world the nodes run: deployed_world), no shield, no assist: fixed-seed
episodes of built-in shapes and of random Poisson-disc goals at K = 3 and 4 end with every goal covered.

The shipped imitation_claims, fitted at K = 10 ... 50 only, does not (expected to fail, strictly: the mark goes when
an actor that forms small swarms is shipped). The DAgger fine-tune with small K in the mix
(config/train/imitation_claims_small_k.yaml, resume/imitation_claims_small_k/best.npz) passes these tests but was
not shipped: it is slower at K = 20 and 30 in Table I (benchmarks/results/eval_small_k_after.txt)."""
import numpy as np
import pytest

from lgpf_policy import evaluate
from lgpf_policy.checkpoint import default_checkpoint, load_actor
from lgpf_policy.controllers import PolicyController
from lgpf_sim.world.config import deployed_world
from lgpf_sim.world.controllers import run_episode

SHAPES = ["a square", "a triangle", "the letter L"]
SEED = 29
SHIPPED_STALLS = pytest.mark.xfail(strict=True, reason="issue 29: the shipped imitation_claims never saw K < 10 and "
                                   "stalls at K = 3 and 4 (benchmarks/results/eval_small_k_before.txt)")


def completions(robots: int, episodes: int, shapes) -> list[float]:
    cfg = deployed_world().replace(episode_steps=600)          # 60 s, as lgpf-eval's shape episodes
    actor = load_actor(default_checkpoint(robots, observation=cfg.observation), cfg)
    ctrl = PolicyController(actor, cfg)
    out = []
    for _, starts, goals in evaluate.episode_sets(robots, episodes, cfg, shapes, SEED):
        traj = run_episode(ctrl, starts, goals, cfg)
        out.append(evaluate.score_episode(traj, goals, cfg.radius)["completion"])
    return out


@SHIPPED_STALLS
@pytest.mark.parametrize("robots", [3, 4])
def test_small_swarm_forms_shapes(robots):
    got = completions(robots, 6, SHAPES)
    assert got == [1.0] * len(got), f"K = {robots} shape episodes ended at completion {np.round(got, 3).tolist()}"


@SHIPPED_STALLS
@pytest.mark.parametrize("robots", [3, 4])
def test_small_swarm_forms_random_goals(robots):
    got = completions(robots, 4, [])
    assert got == [1.0] * len(got), f"K = {robots} random-goal episodes ended at completion {np.round(got, 3).tolist()}"
