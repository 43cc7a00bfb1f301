"""lgpf-eval: the DESIGN.md JSON shape, tables and files, PolicyController, readable errors."""
import json

import numpy as np
import pytest
import torch

from lgpf_policy import evaluate
from lgpf_policy.checkpoint import make_spec, save_actor
from lgpf_policy.controllers import PolicyController
from lgpf_policy.networks import Actor, actor_weights
from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.controllers import run_episode


@pytest.fixture
def ckpt(tmp_path):
    torch.manual_seed(0)
    return save_actor(tmp_path / "rand", actor_weights(Actor(24)), make_spec(WorldConfig(), 24, 128, [4]))


def test_json_has_the_design_shape(ckpt, tmp_path, capsys):
    out = tmp_path / "ev"
    rc = evaluate.main(["--robots", "4", "6", "--episodes", "2", "--controllers", "pic", "greedy",
                        "--checkpoint", f"pic={ckpt}", "--json", "--out", str(out), "--gif-shape", "a circle"])
    assert rc == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == {"4", "6"}
    for by_ctrl in data.values():
        assert set(by_ctrl) == {"pic", "greedy"}
        for m in by_ctrl.values():
            assert set(m) == {"completion", "collisions", "inter_agent_distance", "time_to_formation"}
            assert 0.0 <= m["completion"] <= 1.0
    md = (out / "eval.md").read_text()
    assert "### K = 4" in md and "| pic |" in md
    assert (out / "bars.png").exists() and (out / "episode_pic_k4.gif").exists()
    assert len((out / "episodes.csv").read_text().splitlines()) == 1 + 2 * 2 * 2


def test_paper_figures_sit_beside_ours(ckpt, tmp_path, capsys):
    rc = evaluate.main(["--robots", "10", "--episodes", "1", "--controllers", "pic", "--checkpoint",
                        f"pic={ckpt}", "--out", str(tmp_path), "--gif-shape", ""])
    assert rc == 0
    row = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| pic |")][0]
    assert "| 0.947 |" in row and "| 0.90 |" in row and "| 7.15 |" in row


def test_same_episodes_for_every_controller_and_shapes():
    cfg = WorldConfig()
    a = evaluate.episode_sets(10, 3, cfg, [], seed=0)
    b = evaluate.episode_sets(10, 3, cfg, [], seed=0)
    for (_, s1, g1), (_, s2, g2) in zip(a, b):
        np.testing.assert_array_equal(s1, s2)
        np.testing.assert_array_equal(g1, g2)
    shaped = evaluate.episode_sets(10, 2, cfg, ["the letter E", "a heart"], seed=0)
    assert [label for label, _, _ in shaped] == ["the letter E", "a heart"]
    assert shaped[0][2].shape == (10, 2)


def test_policy_controller_runs_an_episode(ckpt):
    cfg = WorldConfig()
    ctrl = PolicyController(str(ckpt), cfg)
    set0 = evaluate.episode_sets(4, 1, cfg, [], seed=1)[0]
    traj = run_episode(ctrl, set0[1], set0[2], cfg)
    assert traj.shape == (cfg.episode_steps, 4, 2)
    assert np.isfinite(traj).all()


def test_errors_are_readable(ckpt, tmp_path, capsys):
    assert evaluate.main(["--robots", "4", "--episodes", "1", "--controllers", "nonsense",
                          "--out", str(tmp_path)]) == 2
    assert "unknown controller 'nonsense'" in capsys.readouterr().err
    assert evaluate.main(["--robots", "4", "--episodes", "1", "--controllers", "pic", "--checkpoint",
                          "pic=/no/such.npz", "--out", str(tmp_path)]) == 2
    assert "no actor checkpoint" in capsys.readouterr().err
    rc = evaluate.main(["--robots", "4", "--episodes", "1", "--controllers", "greedy", "--shield",
                        "--out", str(tmp_path), "--gif-shape", ""])
    assert rc == 0
    # prompts given unquoted arrive word by word: named, with how to quote them, and no traceback
    assert evaluate.main(["--robots", "10", "--episodes", "1", "--controllers", "greedy", "--shapes", "the",
                          "letter", "E", "--out", str(tmp_path), "--gif-shape", ""]) == 2
    err = capsys.readouterr().err
    assert "--shapes 'the' at K = 10: no built-in shape matches 'the'" in err and "quote each prompt" in err
    assert "Traceback" not in err


def test_world_overrides_are_checked(tmp_path, capsys):
    base = ["--robots", "4", "--episodes", "1", "--controllers", "greedy", "--out", str(tmp_path), "--gif-shape", ""]
    assert evaluate.main(base + ["--world", "max_steps=600"]) == 2
    err = capsys.readouterr().err
    assert "unknown world option(s) ['max_steps']" in err and "episode_steps" in err
    assert evaluate.main(base + ["--world", "episode_steps"]) == 2
    assert "--world wants KEY=VALUE" in capsys.readouterr().err
    assert evaluate.main(base + ["--world", "episode_steps=5"]) == 0
