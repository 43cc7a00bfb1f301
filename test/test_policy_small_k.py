"""Small swarms form with the shipped default actor alone (issue 29's small-K defect: imitation_claims, fitted at
K = 10 ... 50 only, left robots standing off their goals at K = 3 and 4, or wandering out of the arena).

The default for K = 2 ... 5 is imitation_claims_small (its spec's serves_robots), the same recipe fine-tuned with
small K in the mix (config/train/imitation_claims_small_k.yaml). Offline (lgpf_sim's episode runner, the world the
nodes run: deployed_world), no shield, no assist: fixed-seed episodes of built-in shapes and of random Poisson-disc
goals at K = 3 and 4 end with every goal covered; imitation_claims_small serves no other K."""
import numpy as np
import pytest

from lgpf_policy import evaluate
from lgpf_policy.checkpoint import default_checkpoint, load_actor
from lgpf_policy.controllers import PolicyController
from lgpf_sim.world.config import deployed_world
from lgpf_sim.world.controllers import run_episode

SHAPES = ["a square", "a triangle", "the letter L"]
SEED = 29


def completions(robots: int, episodes: int, shapes) -> list[float]:
    cfg = deployed_world(robots).replace(episode_steps=600)    # 60 s, as lgpf-eval's shape episodes
    actor = load_actor(default_checkpoint(robots, observation=cfg.observation), cfg)
    ctrl = PolicyController(actor, cfg)
    out = []
    for _, starts, goals in evaluate.episode_sets(robots, episodes, cfg, shapes, SEED):
        traj = run_episode(ctrl, starts, goals, cfg)
        out.append(evaluate.score_episode(traj, goals, cfg.radius)["completion"])
    return out


@pytest.mark.parametrize("robots", [3, 4])
def test_small_swarm_forms_shapes(robots):
    got = completions(robots, 6, SHAPES)
    assert got == [1.0] * len(got), f"K = {robots} shape episodes ended at completion {np.round(got, 3).tolist()}"


@pytest.mark.parametrize("robots", [3, 4])
def test_small_swarm_forms_random_goals(robots):
    got = completions(robots, 4, [])
    assert got == [1.0] * len(got), f"K = {robots} random-goal episodes ended at completion {np.round(got, 3).tolist()}"


def test_the_small_swarm_actor_serves_only_its_range():
    assert [default_checkpoint(k) for k in (2, 3, 4, 5)] == ["imitation_claims_small"] * 4
    assert "imitation_claims_small" not in [default_checkpoint(k) for k in (1, 6, 7, 10, 20, 30, 51, 1000)]
