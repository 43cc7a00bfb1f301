"""When the synth node re-plans the shape for fewer robots, and when back for more (ROS-free, so the
rules are unit-testable; the synth node calls ReplanRules.step every half second with the arrival times
degradation.RobotLiveness keeps).

The base hears a robot through its pose (the tracker) and its policy's velocity offset. Silence alone
cannot tell a robot that is gone from a base that went deaf: when the base's own link or tracker drops,
every robot falls silent, each at the arrival of its own last message, so some cross the timeout a
fraction of a second before the others (docs/DEPLOYMENT.md has the numbers). The rules:

1. Heard: a robot is heard when both its pose and its offset arrived within `heard_within` s (1 s; both
   stream at about 10 Hz).
2. The base hears the swarm while at least half of the robots seen so far are heard. While it does not,
   the silence is the base's own (its link, its tracker): nothing changes, the goals stay as they are,
   no robot is declared lost or back.
3. Lost: a robot is lost when it has been silent (since its older stream's last arrival) for longer
   than `loss_timeout` s *while the base heard the swarm*: the time in which the base was deaf does not
   count, so neither an outage nor a short stall of the base's own (a loaded host) makes a robot lost,
   and one that died during an outage is lost once the base has heard the others for the rest of the
   timeout. Nor does the time in which the base was not listening at all: a step that comes more than
   `heard_within` s after the one before finds a base that fell behind itself (its process stalled or
   starved, so it neither stepped nor took the robots' messages, and it may take them a few at a time
   once it runs again); that gap beyond `heard_within` counts as deaf time too, so a base behind on every
   robot loses none of them, while a robot that really stopped is lost once the base has listened for
   the timeout. A robot never seen counts as live.
4. Back: a lost robot counts again once heard without a break for `return_time` s, doubled for each
   earlier loss of the same robot (return_time x 2^(losses - 1), at most 60 s): a robot on a flaky link is
   kept out of the goal set for longer each time.
5. Rate: the goal set follows these at most once per `replan_interval` s, doubled for each re-plan in
   the 60 s before (10, 20, 40 s ...; at most 8x). A change that has to wait is made when its time comes,
   for the robots live then (none, if they came back meanwhile); a prompt or a step of a chain is no
   re-plan and is never delayed.
6. Restart: a step earlier than the one before is a clock that went back (the simulation started again):
   a new swarm, every robot unseen and live, no loss, deaf span or re-plan remembered; a goal set made
   for fewer robots is re-planned for all K at once.
"""
from __future__ import annotations

import dataclasses
import math

QUORUM = 0.5            # the base hears the swarm while at least this share of the robots seen is heard
RETURN_CAP_S = 60.0     # longest wait before a robot lost many times counts again
BACKOFF_WINDOW_S = 60.0  # re-plans this recent double the next one's interval ...
BACKOFF_CAP = 8          # ... up to this factor
DEAF_KEPT_S = 3600.0     # how far back the base's deaf spans are kept (a silence longer than this counts whole)


@dataclasses.dataclass(frozen=True)
class Decision:
    """One step's outcome: who the goal set is for, and what changed at this step."""
    live: tuple[int, ...]           # robots the goal set is for now
    lost: tuple[int, ...]           # robots lost now (out of the goal set once a re-plan is made)
    heard: int                      # robots heard at this step
    seen: int                       # robots seen at least once
    deaf: bool                      # the base hears fewer than half of the robots seen: nothing changes
    replan: bool                    # the goal set changed at this step: re-plan for len(live) robots
    newly_lost: tuple[int, ...] = ()
    back: tuple[int, ...] = ()
    deaf_began: bool = False
    deaf_ended: bool = False
    wait_s: float = 0.0             # > 0: a re-plan is due but waits this long (rule 5)
    heard_poses: int = 0            # robots whose pose arrived within heard_within (the tracker's word) ...
    heard_offsets: int = 0          # ... and whose offset did (the robot's own)


class ReplanRules:
    """The rules of the module docstring for K robots, on one clock chosen by the caller."""

    def __init__(self, robots: int, loss_timeout: float, return_time: float = 2.0, replan_interval: float = 10.0,
                 heard_within: float = 1.0):
        self.loss_timeout, self.return_time = float(loss_timeout), float(return_time)
        self.replan_interval, self.heard_within = float(replan_interval), float(heard_within)
        self.deaf = False
        self.deaf_spans: list[list] = []           # [start, end or None (deaf now)] of the base's deaf spans
        self.last_step: float | None = None        # t of the step before (a longer gap: the base fell behind)
        self.heard_since: list[float | None] = []  # per robot: since when heard without a break
        self.losses: list[int] = []
        self.lost: set[int] = set()
        self.live: tuple[int, ...] = ()
        self.replans: list[float] = []             # times of the re-plans (goal-set changes) made
        self.resize(robots)

    def resize(self, robots: int) -> None:
        """K changed: new robots start live and unseen; robots beyond K are forgotten; the goal set is
        for all K (the next prompt's)."""
        if robots < 0:
            raise ValueError(f"robots must be >= 0, got {robots!r}")
        grow = max(0, robots - len(self.heard_since))
        self.heard_since = self.heard_since[:robots] + [None] * grow
        self.losses = self.losses[:robots] + [0] * grow
        self.lost = {i for i in self.lost if i < robots}
        self.live = tuple(i for i in range(robots) if i not in self.lost)

    @property
    def robots(self) -> int:
        return len(self.heard_since)

    def enabled(self) -> bool:
        return self.loss_timeout > 0 and math.isfinite(self.loss_timeout)

    def return_wait(self, i: int) -> float:
        """s robot i must be heard without a break to count again (rule 4)."""
        return min(RETURN_CAP_S, self.return_time * 2 ** max(0, self.losses[i] - 1))

    def interval(self, t: float) -> float:
        """s that must pass after the last re-plan before the next (rule 5)."""
        recent = sum(1 for r in self.replans if t - r < BACKOFF_WINDOW_S)
        return self.replan_interval * min(BACKOFF_CAP, 2 ** max(0, recent - 1))

    def deaf_time(self, since: float, t: float) -> float:
        """s in [since, t] during which the base was deaf."""
        return sum(max(0.0, min(t, t if end is None else end) - max(since, start)) for start, end in self.deaf_spans)

    def restart(self) -> None:
        """Rule 6: forget every robot's timing, losses and the re-plans made; the goal set stays as published
        (self.live) until the next step re-plans it for every robot."""
        k = self.robots
        self.deaf, self.deaf_spans, self.last_step, self.replans = False, [], None, []
        self.heard_since, self.losses, self.lost = [None] * k, [0] * k, set()

    def step(self, t: float, pose_time, offset_time) -> Decision:
        """The rules at time t, given each robot's last pose and offset arrival times (None: never), on the
        clock of t (after a restart, only times from the new run)."""
        if self.last_step is not None and t < self.last_step:
            self.restart()
        k = self.robots
        if self.last_step is not None and not self.deaf and t - self.last_step > self.heard_within:
            # the base fell behind itself (rule 3): the gap beyond heard_within is its own, as if deaf
            self.deaf_spans.append([self.last_step + self.heard_within, t])
        self.last_step = t
        silent_since = [None if p is None or o is None else min(p, o) for p, o in zip(pose_time, offset_time)]
        silent_since += [None] * (k - len(silent_since))
        seen = [i for i in range(k) if silent_since[i] is not None]
        heard = [i for i in seen if t - silent_since[i] <= self.heard_within]
        heard_poses, heard_offsets = (sum(1 for x in times if x is not None and t - x <= self.heard_within)
                                      for times in (pose_time, offset_time))
        is_heard = [False] * k
        for i in heard:
            is_heard[i] = True
        for i in range(k):
            if not is_heard[i]:
                self.heard_since[i] = None
            elif self.heard_since[i] is None:
                self.heard_since[i] = t
        deaf = bool(seen) and len(heard) < QUORUM * len(seen)
        deaf_began, deaf_ended = deaf and not self.deaf, self.deaf and not deaf
        self.deaf = deaf
        if deaf_began:
            self.deaf_spans.append([t, None])
        elif deaf_ended:
            self.deaf_spans[-1][1] = t
        # a span matters while it ends after the silence of a robot not lost began (the others' is not timed)
        oldest = min((silent_since[i] for i in seen if i not in self.lost), default=t)
        self.deaf_spans = [s for s in self.deaf_spans if s[1] is None or (t - s[1] < DEAF_KEPT_S and s[1] > oldest)]
        newly_lost, back = [], []
        if not deaf and self.enabled():
            for i in seen:
                if i not in self.lost:
                    since = silent_since[i]
                    quiet = t - since - self.deaf_time(since, t) if t - since > self.loss_timeout else 0.0
                    if quiet > self.loss_timeout:   # silent for longer than the timeout while the base heard
                        self.lost.add(i)
                        self.losses[i] += 1
                        newly_lost.append(i)
                elif self.heard_since[i] is not None and t - self.heard_since[i] >= self.return_wait(i):
                    self.lost.discard(i)
                    back.append(i)
        elif not self.enabled() and self.lost:   # loss_timeout set to 0: every robot counts again
            back = sorted(self.lost)
            self.lost.clear()
        wanted = tuple(i for i in range(k) if i not in self.lost)
        replan, wait = False, 0.0
        if wanted != self.live and not deaf:
            due = self.replans[-1] + self.interval(t) if self.replans else t
            if t >= due:
                self.live, replan = wanted, True
                self.replans = [r for r in self.replans if t - r < BACKOFF_WINDOW_S] + [t]
            else:
                wait = due - t
        return Decision(self.live, tuple(sorted(self.lost)), len(heard), len(seen), deaf, replan,
                        tuple(newly_lost), tuple(back), deaf_began, deaf_ended, wait, heard_poses, heard_offsets)


def describe(d: Decision, robots: int, loss_timeout: float, heard_within: float) -> str:
    """The status line of a decision ('' when every robot is live and heard)."""
    parts = []
    if d.deaf:
        parts.append(f"the base hears {d.heard} of {d.seen} robots (within {heard_within:g} s; the poses of "
                     f"{d.heard_poses}, the offsets of {d.heard_offsets}): its own link or tracking is down, not "
                     f"the robots; the goals stay for {len(d.live)} robots")
    if d.lost:
        names = ", ".join(f"robot_{i}" for i in d.lost)
        parts.append(f"{names} lost (no pose or offset for > {loss_timeout:g} s while the others were heard)")
    if len(d.live) < robots and not d.deaf:
        parts.append(f"shape re-planned for {len(d.live)} of {robots} robots")
    if d.wait_s > 0:
        parts.append(f"next re-plan (for {robots - len(d.lost)} robots) in {d.wait_s:.0f} s")
    return "; ".join(parts)
