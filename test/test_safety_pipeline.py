"""lgpf_sim.safety.pipeline.SafetyPipeline: the finishing assist, then the shield, in the team form
(SimWorld, lgpf-eval) and the one-robot form (the bridge); either stage off passes its input on."""
import numpy as np

from lgpf_sim.safety.assist import FinishingAssist
from lgpf_sim.safety.pipeline import SafetyPipeline
from lgpf_sim.safety.shield import SafetyShield
from lgpf_sim.world.config import WorldConfig

CFG = WorldConfig()
POS = np.array([[0.0, 0.0], [0.35, 0.0], [-1.5, 1.0], [1.5, -1.0]])
VEL = np.array([[0.3, 0.0], [-0.3, 0.0], [0.0, 0.0], [0.1, 0.1]])
GOALS = np.array([[0.35, 0.0], [0.0, 0.0], [2.0, 2.0], [1.5, -1.0]])
U = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 0.0], [0.0, 0.0]])   # robots 0 and 1 head on


def test_off_passes_the_offsets_unchanged():
    safety = SafetyPipeline()
    assert not safety.active and safety.stats() == {}
    assert np.array_equal(safety.team(POS, VEL, GOALS, U, 0.0), U)
    assert np.array_equal(safety.robot(0, POS, VEL, GOALS, U[0], 0.0, np.ones(4, bool)), U[0])


def test_team_is_the_assist_then_the_shield():
    active = np.array([True, True, True, False])
    safety = SafetyPipeline.build(CFG, shield=True, assist=0.0)
    assist, shield = FinishingAssist(CFG, patience=0.0), SafetyShield(CFG)
    safety.new_goals(0.0)
    assist.reset(0.0)
    for now in (0.0, 0.1, 0.2):
        expected = shield.filter(POS, VEL, assist.apply(POS, VEL, GOALS, U, now, active=active), cooperative=active)
        assert np.array_equal(safety.team(POS, VEL, GOALS, U, now, active=active), expected)
    stats = safety.stats()
    assert stats["shield_robots_changed"] > 0
    assert set(stats) == ({f"shield_{k}" for k in shield.stats} | {f"assist_{k}" for k in assist.stats}
                          | {f"walk_{k}" for k in ("walking_now", "steps_in", "arrivals")})


def test_robot_form_is_one_row_of_the_assist_then_the_shield_against_the_others():
    active = np.array([True, True, False, True])
    safety = SafetyPipeline(SafetyShield(CFG), FinishingAssist(CFG, patience=0.0))
    assist, shield = FinishingAssist(CFG, patience=0.0), SafetyShield(CFG)
    rows = np.zeros_like(POS)
    rows[1] = U[1]
    u = assist.apply(POS, VEL, GOALS, rows, 0.0, active=active)[1]
    others = [0, 2, 3]
    expected = shield.filter_one(POS[1], VEL[1], u, POS[others],
                                 [VEL[j] if active[j] else np.zeros(2) for j in others], active[others])
    got = safety.robot(1, POS, VEL, GOALS, U[1], 0.0, active)
    assert np.array_equal(got, expected)
    assert got[0] > U[1][0]          # the shield slowed robot 1's head-on approach
