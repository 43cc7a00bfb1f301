"""Regression guard on the shipped actors: the K = 10 PIC checkpoint (the paper's reproduction) and the default
actors, imitation_claims (sensed/4) and imitation_assigned (sensed/5), still form random goal sets; the nodes'
default for each K is a shipped actor reading the observation the nodes compute for that K."""
import numpy as np

from lgpf_policy import evaluate
from lgpf_policy.checkpoint import load_actor
from lgpf_policy.controllers import PolicyController
from lgpf_sim.world.config import WorldConfig, shipped_sensing_radius
from lgpf_sim.world.controllers import run_episode


def test_shipped_pic_k10_keeps_completion():
    cfg = WorldConfig()
    actor = load_actor("pic_k10", cfg)
    assert actor.spec["trained_robots"] == [10]
    ctrl = PolicyController(actor)
    completion = []
    for _, starts, goals in evaluate.episode_sets(10, 20, cfg, [], seed=2024):
        traj = run_episode(ctrl, starts, goals, cfg)
        completion.append(evaluate.score_episode(traj, goals, cfg.radius)["completion"])
    assert np.mean(completion) >= 0.9, f"pic_k10 completion fell to {np.mean(completion):.3f}"


def check_sensed_actor(observation: str, expected_name: str, spec: str):
    from lgpf_policy.checkpoint import default_checkpoint
    for robots in (10, 40):
        cfg = WorldConfig(observation=observation,
                          sensing_radius=shipped_sensing_radius(observation)).for_robots(robots, 30)
        name = default_checkpoint(robots, observation=cfg.observation)
        assert name == expected_name
        actor = load_actor(name, cfg)
        assert actor.observation == spec and actor.action == "deterministic"
        ctrl = PolicyController(actor, cfg)
        completion = []
        for _, starts, goals in evaluate.episode_sets(robots, 6, cfg, [], seed=2024):
            traj = run_episode(ctrl, starts, goals, cfg)
            completion.append(evaluate.score_episode(traj, goals, cfg.radius)["completion"])
        assert np.mean(completion) >= 0.85, f"{name} completion at K = {robots}: {np.mean(completion):.3f}"


def test_shipped_imitation_claims_serves_any_k_deterministically():
    check_sensed_actor("sensed_claims", "imitation_claims", "sensed/4")


def test_shipped_imitation_assigned_serves_any_k_deterministically():
    check_sensed_actor("sensed_assigned", "imitation_assigned", "sensed/5")


def test_the_nodes_default_world_gets_the_shipped_actor_for_each_k():
    from lgpf_policy.checkpoint import default_checkpoint, load_training_info
    from lgpf_sim.world.config import deployed_world
    from lgpf_sim.world.observation_kinds import kind_of
    chosen = {}
    for robots in range(1, 1001):
        world = deployed_world(robots)
        name = default_checkpoint(robots)
        assert default_checkpoint(robots, observation=world.observation) == name
        assert kind_of(load_training_info(name)["spec"]["observation"]).name == world.observation, robots
        chosen.setdefault(name, []).append(robots)
    assert chosen == {"imitation_assigned_small": list(range(1, 7)), "imitation_assigned": list(range(7, 101)),
                      "imitation_claims": list(range(101, 1001))}
