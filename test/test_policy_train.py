"""The trainer end to end on a tiny budget: a few hundred updates, a loadable checkpoint, resume."""
import csv
import dataclasses
import json
import shlex

import numpy as np
import pytest
import torch
import yaml

from lgpf_policy.checkpoint import load_actor, load_training_info
from lgpf_policy.networks import Actor
from lgpf_policy.train import load_args, main, train, training_reward

TINY = dict(robots=4, num_envs=8, hidden=32, batch_size=64, buffer_size=5000, learning_starts=400,
            transitions_per_update=4, eval_every_updates=100, save_every_updates=100, eval_episodes=4,
            shape_fraction=0.5, shapes=["circle", "square", "the letter L"], tensorboard=False)


def rows(run_dir):
    with open(run_dir / "log.csv") as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize("critic", ["pic", "maddpg"])
def test_tiny_training_writes_a_loadable_checkpoint(tmp_path, critic):
    args = load_args(None, dict(TINY, exp_name=f"tiny_{critic}", runs_dir=str(tmp_path), critic=critic,
                                total_env_steps=400 + 300 * 4, coverage_bonus=1.0))
    run_dir = train(args, progress=False)
    state = torch.load(run_dir / "state.pt", weights_only=False)
    assert state["updates"] == 300
    log = rows(run_dir)
    assert [int(r["updates"]) for r in log] == [100, 200, 300]
    assert all(np.isfinite(float(r["losses/critic_loss"])) for r in log)
    assert log[-1]["eval/completion"] != ""
    actor = load_actor(run_dir / "best.npz")
    assert actor.spec["trained_robots"] == [4] and actor.obs_dim == 24
    command = shlex.split(load_training_info(run_dir / "best.npz")["training"]["command"])   # its options, as --set
    assert command[:2] == ["lgpf-train", "--set"] and "coverage_bonus=1.0" in command
    assert (f"critic={critic}" in command) == (critic != "pic")                        # pic is the default
    # the saved actor is the trained one (numpy inference == torch inference on the final weights)
    latest = load_actor(run_dir / "latest.npz")
    torch_actor = Actor(24, 32)
    torch_actor.load_state_dict(state["actor"])
    obs = np.random.default_rng(0).normal(size=(4, 24)).astype(np.float32)
    np.testing.assert_allclose(latest.probabilities(obs), torch_actor(torch.as_tensor(obs))[0].detach().numpy(),
                               atol=1e-6)
    assert (run_dir / "curve.png").stat().st_size > 0


def test_resume_continues_where_it_stopped(tmp_path):
    base = dict(TINY, exp_name="resume", runs_dir=str(tmp_path), shape_fraction=0.0)
    run_dir = train(load_args(None, dict(base, total_env_steps=400 + 200 * 4)), progress=False)
    first = torch.load(run_dir / "state.pt", weights_only=False)
    assert first["updates"] == 200 and first["env_steps"] == 400 + 200 * 4
    assert load_training_info(run_dir / "latest.npz")["training"]["updates"] == 200
    # a second invocation with a larger budget picks up the counters, weights and CSV (the replay
    # buffer is refilled first: learning_starts more steps, then 100 more updates)
    budget = 400 + 200 * 4 + 400 + 100 * 4
    run_dir = train(load_args(None, dict(base, total_env_steps=budget)), progress=False)
    second = torch.load(run_dir / "state.pt", weights_only=False)
    assert second["updates"] == 300 and second["env_steps"] == budget
    assert second["cpu_minutes"] > first["cpu_minutes"]
    log = rows(run_dir)
    assert [int(r["updates"]) for r in log] == [100, 200, 300]
    assert [int(r["env_steps"]) for r in log] == [400 + 100 * 4, 400 + 200 * 4, budget]
    assert all(np.isfinite(float(r[c])) for r in log for c in ("losses/critic_loss", "losses/actor_loss",
                                                                "eval/completion", "eval/score"))
    latest = load_actor(run_dir / "latest.npz")
    assert latest.spec["trained_robots"] == [4]
    assert load_training_info(run_dir / "latest.npz")["training"]["updates"] == 300
    # resume=False in the same run folder starts over: fresh counters and weights, not the saved ones
    run_dir = train(load_args(None, dict(base, total_env_steps=400 + 100 * 4, resume=False)), progress=False)
    fresh = torch.load(run_dir / "state.pt", weights_only=False)
    assert fresh["updates"] == 100 and fresh["env_steps"] == 400 + 100 * 4
    assert fresh["cpu_minutes"] < second["cpu_minutes"]
    assert not torch.equal(fresh["actor"]["l0.weight"], second["actor"]["l0.weight"])
    assert load_training_info(run_dir / "latest.npz")["training"]["updates"] == 100
    # ... and the same as a run that never had a predecessor (same seed, same updates)
    other = train(load_args(None, dict(base, exp_name="fresh", total_env_steps=400 + 100 * 4)), progress=False)
    alone = torch.load(other / "state.pt", weights_only=False)
    for key, value in alone["actor"].items():
        torch.testing.assert_close(fresh["actor"][key], value)


def test_cli_rejects_unknown_options(tmp_path):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text("robots: 4\nbatchsize: 10\n")
    with pytest.raises(ValueError, match="batchsize"):
        main(["--config", str(cfg)])
    cfg.write_text(f"robots: 4\nruns_dir: {tmp_path / 'runs'}\nworld:\n  max_steps: 10\n")
    with pytest.raises(ValueError, match=r"unknown world option\(s\) \['max_steps'\]"):
        main(["--config", str(cfg)])
    assert not (tmp_path / "runs").exists()


def test_fine_tune_at_more_robots_starts_from_the_given_run(tmp_path):
    base = dict(TINY, runs_dir=str(tmp_path), shape_fraction=0.0)
    src = train(load_args(None, dict(base, exp_name="k4", total_env_steps=400 + 100 * 4)), progress=False)
    ft = dict(base, exp_name="k6", robots=6, total_env_steps=400, init_state=str(src / "state.pt"),
              init_actor=str(src / "best.npz"))
    run_dir = train(load_args(None, ft), progress=False)   # no update yet: only the initial weights
    start = torch.load(run_dir / "state.pt", weights_only=False)
    best = load_actor(src / "best.npz")
    np.testing.assert_array_equal(start["actor"]["l0.weight"].numpy(), best.weights()["l0.weight"])
    source_critic = torch.load(src / "state.pt", weights_only=False)["critic"]
    for k, v in source_critic.items():
        assert torch.equal(start["critic"][k], v)
    assert load_actor(run_dir / "latest.npz").spec["trained_robots"] == [6]


def test_fine_tune_from_an_actor_alone_counts_its_training_time(tmp_path):
    # a shipped checkpoint has no critic: init_actor alone, and its CPU-minutes are inherited
    base = dict(TINY, runs_dir=str(tmp_path), shape_fraction=0.0)
    src = train(load_args(None, dict(base, exp_name="k4", total_env_steps=400 + 100 * 4)), progress=False)
    source = json.loads((src / "latest.json").read_text())["training"]
    run_dir = train(load_args(None, dict(base, exp_name="from_actor", robots=6, total_env_steps=400,
                                         init_actor=str(src / "latest.npz"))), progress=False)
    start = torch.load(run_dir / "state.pt", weights_only=False)
    np.testing.assert_array_equal(start["actor"]["l0.weight"].numpy(),
                                  load_actor(src / "latest.npz").weights()["l0.weight"])
    inherited = json.loads((run_dir / "latest.json").read_text())["training"]["cpu_minutes_inherited"]
    assert source["cpu_minutes"] > 0
    assert inherited == round(source["cpu_minutes"] + source.get("cpu_minutes_inherited", 0.0), 2)


def test_one_actor_trains_across_robot_counts_on_the_sensed_observation(tmp_path):
    args = load_args(None, dict(TINY, exp_name="multi", runs_dir=str(tmp_path), robot_counts=[3, 5],
                                density_robots=3, reward_per_robot=True, world={"observation": "sensed"},
                                total_env_steps=400 + 200 * 4))
    run_dir = train(args, progress=False)
    log = rows(run_dir)
    assert [int(r["updates"]) for r in log] == [100, 200]
    # evaluated at each K, and the mean of them
    for K in (3, 5):
        assert log[-1][f"eval/completion_k{K}"] != ""
    per_k = [float(log[-1][f"eval/completion_k{K}"]) for K in (3, 5)]
    assert float(log[-1]["eval/completion"]) == pytest.approx(np.mean(per_k))
    actor = load_actor(run_dir / "latest.npz")
    assert actor.spec["trained_robots"] == [3, 5]
    assert actor.observation == "sensed/1" and actor.obs_dim == 7 + 6 * 5


def test_the_arena_grows_with_k_beyond_the_density_count():
    from lgpf_sim.world.config import WorldConfig
    cfg = WorldConfig()
    assert cfg.for_robots(30, 30) is cfg and cfg.for_robots(10, 30) is cfg
    assert cfg.for_robots(120, 30).half_width == pytest.approx(6.0)


def test_the_formation_bonus_pays_per_goal_only_on_the_steps_where_every_goal_is_covered():
    args = load_args(None, dict(coverage_bonus=1.0, formation_bonus=3.0, reward_per_robot=True, reward_scale=0.5))
    reward = torch.tensor([-10.0, -10.0, -10.0])
    completion = torch.tensor([0.5, 0.9, 1.0])
    r = training_reward(args, reward, completion, 10)
    # (paper + coverage * completion * K + formation * K if formed) / K * scale
    assert torch.allclose(r, torch.tensor([(-10 + 5) / 10 * 0.5, (-10 + 9) / 10 * 0.5, (-10 + 10 + 30) / 10 * 0.5]))
    paper = training_reward(load_args(None, dict(reward_scale=1.0)), reward, completion, 10)
    assert torch.equal(paper, reward)


def test_a_checkpoint_names_the_command_that_trains_it_with_its_overrides(tmp_path):
    from lgpf_policy.run_book import training_command
    config = tmp_path / "c.yaml"
    config.write_text("exp_name: c\nactor_lr: 0.001\nimitation: {teacher: free_goal_orca, steps: 100}\n")
    args = load_args(str(config), {"actor_lr": 1e-5, "world": {"alpha": 5.0, "radius": 1e-6}, "imitation.steps": 50,
                                   "exp_name": "c2"})
    base = dataclasses.asdict(load_args(str(config)))
    command = training_command({**dataclasses.asdict(args), "retired_option": 1}, str(config), base)
    words = shlex.split(command)
    assert words[:4] == ["lgpf-train", "--config", str(config), "--set"]
    assert sorted(words[4:]) == ["actor_lr=1.0e-05", "exp_name=c2", "imitation.steps=50",
                                 "world={alpha: 5.0, radius: 1.0e-06}"]
    overrides = {k: yaml.safe_load(v) for k, v in (w.split("=", 1) for w in words[4:])}   # as lgpf-train reads them
    assert load_args(str(config), overrides) == args
    assert training_command(base, str(config), base) == f"lgpf-train --config {config}"


def test_training_across_robot_counts_needs_the_pic_critic(tmp_path):
    args = load_args(None, dict(TINY, runs_dir=str(tmp_path), robot_counts=[3, 5], critic="maddpg"))
    with pytest.raises(ValueError, match="PIC critic"):
        train(args, progress=False)


def test_the_imitation_warm_start_fits_the_teacher_then_the_critic_then_the_anchored_actor(tmp_path):
    args = load_args(None, dict(TINY, exp_name="imitated", runs_dir=str(tmp_path), robot_counts=[3, 5],
                                density_robots=3, reward_per_robot=True,
                                world={"observation": "sensed", "sensing_radius": 2.5},
                                imitation=dict(teacher="free_goal_orca", iterations=2, episodes=4, steps=40, epochs=20),
                                actor_delay_updates=100,
                                anchor_weight=1.0, total_env_steps=400 + 200 * 4))
    run_dir = train(args, progress=False)
    imitated, latest = load_actor(run_dir / "imitated.npz"), load_actor(run_dir / "latest.npz")
    assert imitated.action == "deterministic" and imitated.observation == "sensed/1"
    history = json.load(open(run_dir / "imitated.json"))["training"]["imitation"]
    assert history["teacher"] == "free_goal_orca" and [h["beta"] for h in history["iterations"]] == [1.0, 0.4]
    assert (run_dir / "imitation.csv").read_text().count("\n") == 3 and (run_dir / "imitation.png").is_file()
    # the actor fits the teacher: on states it never saw its offsets point where the teacher's do
    from lgpf_policy.imitation import make_teacher
    from lgpf_sim.world.config import WorldConfig
    from lgpf_sim.world.observation import observe_world
    world = WorldConfig(observation="sensed", sensing_radius=2.5)
    rng = np.random.default_rng(7)
    cosines = []
    for _ in range(20):
        pos, goals = rng.uniform(-2.5, 2.5, (3, 2)), rng.uniform(-2.5, 2.5, (3, 2))
        teacher = make_teacher("free_goal_orca", world)
        teacher.reset(pos, goals)
        want = teacher.act(pos, np.zeros_like(pos), goals, None)
        got = imitated.offset(observe_world(pos, np.zeros_like(pos), goals, world).astype(np.float32))
        cosines += list(np.sum(want * got, -1) / (np.linalg.norm(want, axis=-1) * np.linalg.norm(got, axis=-1)))
    assert np.mean(cosines) > 0.7, np.mean(cosines)     # 0.89 here; an untrained actor: -0.03
    # the first 100 updates were the critic's only; then the actor moved, anchored to the imitated one
    log = rows(run_dir)
    assert [int(r["updates"]) for r in log] == [100, 200]
    assert float(log[0]["losses/actor_loss"]) == 0.0 and log[0]["losses/anchor_drift"] == ""
    assert 0.0 < float(log[1]["losses/anchor_drift"]) < 0.5
    obs = rng.normal(size=(5, imitated.obs_dim)).astype(np.float32)
    assert not np.allclose(latest.offset(obs), imitated.offset(obs), atol=1e-6)
    assert json.load(open(run_dir / "best.json"))["training"]["eval"]["completion"] >= 0.0


def anchored_update_drift(close_anchor_weight: float) -> tuple[float, float]:
    """Mean squared offset drift from a frozen anchor after 150 anchored actor updates, on the robot-steps with a
    sensed robot within 4 R and on those sensing none."""
    import copy

    from lgpf_policy.imitation import expected_offset
    from lgpf_policy.train import Learner, update, world_config
    from lgpf_sim.world.observation import world_obs_dim
    from lgpf_sim.world.sensed_observation import sensed_layout
    args = load_args(None, dict(TINY, world={"observation": "sensed_assigned", "sensing_radius": 4.0},
                                actor_lr=1e-2, anchor_weight=1e-3, close_anchor_weight=close_anchor_weight))
    cfg = world_config(args)
    D, K, k = world_obs_dim(cfg), 4, cfg.k_nearest
    torch.manual_seed(0)
    nets = Learner.create(args, cfg, D, K, torch.device("cpu"))
    anchor = copy.deepcopy(nets.actor).requires_grad_(False)
    gen = torch.Generator().manual_seed(0)
    z = torch.randn(64, K, D, generator=gen) * 0.5
    slots = sensed_layout(k)
    z[..., slots["present"]] = 0.0                       # robot-steps sensing no robot: far from all
    near = torch.rand(64, K, generator=gen) < 0.5
    first = slots["robot_rel"].start
    z[..., first:first + 2][near] = torch.tensor([0.2, 0.1])   # one sensed robot 0.22 away (< 4 R = 0.6)
    z[..., slots["present"].start][near] = 1.0
    batch = (z, torch.softmax(torch.randn(64, K, 5, generator=gen), -1), torch.randn(64, generator=gen), z.flip(0))
    for _ in range(150):
        update(args, nets, batch, anchor, True, torch.device("cpu"), cfg)
    with torch.no_grad():
        drift = ((expected_offset(nets.actor, z) - expected_offset(anchor, z)) ** 2).sum(-1)
    return drift[near].mean().item(), drift[~near].mean().item()


def test_the_close_anchor_weight_keeps_the_actor_at_its_anchor_where_another_robot_is_close():
    close, far = anchored_update_drift(close_anchor_weight=1e4)
    assert far > 1e-2 and close < 0.02 * far, (close, far)      # the far robot-steps follow the critic
    # without it (anchor_weight everywhere) both move alike: the contrast above is the option's
    close_off, far_off = anchored_update_drift(close_anchor_weight=0.0)
    assert close_off > 0.2 * far_off and close_off > 50 * close, (close_off, far_off)


@pytest.mark.parametrize("overrides, message", [
    (dict(anchor_weight=0.0, close_anchor_weight=5.0), "needs anchor_weight > 0"),
    (dict(anchor_weight=0.5, close_anchor_weight=-1.0), "must be >= 0"),
    (dict(anchor_weight=0.5, close_anchor_weight=5.0, world={"observation": "paper"}), "sensed world.observation")])
def test_the_close_anchor_weight_needs_an_anchor_and_sensed_robots(tmp_path, overrides, message):
    args = load_args(None, dict(TINY, runs_dir=str(tmp_path), **overrides))
    with pytest.raises(ValueError, match=message):
        train(args, progress=False)
    assert not (tmp_path / args.exp_name).exists()


def test_running_a_finished_warm_start_again_resumes_after_it(tmp_path, capfd):
    base = dict(TINY, exp_name="again", runs_dir=str(tmp_path), robot_counts=[3],
                world={"observation": "sensed", "sensing_radius": 2.5},
                imitation=dict(teacher="free_goal_orca", iterations=1, episodes=2, steps=20, epochs=2))
    run_dir = train(load_args(None, dict(base, total_env_steps=0)), progress=False)   # imitation only
    assert "imitation 1/1" in capfd.readouterr().err
    imitated = (run_dir / "imitated.npz").read_bytes()
    # the same command with a MADDPG budget: the warm start is not run again, its history is kept
    run_dir = train(load_args(None, dict(base, total_env_steps=400 + 100 * 4)), progress=False)
    err = capfd.readouterr().err
    assert "resumed" in err and "imitation 1/1" not in err, err
    assert (run_dir / "imitated.npz").read_bytes() == imitated
    state = torch.load(run_dir / "state.pt", weights_only=False)
    assert state["updates"] == 100 and len(state["imitation"]) == 1
    assert len(json.load(open(run_dir / "latest.json"))["training"]["imitation"]["iterations"]) == 1


def test_an_unknown_imitation_teacher_is_refused(tmp_path):
    args = load_args(None, dict(TINY, runs_dir=str(tmp_path), imitation={"teacher": "oracle"}))
    with pytest.raises(ValueError, match="unknown imitation teacher 'oracle'"):
        train(args, progress=False)


def test_a_sigmoid_actor_is_imitated_trained_and_saved_as_one(tmp_path):
    args = load_args(None, dict(TINY, exp_name="sig", runs_dir=str(tmp_path), robot_counts=[3], actor_output="sigmoid",
                                world={"observation": "sensed", "sensing_radius": 2.5},
                                imitation=dict(teacher="free_goal_orca", margin=0.2, iterations=1, episodes=2, steps=20,
                                               epochs=2), anchor_weight=1.0,
                                total_env_steps=400 + 200))
    run_dir = train(args, progress=False)
    imitated, latest = load_actor(run_dir / "imitated.npz"), load_actor(run_dir / "latest.npz")
    assert imitated.output == latest.output == "sigmoid"
    assert json.load(open(run_dir / "latest.json"))["training"]["config"]["imitation"]["margin"] == 0.2
    obs = np.random.default_rng(0).normal(size=(50, latest.obs_dim)).astype(np.float32)
    assert np.all(np.isfinite(latest.offset(obs))) and not np.allclose(latest.offset(obs), imitated.offset(obs))
    # a softmax run cannot start from it
    softmax = load_args(None, dict(TINY, runs_dir=str(tmp_path), world={"observation": "sensed", "sensing_radius": 2.5},
                                   init_actor=str(run_dir / "latest.npz")))
    with pytest.raises(ValueError, match="sigmoid output but actor_output is 'softmax'"):
        train(softmax, progress=False)


def test_chained_imitation_episodes_start_on_the_shape_before():
    from lgpf_policy.imitation import chained
    rng = np.random.default_rng(0)
    sets = [(str(i), np.full((3, 2), -i, float), np.full((3, 2), float(i))) for i in range(4)]
    sets.append(("other size", np.zeros((2, 2)), np.ones((2, 2))))
    all_chained = chained(sets, 1.0, rng)
    for i in range(1, 4):   # each starts where the one before formed; the first on the last of its size
        np.testing.assert_array_equal(all_chained[i][1], sets[i - 1][2])
        np.testing.assert_array_equal(all_chained[i][2], sets[i][2])
    np.testing.assert_array_equal(all_chained[0][1], sets[0][1])        # the last set has another size
    np.testing.assert_array_equal(all_chained[4][1], sets[4][1])
    assert [c[3] for c in all_chained] == [False, True, True, True, False]
    none = chained(sets, 0.0, rng)
    assert all(np.array_equal(a[1], b[1]) for a, b in zip(none, sets)) and not any(c[3] for c in none)


@pytest.mark.parametrize("chain_start", ["goals", "end"])
def test_a_chained_imitation_episode_starts_on_the_goals_or_where_the_one_before_stopped(chain_start, monkeypatch):
    from lgpf_policy import imitation
    from lgpf_sim.world.config import WorldConfig
    from lgpf_sim.world.sensed_observation import sensed_obs_dim
    cfg = WorldConfig(observation="sensed", sensing_radius=2.5)
    shapes = [(name, np.array(g, dtype=float)) for name, g in
              zip("abc", ([[-1, 0], [1, 0], [0, 1], [0, -1]], [[-2, -2], [2, 2], [-2, 2], [2, -2]],
                          [[0, 0], [1.5, 0], [-1.5, 0], [0, 1.5]]))]
    seen, real = [], imitation.rollout

    def recording(actor, teacher, cfg, starts, goals, steps, beta, rng, assigned_slot=False):
        out = real(actor, teacher, cfg, starts, goals, steps, beta, rng)
        seen.append((np.array(starts), np.array(goals), out[2]))
        return out
    monkeypatch.setattr(imitation, "rollout", recording)
    settings = imitation.ImitationSettings("free_goal_orca", iterations=1, episodes=6, steps=20, epochs=1,
                                           close_weight=5.0, chain_fraction=1.0, chain_start=chain_start)
    imitation.imitate(Actor(sensed_obs_dim(cfg.k_nearest), 16), settings, {4: cfg}, {4: shapes}, seed=3,
                      log=lambda *_: None)
    assert len(seen) == 6
    for (_, before_goals, before_end), (starts, _, _) in zip(seen[3:-1], seen[4:]):   # the shape episodes
        np.testing.assert_allclose(starts, before_end if chain_start == "end" else before_goals)
        assert not np.allclose(before_end, before_goals)     # 20 steps do not form a shape: they differ


def test_episodes_at_gives_a_robot_count_its_own_number_of_dagger_episodes(monkeypatch):
    from lgpf_policy import imitation
    from lgpf_sim.world.config import WorldConfig
    from lgpf_sim.world.sensed_observation import sensed_obs_dim
    cfg = WorldConfig(observation="sensed", sensing_radius=2.5)
    seen, real = [], imitation.rollout

    def recording(actor, teacher, cfg, starts, goals, steps, beta, rng, assigned_slot=False):
        seen.append(len(starts))
        return real(actor, teacher, cfg, starts, goals, steps, beta, rng)
    monkeypatch.setattr(imitation, "rollout", recording)
    settings = imitation.ImitationSettings("free_goal_orca", iterations=1, episodes=4, steps=5, epochs=1,
                                           episodes_at={"6": 1})
    assert settings.episodes_at == {6: 1}
    imitation.imitate(Actor(sensed_obs_dim(cfg.k_nearest), 16), settings, {3: cfg, 6: cfg}, {}, seed=3,
                      log=lambda *_: None)
    assert seen == [3, 3, 6]     # no shapes: the random half of each count's episodes (4 - 2 and 1 - 0)
    with pytest.raises(ValueError, match="episodes_at must give each K at least 1 episode"):
        imitation.ImitationSettings("free_goal_orca", episodes_at={6: 0})


def test_imitation_robot_counts_add_dagger_worlds_grown_to_the_run_density():
    from lgpf_policy.imitation import ImitationSettings, dagger_worlds
    from lgpf_sim.world.config import WorldConfig
    cfg = WorldConfig()
    args = load_args(None, {"density_robots": 30, "imitation.robot_counts": [10, 120]})
    worlds = dagger_worlds(args, cfg, {10: cfg})
    assert list(worlds) == [10, 120] and worlds[10] is cfg
    assert worlds[120].half_width == pytest.approx(2 * cfg.half_width)
    with pytest.raises(ValueError, match="imitation robot_counts must be robot counts >= 1"):
        ImitationSettings("free_goal_orca", robot_counts=[0])


def test_imitation_chain_start_is_checked():
    with pytest.raises(ValueError, match="imitation chain_start must be 'goals' or 'end'"):
        load_args(None, {"imitation.chain_start": "middle"})
    with pytest.raises(ValueError, match="the imitation options are one block now: imitation: {chain_start: ...}"):
        load_args(None, {"imitation_chain_start": "end"})


def test_a_robot_standing_off_every_goal_while_one_is_free_has_stalled():
    from lgpf_policy.imitation import stalled
    from lgpf_sim.world.sensed_observation import observe_sensed
    # robot 0 stands between goals; robot 1 sits on goal 0; robot 2 moves fast; goal 1 is free, far off
    pos = np.array([[0.0, 0.0], [0.5, 0.0], [-1.0, 1.0]])
    vel = np.array([[0.02, 0.0], [0.0, 0.0], [0.8, 0.0]])
    goals = np.array([[0.5, 0.0], [2.5, 0.0], [-1.0, -1.5]])
    obs = observe_sensed(pos, vel, goals, 5, radius=0.15, half_width=3.0, sensing_radius=4.0, velocities=True)
    assert stalled(torch.from_numpy(obs), 5, 0.15).tolist() == [True, False, False]
    from lgpf_sim.world.sensed_observation import stalled as sensed_stalled   # the teacher's numpy form
    assert sensed_stalled(obs, 5, 0.15).tolist() == [True, False, False]
    # once every goal is known held, standing still is no stall
    held = observe_sensed(pos, vel, goals[:1], 5, radius=0.15, half_width=3.0, sensing_radius=4.0)
    assert not stalled(torch.from_numpy(held), 5, 0.15)[0]


def test_polish_passes_fit_all_the_dagger_samples_with_a_falling_learning_rate(monkeypatch):
    from lgpf_policy import imitation
    from lgpf_sim.world.config import WorldConfig
    from lgpf_sim.world.sensed_observation import sensed_obs_dim
    cfg = WorldConfig(observation="sensed", sensing_radius=2.5)
    rates = []
    real_fit = imitation.fit

    def recording_fit(actor, opt, x, y, weight, epochs, batch_size, gen):
        rates.append(opt.param_groups[0]["lr"])
        return real_fit(actor, opt, x, y, weight, epochs, batch_size, gen)

    def run(polish):
        torch.manual_seed(0)
        actor = Actor(sensed_obs_dim(cfg.k_nearest), 16)
        settings = imitation.ImitationSettings("free_goal_orca", iterations=2, episodes=2, steps=20, epochs=1,
                                               close_weight=5.0, polish_epochs=polish)
        return imitation.imitate(actor, settings, {4: cfg}, {}, seed=3, log=lambda *_: None)
    plain = run(0)
    monkeypatch.setattr(imitation, "fit", recording_fit)
    polished = run(4)
    assert [h["iteration"] for h in polished] == [0, 1, 2, 3, 4, 5]
    assert polished[:2] == plain                                        # the DAgger iterations are the same
    assert all(h["samples"] == plain[-1]["samples"] for h in polished[2:])   # every gathered sample
    assert rates[:2] == [1e-3, 1e-3] and rates[2] == 1e-3 and all(a > b for a, b in zip(rates[2:], rates[3:]))
    assert polished[-1]["loss"] < plain[-1]["loss"]


def test_the_stall_options_need_the_free_goal_orca_teacher():
    from lgpf_policy.imitation import make_teacher
    from lgpf_sim.world.config import WorldConfig
    world = WorldConfig(observation="sensed_memory", sensing_radius=4.0)
    teacher = make_teacher("free_goal_orca", world, 0.2, 0.0, -45.0)
    assert teacher.stall_turn == pytest.approx(-np.pi / 4) and teacher.observer.remembers
    with pytest.raises(ValueError, match="imitation stall_margin and stall_turn need the free_goal_orca"):
        make_teacher("local_orca", world, stall_turn=-45.0)


def _fit_inputs_with_and_without(monkeypatch, cfg, **weight):
    """The (observations, weights) imitate hands its fit with the one weight option given at 0 and at its value,
    from one seed: the same states, so the weights' difference is that option's alone."""
    from lgpf_policy import imitation
    from lgpf_sim.world.sensed_observation import sensed_obs_dim
    seen = []
    real_fit = imitation.fit

    def recording_fit(actor, opt, x, y, w, epochs, batch_size, gen):
        seen.append((x, w))
        return real_fit(actor, opt, x, y, w, epochs, batch_size, gen)
    monkeypatch.setattr(imitation, "fit", recording_fit)
    (name, value), = weight.items()
    for extra in (0.0, value):
        torch.manual_seed(0)
        actor = Actor(sensed_obs_dim(cfg.k_nearest, velocities=True), 16)
        settings = imitation.ImitationSettings("free_goal_orca", iterations=1, episodes=2, steps=40, epochs=1,
                                               close_weight=5.0, **{name: extra})
        imitation.imitate(actor, settings, {8: cfg}, {}, seed=3, log=lambda *_: None)
    (x, plain), (x2, weighted) = seen
    torch.testing.assert_close(x, x2)
    return x, weighted - plain


def test_the_approach_weight_weighs_the_steps_heading_into_contact(monkeypatch):
    from lgpf_sim.world.config import WorldConfig
    from lgpf_sim.world.sensed_observation import approaching
    cfg = WorldConfig(observation="sensed_memory", sensing_radius=2.5)
    x, added = _fit_inputs_with_and_without(monkeypatch, cfg, approach_weight=30.0)   # approach_horizon 1.0
    hit = approaching(x, cfg.k_nearest, cfg.radius, 1.0)
    assert 0 < hit.sum() < len(x)
    torch.testing.assert_close(added, 30.0 * hit.to(x.dtype))


def test_the_moving_weight_weighs_the_steps_where_the_robot_moves(monkeypatch):
    from lgpf_policy import imitation
    from lgpf_sim.world.config import WorldConfig
    cfg = WorldConfig(observation="sensed_memory", sensing_radius=2.5)
    x, added = _fit_inputs_with_and_without(monkeypatch, cfg, moving_weight=20.0)     # moving_speed 0.3
    fast = x[:, :2].norm(dim=-1) > 0.3      # the own velocity leads every sensed observation
    assert 0 < fast.sum() < len(x)
    torch.testing.assert_close(added, 20.0 * fast.to(x.dtype))
    with pytest.raises(ValueError, match="imitation moving_weight"):
        imitation.ImitationSettings("free_goal_orca", moving_weight=-1.0)


def test_the_approach_weight_needs_sensed_velocities_and_sane_values():
    for bad in (dict(imitation={"approach_weight": 5.0}, world={"observation": "sensed", "sensing_radius": 4.0}),
                dict(imitation={"approach_weight": 5.0}),                                  # the paper's observation
                dict(imitation={"approach_weight": -1.0}, world={"observation": "sensed_memory", "sensing_radius": 4.0}),
                dict(imitation={"approach_horizon": 0.0})):
        with pytest.raises(ValueError, match="imitation approach"):
            load_args(None, bad)
    args = load_args(None, dict(imitation={"approach_weight": 5.0},
                                world={"observation": "sensed_memory", "sensing_radius": 4.0}))
    assert args.imitation.approach_weight == 5.0 and args.imitation.approach_horizon == 1.0


def test_a_stop_signal_during_the_warm_start_ends_the_run_promptly(tmp_path):
    """SIGTERM while DAgger runs: lgpf-train stops after the episode under way and says the warm start starts
    over (exit 130), instead of imitating on to its end."""
    import os
    import signal
    import subprocess
    import sys
    import time

    import yaml
    config = tmp_path / "long_warm_start.yaml"
    config.write_text(yaml.safe_dump(dict(TINY, exp_name="stopped", runs_dir=str(tmp_path), robot_counts=[3],
                                          world={"observation": "sensed", "sensing_radius": 2.5},
                                          imitation=dict(teacher="free_goal_orca", iterations=500, episodes=4,
                                                         steps=40, epochs=2))))
    proc = subprocess.Popen([sys.executable, "-m", "lgpf_policy.train", "--config", str(config), "--no-progress"],
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        seen = []
        deadline = time.monotonic() + 120
        while not any("imitation 1/500" in line for line in seen):   # DAgger is under way
            assert time.monotonic() < deadline and proc.poll() is None, "".join(seen)
            seen.append(proc.stderr.readline())
        proc.send_signal(signal.SIGTERM)
        err = proc.communicate(timeout=60)[1]
        assert proc.returncode == 130, err
        assert "stopped during the imitation warm start" in err and "Traceback" not in err
        assert not any("imitation 500/500" in line for line in seen + err.splitlines())
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def test_the_training_evaluation_takes_a_lone_robot_whose_inter_agent_distance_is_undefined():
    # a robot_counts list with K = 1 (imitation_assigned_small_wide.yaml): its episodes have no inter-agent distance,
    # which the mean over K leaves out instead of failing the run's closing evaluation
    from lgpf_policy.run_book import evaluate_counts
    from lgpf_sim.world.config import WorldConfig
    from lgpf_sim.world.observation import world_obs_dim
    args = load_args(None, dict(TINY, eval_episodes=2, shapes=[]))
    cfg = WorldConfig()
    actor = Actor(world_obs_dim(cfg), 32)
    worlds = {1: cfg.replace(episode_steps=5), 4: cfg.replace(episode_steps=5)}
    out = evaluate_counts(actor, args, worlds, "cpu")
    assert np.isfinite(out["inter_agent_distance"]) and np.isfinite(out["completion"])
    assert {"completion_k1", "completion_k4", "collisions_k1"} <= set(out)


def updated_parameters(deterministic_targets: bool, torch_seed: int) -> torch.Tensor:
    """The actor's and critic's parameters after one update of the same nets on the same batch, torch seeded so."""
    from lgpf_policy.train import Learner, update, world_config
    from lgpf_sim.world.observation import world_obs_dim
    args = load_args(None, dict(TINY, actor_lr=1e-2, critic_lr=1e-2, deterministic_targets=deterministic_targets))
    cfg = world_config(args)
    D, K = world_obs_dim(cfg), 4
    torch.manual_seed(0)
    nets = Learner.create(args, cfg, D, K, torch.device("cpu"))
    gen = torch.Generator().manual_seed(0)
    z = torch.randn(32, K, D, generator=gen)
    batch = (z, torch.softmax(torch.randn(32, K, 5, generator=gen), -1), torch.randn(32, generator=gen), z.flip(0))
    torch.manual_seed(torch_seed)
    update(args, nets, batch, None, True, torch.device("cpu"), cfg)
    return torch.cat([p.detach().flatten() for p in [*nets.actor.parameters(), *nets.critic.parameters()]])


def test_deterministic_targets_take_the_actors_own_action_in_the_td_target_and_the_actor_loss():
    # the paper's MADDPG draws relaxed samples in both, so the update depends on the noise drawn; with
    # deterministic_targets nothing in the update is drawn
    assert torch.equal(updated_parameters(True, 1), updated_parameters(True, 2))
    assert not torch.equal(updated_parameters(False, 1), updated_parameters(False, 2))


def test_explore_noise_must_not_be_negative():
    with pytest.raises(ValueError, match="explore_noise"):
        load_args(None, dict(TINY, explore_noise=-0.1))


def test_action_noise_varies_a_saturated_action_and_keeps_it_in_range():
    from lgpf_policy.train import exploring_action
    actor = Actor(24, 32, output="sigmoid")
    with torch.no_grad():
        actor.l2.bias.fill_(12.0)                      # every output saturated at 1
    obs = torch.randn(256, 4, 24, generator=torch.Generator().manual_seed(0))
    torch.manual_seed(0)
    quiet = exploring_action(load_args(None, dict(TINY, actor_output="sigmoid", explore_noise=0.0)), actor, obs)
    noisy = exploring_action(load_args(None, dict(TINY, actor_output="sigmoid", explore_noise=0.0, action_noise=0.3)),
                             actor, obs)
    assert quiet.min() > 0.99
    assert 0.0 <= noisy.min() and noisy.max() <= 1.0
    assert (noisy < 0.9).float().mean() > 0.3       # half the draws go below 1; clipped ones stay at 1
    assert noisy.mean() < 0.9


@pytest.mark.parametrize("options, match", [(dict(action_noise=-0.1), "standard deviation"),
                                            (dict(action_noise=0.3, actor_output="softmax"), "sigmoid")])
def test_action_noise_is_checked(options, match):
    with pytest.raises(ValueError, match=match):
        load_args(None, dict(TINY, **options))


def test_the_training_evaluation_runs_at_the_eval_robot_counts_when_given(tmp_path):
    args = load_args(None, dict(TINY, exp_name="evalk", runs_dir=str(tmp_path), robot_counts=[2, 3], eval_robot_counts=[4, 6],
                                density_robots=3, reward_per_robot=True, world={"observation": "sensed"},
                                total_env_steps=400 + 200 * 4))
    run_dir = train(args, progress=False)
    log = rows(run_dir)
    assert {f"eval/completion_k{K}" for K in (4, 6)} <= set(log[-1]) and "eval/completion_k2" not in log[-1]
    assert log[-1]["eval/completion_k6"] != ""
    assert load_actor(run_dir / "latest.npz").spec["trained_robots"] == [2, 3]      # trained at, not evaluated at


def test_twin_critics_take_the_td_target_from_the_smaller_target_q():
    from lgpf_policy.networks import TwinCritic
    from lgpf_policy.train import Learner, update, world_config
    from lgpf_sim.world.observation import world_obs_dim
    args = load_args(None, dict(TINY, critic_lr=1e-2, twin_critics=True, deterministic_targets=True, target_noise=0.2))
    cfg = world_config(args)
    D, K = world_obs_dim(cfg), 4
    torch.manual_seed(0)
    nets = Learner.create(args, cfg, D, K, torch.device("cpu"))
    assert isinstance(nets.critic, TwinCritic) and isinstance(nets.critic_target, TwinCritic)
    with torch.no_grad():                        # the second target critic says -100 everywhere
        nets.critic_target.second.v.weight.zero_()
        nets.critic_target.second.v.bias.fill_(-100.0)
    gen = torch.Generator().manual_seed(0)
    z = torch.randn(32, K, D, generator=gen)
    a = torch.softmax(torch.randn(32, K, 5, generator=gen), -1)
    batch = (z, a, torch.zeros(32), z.flip(0))
    before = [q.detach().clone() for q in nets.critic.both(z, a)]
    for _ in range(20):
        update(args, nets, batch, None, False, torch.device("cpu"), cfg)
    after = nets.critic.both(z, a)
    # both critics are pulled toward gamma * -100, the smaller target; the first is what the critic returns
    assert all((q1 - q0).mean() < -1.0 for q0, q1 in zip(before, after))
    assert torch.equal(nets.critic(z, a), after[0])
    with pytest.raises(ValueError, match="target_noise"):
        load_args(None, dict(TINY, target_noise=-1.0))


def test_a_fine_tune_with_twin_critics_starts_both_from_the_single_critic_of_its_run():
    from lgpf_policy.networks import PICCritic, TwinCritic
    from lgpf_policy.train import load_critic
    torch.manual_seed(0)
    single, twin = PICCritic(obs_dim=6, hidden=8), TwinCritic(PICCritic(obs_dim=6, hidden=8), PICCritic(obs_dim=6, hidden=8))
    z, a = torch.randn(4, 3, 6), torch.rand(4, 3, 5)
    load_critic(twin, single.state_dict())
    assert all(torch.equal(q, single(z, a)) for q in twin.both(z, a))
    other = PICCritic(obs_dim=6, hidden=8)
    load_critic(other, twin.state_dict())
    assert torch.equal(other(z, a), twin(z, a))
