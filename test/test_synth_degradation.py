"""lgpf_pattern_synth.degradation: which robots are lost (pose or offset silent past the timeout), which
count as live (never seen yet, or speaking), the diagnostics line, and goals moved clear of halted robots."""
import numpy as np
import pytest

from lgpf_pattern_synth.degradation import RobotLiveness, clear_of, describe_loss


def test_a_robot_is_lost_when_its_pose_or_its_offsets_stay_away():
    live = RobotLiveness(3, timeout=2.0)
    for i in range(3):
        live.on_pose(i, 0.0)
        live.on_offset(i, 0.0)
    assert live.lost(1.9) == [] and live.live(1.9) == 3
    live.on_pose(0, 2.0)
    live.on_offset(0, 2.0)
    live.on_pose(1, 2.0)            # robot 1: tracked, but its policy (host) is silent
    live.on_offset(2, 2.0)          # robot 2: speaking, but the tracker lost it
    assert live.lost(2.5) == [1, 2] and live.live(2.5) == 1
    live.on_offset(1, 3.0)
    live.on_pose(2, 3.0)
    assert live.lost(3.0) == []      # both back
    assert live.lost(4.1) == [0, 1, 2]   # and then every one silent past the timeout


def test_never_seen_robots_count_as_live_and_zero_timeout_disables():
    live = RobotLiveness(2, timeout=1.0)
    live.on_pose(0, 0.0)            # poses only: no policy has spoken yet (no goals before a prompt)
    assert live.lost(100.0) == []
    live.timeout = 0.0
    live.on_offset(0, 0.0)
    assert live.lost(100.0) == []


def test_resize_keeps_known_robots_and_ignores_foreign_ids():
    live = RobotLiveness(1, timeout=1.0)
    live.on_pose(0, 0.0)
    live.on_offset(0, 0.0)
    live.on_pose(5, 0.0)            # not one of K: ignored
    live.resize(3)
    assert live.robots == 3 and live.lost(2.0) == [0]
    with pytest.raises(ValueError):
        live.resize(-1)


def test_describe_loss():
    assert describe_loss([], 10, 2.0) == ""
    assert describe_loss([3], 10, 2.0) == ("robot_3 lost (no pose or offset for > 2 s): shape re-planned "
                                           "for 9 of 10 robots")
    assert "the goals stay for 2 robots" in describe_loss([0, 1], 2, 2.0)


def test_positions_of_lost_robots_are_their_last_tracked_poses():
    live = RobotLiveness(3, timeout=1.0)
    live.on_pose(0, 0.0, 1.0, 2.0)
    live.on_pose(1, 0.0, float("nan"), 0.0)      # a glitch keeps no position
    np.testing.assert_allclose(live.positions([0, 1, 2]), [[1.0, 2.0]])


def test_clear_of_moves_the_whole_set_by_the_smallest_translation_that_frees_every_goal():
    goals = np.array([[-1.0, 0.0], [0.0, 0.0], [1.0, 0.0]])
    halted = np.array([[0.05, 0.1]])            # 0.11 from the middle goal: no live robot could cover it
    moved = clear_of(goals, halted, half_width=3.0, radius=0.15)
    shift = moved - goals
    np.testing.assert_allclose(shift, np.repeat(shift[:1], 3, axis=0))    # one translation: the same shape
    assert np.linalg.norm(moved - halted, axis=1).min() >= 0.45 - 1e-9
    assert np.linalg.norm(shift[0]) <= 0.45        # the smallest that does it (grid 0.05)
    np.testing.assert_allclose(clear_of(goals, [[0.0, 2.0]], 3.0, 0.15), goals)   # nothing near: unchanged
    np.testing.assert_allclose(clear_of(goals, np.zeros((0, 2)), 3.0, 0.15), goals)


def test_clear_of_stays_inside_the_arena_and_does_its_best_where_nothing_frees_the_goals():
    goals = np.array([[2.85, 0.0], [2.85, 1.0]])
    halted = np.array([[2.85, 0.5], [2.85, 0.05]])
    moved = clear_of(goals, halted, half_width=3.0, radius=0.15, max_shift=0.2)
    assert np.abs(moved).max() <= 2.85 + 1e-9
    gap = np.linalg.norm(moved[:, None] - halted[None], axis=2).min()
    assert gap > np.linalg.norm(goals[:, None] - halted[None], axis=2).min()


def _clear_of_by_every_pair(goals, obstacles, half_width, radius, max_shift=0.6, step=0.05):
    """clear_of's rule measured the plain way: every goal against every obstacle for each shift in turn."""
    clearance, limit = 3.0 * radius, half_width - radius

    def gap(shift):
        return np.linalg.norm(goals[:, None] + shift - obstacles[None], axis=2).min()
    if gap(np.zeros(2)) >= clearance:
        return goals
    steps = np.arange(-round(max_shift / step), round(max_shift / step) + 1) * step
    shifts = sorted(((dx, dy) for dx in steps for dy in steps), key=lambda s: np.hypot(*s))
    best, best_gap = np.zeros(2), gap(np.zeros(2))
    for shift in map(np.array, shifts):
        if np.abs(goals + shift).max() > limit:
            continue
        if gap(shift) >= clearance:
            return goals + shift
        if gap(shift) > best_gap:
            best, best_gap = shift, gap(shift)
    return goals + best


def test_clear_of_finds_what_measuring_every_pair_finds_in_crowded_and_cornered_sets():
    rng = np.random.default_rng(7)
    for case in range(60):
        goals = rng.uniform(-2.7, 2.7, (int(rng.integers(1, 80)), 2))
        lost = int(rng.integers(1, 10))
        halted = (goals[rng.integers(0, len(goals), lost)] + rng.normal(0, 0.2, (lost, 2)) if case % 2
                  else rng.uniform(-3, 3, (lost, 2)))
        np.testing.assert_allclose(clear_of(goals, halted, 3.0, 0.15),
                                   _clear_of_by_every_pair(goals, halted, 3.0, 0.15), err_msg=f"case {case}")
