"""Small swarms form with the shipped default actor alone (issue 29's small-K defect: the actors fitted at K = 10 ... 50
only, imitation_claims and imitation_assigned, leave robots standing off their goals at K = 1 to 6).

Each observation's family has a small-swarm fine-tune that serves those K (its spec's serves_robots): the default,
sensed/5, has imitation_assigned_small (K = 1-6, config/train/imitation_assigned_small_wide.yaml); sensed/4 has
imitation_claims_small (K = 2-5, config/train/imitation_claims_small_k.yaml). Offline (lgpf_sim's episode runner, the
world the nodes run: deployed_world), no shield, no assist: fixed-seed episodes of built-in shapes at K = 3 and 4 and
of random Poisson-disc goals at K = 1, 3 and 4 end with every goal covered, with either observation named."""
import numpy as np
import pytest

from lgpf_policy import evaluate
from lgpf_policy.checkpoint import default_checkpoint, load_actor
from lgpf_policy.controllers import PolicyController
from lgpf_sim.world.config import deployed_world, shipped_sensing_radius
from lgpf_sim.world.controllers import run_episode

SHAPES = ["a square", "a triangle", "the letter L"]
SEED = 29


def completions(robots: int, episodes: int, shapes, observation: str | None = None) -> list[float]:
    cfg = deployed_world(robots).replace(episode_steps=600)    # 60 s, as lgpf-eval's shape episodes
    if observation:
        cfg = cfg.replace(observation=observation, sensing_radius=shipped_sensing_radius(observation))
    actor = load_actor(default_checkpoint(robots, observation=cfg.observation), cfg)
    ctrl = PolicyController(actor, cfg)
    out = []
    for _, starts, goals in evaluate.episode_sets(robots, episodes, cfg, shapes, SEED):
        traj = run_episode(ctrl, starts, goals, cfg)
        out.append(evaluate.score_episode(traj, goals, cfg.radius)["completion"])
    return out


@pytest.mark.parametrize("observation", [None, "sensed_claims"])
@pytest.mark.parametrize("robots", [3, 4])
def test_small_swarm_forms_shapes(robots, observation):
    got = completions(robots, 6, SHAPES, observation)
    assert got == [1.0] * len(got), f"K = {robots} shape episodes ended at completion {np.round(got, 3).tolist()}"


@pytest.mark.parametrize("robots,observation", [(1, None), (3, None), (4, None), (3, "sensed_claims"),
                                                (4, "sensed_claims")])
def test_small_swarm_forms_random_goals(robots, observation):
    got = completions(robots, 4, [], observation)
    assert got == [1.0] * len(got), f"K = {robots} random-goal episodes ended at completion {np.round(got, 3).tolist()}"


def test_the_small_swarm_actors_serve_only_their_range():
    assert [default_checkpoint(k) for k in range(1, 8)] == ["imitation_assigned_small"] * 6 + ["imitation_assigned"]
    claims = [default_checkpoint(k, observation="sensed_claims") for k in (1, 2, 5, 6, 30, 1000)]
    assert claims == ["imitation_claims"] + ["imitation_claims_small"] * 2 + ["imitation_claims"] * 3
