"""ChainSequencer: when the next goal set of a chain is due; FormationHold: when one set is formed."""
import numpy as np

from lgpf_pattern_synth.chain import ChainSequencer, FormationHold

SETS = [np.zeros((3, 2)), np.ones((3, 2)), np.full((3, 2), 2.0)]


def test_moves_on_only_after_completion_holds_for_the_hold_time():
    seq = ChainSequencer(threshold=0.9, hold_time=1.0)
    assert seq.start(SETS, ["a", "b", "c"], now=0.0) is SETS[0]
    assert seq.on_completion(0.2, now=0.5) is None          # arms: the robots saw the new set
    assert seq.on_completion(0.95, now=1.0) is None         # above from t = 1.0 ...
    assert seq.on_completion(0.97, now=1.9) is None
    assert seq.on_completion(0.99, now=2.0) is SETS[1]      # ... held for 1.0 s
    assert seq.index == 1


def test_a_dip_below_the_threshold_restarts_the_hold():
    seq = ChainSequencer(threshold=0.9, hold_time=1.0)
    seq.start(SETS, ["a", "b", "c"], now=0.0)
    seq.on_completion(0.0, now=0.1)
    seq.on_completion(1.0, now=0.2)
    assert seq.on_completion(0.5, now=0.9) is None
    assert seq.on_completion(1.0, now=1.0) is None
    assert seq.on_completion(1.0, now=1.5) is None
    assert seq.on_completion(1.0, now=2.0) is SETS[1]


def test_stale_reports_about_the_previous_set_do_not_skip_a_shape():
    seq = ChainSequencer(threshold=0.9, hold_time=0.5, rearm_after=10.0)
    seq.start(SETS, ["a", "b", "c"], now=0.0)
    seq.on_completion(0.0, now=0.1)
    assert seq.on_completion(1.0, now=0.2) is None
    assert seq.on_completion(1.0, now=0.8) is SETS[1]
    # Reports still saying 1.0 (the sim has not seen set 1 yet) must not advance to set 2.
    for t in np.arange(0.9, 5.0, 0.1):
        assert seq.on_completion(1.0, now=float(t)) is None
    assert seq.index == 1


def test_identical_consecutive_shapes_advance_after_the_rearm_time():
    seq = ChainSequencer(threshold=0.9, hold_time=0.5, rearm_after=2.0)
    seq.start(SETS[:2], ["a", "a"], now=0.0)
    results = [seq.on_completion(1.0, now=t / 10) for t in range(0, 40)]
    advanced = [i for i, r in enumerate(results) if r is not None]
    assert advanced == [25]    # armed at 2.0 s, then held 0.5 s


def test_the_last_set_stays():
    seq = ChainSequencer(threshold=0.9, hold_time=0.1)
    seq.start(SETS[:1], ["a"], now=0.0)
    assert not seq.has_next
    assert all(seq.on_completion(1.0, now=t) is None for t in (0.0, 1.0, 5.0, 50.0))
    assert seq.current is SETS[0]


def test_formation_hold_alone_ignores_a_stale_report_and_says_when_the_set_is_held():
    # the rule the soak uses on its own: a report of the previous set's 1.0 right after the new set
    hold = FormationHold(threshold=0.95, hold_time=1.0)
    assert not hold.update(1.0, now=0.0)                    # nothing published yet
    hold.reset(now=10.0)
    assert not hold.update(1.0, now=10.1) and not hold.armed  # stale: not armed, no hold started
    assert not hold.update(0.3, now=10.2) and hold.armed
    assert not hold.update(0.96, now=12.0) and hold.above_since == 12.0
    assert hold.update(0.97, now=13.0)
    assert not hold.update(0.5, now=13.1) and hold.above_since is None


def test_a_completion_that_crossed_float32_counts_for_its_threshold():
    # 9 of 10 goals travels in std_msgs/Float32 as 0.89999998, below the float 0.9
    nine_of_ten = float(np.float32(0.9))
    assert nine_of_ten < 0.9
    hold = FormationHold(threshold=0.9, hold_time=1.0)
    hold.reset(0.0)
    assert not hold.update(0.5, 0.1)
    assert not hold.update(nine_of_ten, 0.2)
    assert hold.update(nine_of_ten, 1.3)
    # and just below it does not
    hold.reset(2.0)
    hold.update(0.5, 2.1)
    assert not hold.update(float(np.float32(0.8999)), 3.5)
