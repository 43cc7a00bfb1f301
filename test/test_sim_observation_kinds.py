"""The observation-kind table (lgpf_sim.world.observation_kinds.KINDS) is what the world computes, what the
config accepts, what an actor's spec records and what picks the default actor."""
import numpy as np
import pytest

from lgpf_policy.checkpoint import (UNLABELLED_OBSERVATION, CheckpointError, NumpyActor, default_checkpoint,
                                    load_training_info, make_spec)
from lgpf_sim.world.config import OBSERVATIONS, SENSED_OBSERVATIONS, WorldConfig, observation_kind
from lgpf_sim.world.observation import WorldObserver, observation_spec, observe_world, senses_velocities, world_obs_dim
from lgpf_sim.world.observation_kinds import KINDS, SPECS, kind_of
from lgpf_sim.world.sampling import poisson_disc


def state(k, seed=0):
    rng = np.random.default_rng(seed)
    goals = poisson_disc(k, 0.675, 3.0, rng)
    pos = goals + rng.normal(0, 0.3, (k, 2))
    return pos, rng.normal(0, 0.3, (k, 2)), goals


@pytest.mark.parametrize("name", list(KINDS))
@pytest.mark.parametrize("k", [1, 3, 5])
def test_each_kind_computes_observations_of_its_dimension_in_its_slots(name, k):
    kind = KINDS[name]
    cfg = WorldConfig(observation=name, k_nearest=k, sensing_radius=4.0)
    obs = observe_world(*state(8), cfg)
    slots = kind.slots(k)
    assert obs.shape == (8, kind.dim(k)) == (8, world_obs_dim(cfg))
    # the slots tile the observation in order, without gaps
    assert [s.start for s in slots.values()] == [0] + [s.stop for s in slots.values()][:-1]
    assert list(slots.values())[-1].stop == kind.dim(k)
    pos, vel, _ = state(8)
    np.testing.assert_allclose(obs[:, slots["vel"]], vel)
    np.testing.assert_allclose(obs[:, slots["pos"]], pos / (cfg.half_width if kind.sensed else 1.0))
    assert ("robot_vel" in slots) == kind.velocities == senses_velocities(cfg)
    assert WorldObserver(cfg).remembers == kind.remembers
    assert observation_spec(cfg) == kind.spec


def test_names_specs_and_flags_are_one_table():
    assert OBSERVATIONS == tuple(KINDS) and SPECS == tuple(k.spec for k in KINDS.values())
    assert len(set(SPECS)) == len(SPECS)
    assert SENSED_OBSERVATIONS == tuple(n for n, k in KINDS.items() if k.sensed)
    for name, kind in KINDS.items():
        assert kind_of(name) is kind_of(kind.spec) is kind and observation_kind(kind.spec) == name
        assert not (kind.velocities or kind.remembers or kind.claims) or kind.sensed
        assert not kind.claims or kind.remembers
    with pytest.raises(ValueError, match="unknown observation 'sensed/9'; known: paper, sensed"):
        kind_of("sensed/9")
    with pytest.raises(ValueError, match="WorldConfig.observation must be one of paper, sensed"):
        WorldConfig(observation="sensed/4")     # the config takes names, the specs are the actors'


@pytest.mark.parametrize("name", list(KINDS))
def test_an_actor_spec_records_its_kind_and_loads_only_with_known_specs(name):
    cfg = WorldConfig(observation=name, sensing_radius=2.5)
    d, h = world_obs_dim(cfg), 4
    spec = make_spec(cfg, obs_dim=d, hidden=h, trained_robots=[10])
    assert spec["observation"] == KINDS[name].spec and spec["obs_layout"] == KINDS[name].layout
    assert ("sensing_radius" in spec) == KINDS[name].sensed
    weights = {"l0.weight": np.zeros((h, d)), "l0.bias": np.zeros(h), "l1.weight": np.zeros((h, h)),
               "l1.bias": np.zeros(h), "l2.weight": np.zeros((5, h)), "l2.bias": np.zeros(5)}
    actor = NumpyActor(weights, spec)
    actor.check_compatible(cfg)
    with pytest.raises(CheckpointError, match="is not one this code computes"):
        NumpyActor(weights, dict(spec, observation="sensed/9"))


def test_the_default_actor_of_a_kind_is_a_shipped_actor_of_its_family_reading_it():
    for name, kind in KINDS.items():
        try:
            chosen = default_checkpoint(10, observation=name)
        except CheckpointError:       # no shipped actor reads this kind (the ones trained on it were not shipped)
            continue
        assert chosen.startswith(kind.default_actor + "_")
        assert load_training_info(chosen)["spec"].get("observation", UNLABELLED_OBSERVATION) == kind.spec
    assert default_checkpoint(10, observation="paper") == "pic_k10"
    assert default_checkpoint(10, observation="sensed_claims") == "imitation_claims"
