"""`lgpf-eval --shield` runs every controller through lgpf_sim.safety.shield.SafetyShield: the same
episodes, zero collisions with it where the controller collides without it."""
import json

from lgpf_policy.evaluate import evaluate, main
from lgpf_sim.world.config import WorldConfig


def test_evaluate_with_shield_removes_the_collisions_of_greedy():
    cfg = WorldConfig()
    plain, _ = evaluate([10], 2, ["greedy"], cfg, shield=False, progress=False)
    shielded, rows = evaluate([10], 2, ["greedy"], cfg, shield=True, progress=False)
    assert plain[10]["greedy"]["collisions"][0] > 0
    assert shielded[10]["greedy"]["collisions"][0] == 0
    assert {r["controller"] for r in rows} == {"greedy+shield"}


def test_lgpf_eval_shield_flag_prints_the_json_contract(tmp_path, capsys):
    code = main(["--robots", "10", "--episodes", "1", "--controllers", "greedy", "--shield", "--json",
                 "--gif-shape", "", "--out", str(tmp_path)])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["10"]["greedy"]["collisions"] == 0
    assert 0.0 <= out["10"]["greedy"]["completion"] <= 1.0
