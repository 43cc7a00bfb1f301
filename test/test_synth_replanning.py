"""lgpf_pattern_synth.replanning: re-plan for robots gone while the rest of the swarm is heard, never
for a base that went deaf itself; hysteresis on the way back; a rate limit (with backoff) on goal-set
changes. Streams are simulated as the synth node sees them: each robot's pose and offset arriving at
10 Hz while the base hears it, the rules stepped every 0.5 s as the node's timer does."""
import numpy as np
import pytest

from lgpf_pattern_synth.replanning import ReplanRules, describe

RATE = 10.0      # Hz of each robot's pose and offset
TICK = 0.5       # s between steps (the synth node's timer)


def run(k, heard, until, rules=None, start=0.0, stepping=None, **kw):
    """Steps ReplanRules from start to until; heard(i, t) -> whether robot i's messages reach the base at t;
    stepping(t) -> whether the base runs its step at that tick (default: every tick). Returns the rules and
    the list of (t, decision)."""
    rules = rules or ReplanRules(k, loss_timeout=3.0, **kw)
    pose, offset = [None] * k, [None] * k
    out = []
    t = start
    for step in range(int(round((until - start) * RATE)) + 1):
        t = start + step / RATE
        for i in range(k):
            if heard(i, t):
                pose[i] = offset[i] = t
        if step % int(TICK * RATE) == 0 and (stepping is None or stepping(t)):
            out.append((t, rules.step(t, list(pose), list(offset))))
    return rules, out


def sizes(history):
    """The goal-set sizes each re-plan made, in order."""
    return [len(d.live) for _, d in history if d.replan]


def test_a_robot_gone_while_the_others_are_heard_is_re_planned_for_and_comes_back():
    rules, hist = run(6, lambda i, t: not (i == 2 and 10.0 <= t < 30.0), 45.0)
    lost_at = next(t for t, d in hist if d.newly_lost == (2,))
    assert 12.9 < lost_at <= 13.5                       # last message at 9.9, silent > loss_timeout 3 s
    assert sizes(hist) == [5, 6]
    back_at = next(t for t, d in hist if d.back == (2,))
    assert 32.0 <= back_at <= 32.5                      # heard return_time 2 s without a break
    assert next(t for t, d in hist if d.replan and len(d.live) == 6) == back_at
    assert not any(d.deaf for _, d in hist)


@pytest.mark.parametrize("spread", [0.0, 0.47, 0.9])
def test_the_base_going_deaf_is_no_loss_whatever_the_order_of_the_last_messages(spread):
    """The issue's run: the base's link cut, each robot's last message at its own time (3 of 6 up to
    `spread` s earlier than the others); 5 s later the link returns. No goal set for fewer than 6."""
    last = {i: 20.0 - (spread if i % 2 == 0 else 0.0) for i in range(6)}
    rules, hist = run(6, lambda i, t: not (last[i] <= t < 25.0), 60.0)
    assert sizes(hist) == []
    assert all(len(d.live) == 6 and not d.lost for _, d in hist)
    deaf = [t for t, d in hist if d.deaf]
    assert deaf and min(deaf) <= 21.5 and max(deaf) < 26.0
    assert "its own link or tracking is down" in describe(next(d for _, d in hist if d.deaf), 6, 3.0, 1.0)


def test_most_robots_silent_at_once_is_the_base_even_with_a_few_still_heard():
    rules, hist = run(6, lambda i, t: i < 2 or t < 20.0, 60.0)    # 4 of 6 silent from t = 20 for good
    assert sizes(hist) == [] and all(len(d.live) == 6 for _, d in hist)
    assert hist[-1][1].deaf and hist[-1][1].heard == 2


def test_the_decision_counts_the_poses_and_the_offsets_heard_apart():
    """The tracker still hears every robot, 4 of 6 policies are silent: the base hears the poses of 6."""
    rules = ReplanRules(6, loss_timeout=3.0)
    d = rules.step(10.0, [10.0] * 6, [10.0, 10.0, 5.0, 5.0, 5.0, None])
    assert (d.heard, d.seen, d.heard_poses, d.heard_offsets) == (2, 5, 6, 2) and d.deaf
    assert "the poses of 6, the offsets of 2" in describe(d, 6, 3.0, 1.0)


def test_half_the_robots_gone_with_the_other_half_heard_is_a_real_loss():
    """Three robot hosts killed (the issue's first run): the shape re-planned for 3 of 6."""
    rules, hist = run(6, lambda i, t: i % 2 == 1 or t < 20.0, 40.0)
    assert sizes(hist) == [3]
    assert hist[-1][1].lost == (0, 2, 4) and hist[-1][1].live == (1, 3, 5)


def test_a_robot_that_dies_during_the_outage_is_lost_only_after_the_base_hears_the_rest_again():
    # the base deaf from 20 to 30; robot 4 never speaks again after 20
    rules, hist = run(6, lambda i, t: not (20.0 <= t < 30.0) and not (i == 4 and t >= 20.0), 50.0)
    lost_at = next(t for t, d in hist if d.newly_lost)
    assert hist[-1][1].lost == (4,)
    # silent since 19.9; the base deaf from 21.0 (nobody heard for 1 s) to 30.0: those 9 s do not count
    assert 31.9 <= lost_at <= 32.5
    assert sizes(hist) == [5]


def test_short_stalls_of_the_base_do_not_hold_off_a_real_loss():
    """The base's own process stalling (a loaded host): no message for 1.5 s every 3 s, so the base is
    deaf for about 0.5 s of every 3 and never hears the swarm for loss_timeout on end. Robot 1, gone
    for good from t = 10, is lost all the same: its silence counts the time the base heard."""
    def heard(i, t):
        if i == 1 and t >= 10.0:
            return False
        return (t % 3.0) < 1.5
    rules, hist = run(6, heard, 40.0)
    assert hist[-1][1].lost == (1,), hist[-1][1]
    assert sizes(hist) == [5]


def behind(t, every=5.0, stall=3.5):
    """The base falling behind on every robot (K = 1000 on a loaded host): from t = 10, every `every` s its
    process stalls for `stall` s, taking no message and running no step."""
    return t >= 10.0 and (t - 10.0) % every < stall


def test_a_base_that_falls_behind_on_every_robot_loses_none():
    """Each stall ends with the base taking the robots' messages a few at a time: at its first step
    after the stall it has taken those of 6 robots of 10, the others' only by the next step. Every robot
    then looks silent for longer than loss_timeout while most of them are heard; none is lost."""
    def heard(i, t):
        if behind(t):
            return False
        caught_up = (t - 10.0) % 5.0 >= 4.0    # the second step after the stall
        return t < 10.0 or i < 6 or caught_up
    rules, hist = run(10, heard, 60.0, stepping=lambda t: not behind(t))
    assert any(t > 13.5 and d.heard == 6 and not d.deaf for t, d in hist)    # the stimulus: 4 silent, 6 heard
    assert sizes(hist) == [] and all(not d.lost and len(d.live) == 10 for _, d in hist), hist[-1]


def test_a_robot_that_stops_is_lost_all_the_same_while_the_base_falls_behind():
    rules, hist = run(10, lambda i, t: not behind(t) and not (i == 3 and t >= 12.0), 60.0,
                      stepping=lambda t: not behind(t))
    assert hist[-1][1].lost == (3,) and sizes(hist) == [9]
    lost_at = next(t for t, d in hist if d.newly_lost)
    assert lost_at < 40.0, lost_at


def test_a_base_that_steps_late_every_time_still_loses_a_robot_that_stops():
    """Overloaded for good: the base steps every 1.5 s instead of 0.5 s. The 0.5 s of each gap beyond
    heard_within are its own; the rest counts, so a robot that stops is lost within a few steps."""
    rules, hist = run(6, lambda i, t: not (i == 2 and t >= 10.0), 40.0, stepping=lambda t: round(t * 2) % 3 == 0)
    assert hist[-1][1].lost == (2,) and sizes(hist) == [5]
    assert 13.0 < next(t for t, d in hist if d.newly_lost) <= 16.5


def test_a_short_blip_is_no_return_and_a_second_loss_doubles_the_wait():
    def heard(i, t):
        if i != 1:
            return True
        return t < 10.0 or 20.0 <= t < 21.0 or t >= 30.0      # lost at 13; a 1 s blip at 20; back from 30
    rules, hist = run(4, heard, 60.0)
    assert [d.back for _, d in hist if d.back] == [(1,)]
    assert 32.0 <= next(t for t, d in hist if d.back) <= 32.5
    assert sizes(hist) == [3, 4]
    # lost again at 65 for 10 s: the way back now takes 2 x return_time
    rules, hist = run(4, lambda i, t: i != 1 or not (65.0 <= t < 75.0), 95.0, rules=rules, start=60.0)
    back_at = next(t for t, d in hist if d.back)
    assert 79.0 <= back_at <= 79.5


def test_the_rate_limit_holds_a_quick_return_and_drops_a_change_that_is_undone_meanwhile():
    # robot 0 lost at about 13 (re-plan 1); back at 15 + 2 s: the return re-plan waits until 10 s after the first
    rules, hist = run(5, lambda i, t: i != 0 or not (10.0 <= t < 15.0), 40.0)
    replans = [t for t, d in hist if d.replan]
    assert len(replans) == 2 and replans[1] - replans[0] >= 10.0
    waiting = [d for t, d in hist if d.wait_s > 0]
    assert waiting and "next re-plan (for 5 robots) in" in describe(waiting[0], 5, 3.0, 1.0)


def test_a_flapping_link_changes_the_goal_set_rarely():
    """One robot's stream on and off at random (1 to 5 s each), 90 s: hysteresis and the backoff keep the
    goal-set changes few (the issue measured 34 in 91 s on a 256 kbit/s link)."""
    rng = np.random.default_rng(3)
    edges, t = [], 0.0
    while t < 120.0:
        t += rng.uniform(1.0, 5.0)
        edges.append(t)
    def heard(i, t):
        return i != 2 or sum(e <= t for e in edges) % 2 == 0
    rules, hist = run(6, heard, 90.0)
    changes = sizes(hist)
    assert 1 <= len(changes) <= 3, changes
    rules, hist = run(6, heard, 90.0, return_time=0.0, replan_interval=0.0)   # no hysteresis, no rate limit
    assert len(sizes(hist)) >= 8, sizes(hist)


def test_robots_never_seen_are_live_and_zero_timeout_turns_losses_off():
    rules, hist = run(3, lambda i, t: i == 0, 30.0)        # robots 1 and 2 never speak
    assert not any(d.lost or d.deaf or d.replan for _, d in hist) and hist[-1][1].seen == 1
    rules = ReplanRules(2, loss_timeout=0.0)
    rules, hist = run(2, lambda i, t: i == 0 or t < 5.0, 30.0, rules=rules)
    assert sizes(hist) == [] and not hist[-1][1].lost


def test_turning_losses_off_brings_every_robot_back_and_resize_forgets_robots_beyond_k():
    rules, hist = run(3, lambda i, t: i != 2 or t < 5.0, 20.0)
    assert rules.live == (0, 1)
    rules.loss_timeout = 0.0
    rules, hist = run(3, lambda i, t: i != 2, 21.0, rules=rules, start=20.5)
    assert rules.live == (0, 1, 2) and not rules.lost
    rules.resize(2)
    assert rules.robots == 2 and rules.live == (0, 1)
    with pytest.raises(ValueError):
        rules.resize(-1)


def test_a_clock_that_goes_back_restarts_the_rules_and_re_plans_for_every_robot():
    """A robot lost in one run of the simulation, then the clock going back (a new run, every robot heard):
    the rules forget the loss and re-plan for all K at the first step of the new run, not at the next
    prompt; its arrival times on the new clock are taken as they come."""
    rules, hist = run(6, lambda i, t: i != 2 or t < 5.0, 20.0)
    assert sizes(hist) == [5] and rules.lost == {2}
    rules, again = run(6, lambda i, t: True, 6.0, rules=rules)   # t from 0 again, every robot heard
    assert again[0][1].replan and len(again[0][1].live) == 6 and not again[0][1].lost
    assert sizes(again) == [6] and not any(d.newly_lost or d.deaf for _, d in again)
