"""lgpf_pattern_synth.liveness: which robots are lost (pose or offset silent past the timeout), which
count as live (never seen yet, or speaking), and the diagnostics line."""
import pytest

from lgpf_pattern_synth.liveness import RobotLiveness, describe_loss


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
