"""The numpy-loadable actor checkpoint: numpy == torch inference, spec checks, readable errors."""
import json
import numpy as np
import pytest
import torch

from lgpf_policy.checkpoint import (CheckpointError, CheckpointMismatch, default_checkpoint, load_actor, make_spec,
                                    save_actor)
from lgpf_policy.networks import Actor, actor_from_weights, actor_weights
from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.observation import observe


@pytest.fixture
def saved(tmp_path):
    torch.manual_seed(3)
    actor = Actor(24)
    for p in actor.parameters():
        torch.nn.init.normal_(p, std=0.3)
    spec = make_spec(WorldConfig(), 24, 128, [10], name="t")
    path = save_actor(tmp_path / "t", actor_weights(actor), spec, {"command": "test", "cpu_minutes": 0.0})
    return actor, path


def test_numpy_inference_equals_torch(saved):
    actor, path = saved
    np_actor = load_actor(path)
    rng = np.random.default_rng(0)
    pos = rng.uniform(-3, 3, (10, 2))
    obs = observe(pos, rng.normal(size=(10, 2)), rng.uniform(-3, 3, (10, 2)), 5).astype(np.float32)
    probs, _ = actor(torch.as_tensor(obs))
    probs = probs.detach().numpy()
    np.testing.assert_allclose(np_actor.probabilities(obs), probs, rtol=1e-5, atol=1e-6)
    u = np_actor.offset(obs)
    assert u.shape == (10, 2) and np.all(np.abs(u) <= 1)
    np.testing.assert_allclose(u, np.stack([probs[:, 1] - probs[:, 2], probs[:, 3] - probs[:, 4]], -1),
                               atol=1e-6)
    # and back into torch
    again = actor_from_weights(np_actor.weights())
    np.testing.assert_allclose(again(torch.as_tensor(obs))[0].detach().numpy(), probs, atol=1e-6)


def test_spec_and_sidecar(saved):
    _, path = saved
    actor = load_actor(path)
    for key in ("k_nearest", "radius", "half_width", "obs_dim", "normalisation", "trained_robots"):
        assert key in actor.spec
    assert actor.spec["obs_dim"] == 24 and actor.spec["trained_robots"] == [10]
    side = json.loads(path.with_suffix(".json").read_text())
    assert side["spec"] == actor.spec and side["training"]["command"] == "test"
    load_actor(path.with_suffix(""))  # the path without .npz works too


def test_mismatch_is_reported(saved):
    _, path = saved
    actor = load_actor(path, WorldConfig())   # matching config: no error
    with pytest.raises(CheckpointMismatch, match="k_nearest is 4"):
        actor.check_compatible(WorldConfig(k_nearest=4))
    with pytest.raises(CheckpointMismatch, match="radius"):
        load_actor(path, WorldConfig(radius=0.1))
    with pytest.raises(CheckpointMismatch, match="half_width"):
        actor.check_compatible({"half_width": 5.0})
    with pytest.raises(CheckpointMismatch, match="20 values"):
        actor.offset(np.zeros((3, 20)))


def test_missing_and_corrupt_files(tmp_path):
    with pytest.raises(CheckpointError, match="no actor checkpoint"):
        load_actor(tmp_path / "nope.npz")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(CheckpointError, match="cannot read"):
        load_actor(bad)
    np.savez(tmp_path / "nospec.npz", x=np.zeros(3))
    with pytest.raises(CheckpointError, match="no 'spec'"):
        load_actor(tmp_path / "nospec.npz")


def test_sampled_offsets_follow_the_training_distribution(saved):
    _, path = saved
    actor = load_actor(path)
    obs = np.random.default_rng(1).normal(size=(3, 24)).astype(np.float32)
    a = actor.offset(obs, np.random.default_rng(5))
    np.testing.assert_array_equal(a, actor.offset(obs, np.random.default_rng(5)))   # seeded: reproducible
    assert not np.allclose(a, actor.offset(obs))                                    # not the deterministic one
    # averaged over many samples, the argmax of the sampled action follows softmax(logits)
    many = actor.probabilities(np.repeat(obs[:1], 4000, 0), np.random.default_rng(0))
    freq = np.bincount(many.argmax(-1), minlength=5) / 4000
    np.testing.assert_allclose(freq, actor.probabilities(obs[:1])[0], atol=0.03)


def test_a_sensed_actor_declares_its_observation_and_is_checked_against_the_world(tmp_path):
    from lgpf_sim.world.sensed_observation import sensed_obs_dim
    world = WorldConfig(observation="sensed", sensing_radius=1.2)
    d = sensed_obs_dim(world.k_nearest)
    spec = make_spec(world, d, 16, [10, 50], name="s")
    path = save_actor(tmp_path / "s", actor_weights(Actor(d, 16)), spec)
    actor = load_actor(path, world)
    assert actor.spec["format"] == "lgpf-actor/2"
    assert actor.observation == "sensed/1" and actor.spec["sensing_radius"] == 1.2
    # positions are scaled by the half-width: any arena is fine, the observation kind and radius are not
    actor.check_compatible(world.replace(half_width=5.0))
    with pytest.raises(CheckpointMismatch, match="reads sensed/1"):
        actor.check_compatible(WorldConfig())
    with pytest.raises(CheckpointMismatch, match="sensing_radius"):
        actor.check_compatible(world.replace(sensing_radius=2.0))
    with pytest.raises(CheckpointMismatch, match=f"trained on {d} \\(sensed/1"):
        actor.offset(np.zeros((2, 24)))


def test_a_sensed_2_actor_is_told_apart_from_a_sensed_1_world(tmp_path):
    from lgpf_sim.world.sensed_observation import sensed_obs_dim
    world = WorldConfig(observation="sensed_velocities", sensing_radius=2.5)
    d = sensed_obs_dim(world.k_nearest, velocities=True)
    path = save_actor(tmp_path / "v", actor_weights(Actor(d, 16)), make_spec(world, d, 16, [10], name="v"))
    actor = load_actor(path, world)
    assert actor.observation == "sensed/2" and actor.obs_dim == 47 and "velocity" in actor.spec["obs_layout"]
    with pytest.raises(CheckpointMismatch, match="the world computes the 'sensed' observation but the actor reads sensed/2"):
        actor.check_compatible(world.replace(observation="sensed"))
    assert default_checkpoint(10, "pic", "paper") == default_checkpoint(10, "pic", "paper/1") == "pic_k10"
    with pytest.raises(ValueError, match="unknown observation 'sensed/9'"):
        default_checkpoint(10, "pic", "sensed/9")


def test_format_1_files_are_paper_actors(saved, tmp_path):
    _, path = saved
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    spec = json.loads(str(arrays.pop("spec")))
    spec.pop("observation")
    spec["format"] = "lgpf-actor/1"
    old = tmp_path / "old.npz"
    np.savez(old, spec=np.array(json.dumps(spec)), **arrays)
    actor = load_actor(old, WorldConfig())
    assert actor.observation == "paper/1"
    with pytest.raises(CheckpointMismatch, match="'sensed' observation"):
        actor.check_compatible(WorldConfig(observation="sensed"))
    spec["format"] = "lgpf-actor/9"
    np.savez(old, spec=np.array(json.dumps(spec)), **arrays)
    with pytest.raises(CheckpointError, match="lgpf-actor/9"):
        load_actor(old)


def test_an_actor_declares_how_it_acts_and_lgpf_eval_follows_it_by_default(tmp_path):
    from lgpf_policy.evaluate import make_controller
    world = WorldConfig()
    path = save_actor(tmp_path / "fitted", actor_weights(Actor(24, 16)),
                      make_spec(world, 24, 16, [10], name="fitted", action="deterministic"))
    assert load_actor(path).action == "deterministic"
    assert load_actor("pic_k10").action == "sampled"          # MADDPG-trained (and actors that do not say)
    overrides = {"pic": str(path)}
    assert make_controller("pic", 10, world, overrides, False).name == "pic(deterministic)"
    assert make_controller("pic", 10, world, overrides, False, action="sampled").name == "pic"
    assert make_controller("pic", 10, world, {}, False).name == "pic"
    with pytest.raises(ValueError, match="action must be one of"):
        make_spec(world, 24, 16, [10], action="greedy")


def test_a_sigmoid_actor_reaches_the_corners_of_the_offset_square_in_numpy_as_in_torch(tmp_path):
    torch.manual_seed(4)
    actor = Actor(24, output="sigmoid")
    for p in actor.parameters():
        torch.nn.init.normal_(p, std=0.3)
    with torch.no_grad():   # right and up strongly on, left and down off, whatever the observation
        actor.l2.weight.mul_(0.01)
        actor.l2.bias.copy_(torch.tensor([0.0, 20.0, -20.0, 20.0, -20.0]))
    path = save_actor(tmp_path / "s", actor_weights(actor), make_spec(WorldConfig(), 24, 128, [10], output="sigmoid"))
    np_actor = load_actor(path)
    assert np_actor.output == "sigmoid" and np_actor.spec["output"].endswith("sigmoid(logits)")
    obs = np.random.default_rng(0).normal(size=(6, 24)).astype(np.float32)
    values, _ = actor(torch.as_tensor(obs))
    np.testing.assert_allclose(np_actor.probabilities(obs), values.detach().numpy(), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(np_actor.offset(obs), 1.0, atol=1e-6)      # u = (1, 1): the square's corner
    again = actor_from_weights(np_actor.weights(), np_actor.output)
    np.testing.assert_allclose(again(torch.as_tensor(obs))[0].detach().numpy(), values.detach().numpy(), atol=1e-6)
    # the same logits through the paper's softmax stay inside the diamond |u_x| + |u_y| <= 1
    soft = load_actor(save_actor(tmp_path / "t", actor_weights(actor), make_spec(WorldConfig(), 24, 128, [10])))
    assert soft.output == "softmax" and np.all(np.abs(soft.offset(obs)).sum(-1) <= 1 + 1e-6)
    # sampled: seeded and reproducible, each value in [0, 1] on its own
    a = np_actor.probabilities(obs, np.random.default_rng(3))
    np.testing.assert_array_equal(a, np_actor.probabilities(obs, np.random.default_rng(3)))
    assert np.all((a >= 0) & (a <= 1))


def test_an_unknown_actor_output_is_refused_readably(tmp_path):
    with pytest.raises(ValueError, match="actor output must be one of"):
        Actor(24, output="tanh")
    with pytest.raises(ValueError, match="output must be one of"):
        make_spec(WorldConfig(), 24, 128, [10], output="tanh")
    spec = make_spec(WorldConfig(), 24, 128, [10])
    spec["action_output"] = "tanh"
    with pytest.raises(CheckpointError, match="action_output 'tanh'"):
        save_actor(tmp_path / "x", actor_weights(Actor(24)), spec)
