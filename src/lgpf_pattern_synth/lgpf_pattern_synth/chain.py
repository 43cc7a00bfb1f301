"""Stepping through a chain of goal sets: the next set is due once the completion rate has
stayed at or above a threshold for a hold time (ROS-free, so the rule is unit-testable)."""
import struct


def as_float32(value: float) -> float:
    """value rounded to a float32, as it travels in std_msgs/Float32."""
    return struct.unpack("f", struct.pack("f", float(value)))[0]


class FormationHold:
    """Says when one goal set is formed: completion at or above threshold for hold_time.

    Completion and threshold are compared as float32, the type of /lgpf/completion (9 of 10 goals
    arrives as 0.89999998, which must count for a threshold of 0.9).
    A completion report only counts once the set is armed: after a report below the threshold
    (the robots saw the new goals), or rearm_after seconds after the set was published (two
    identical consecutive shapes never drop below it). This stops a stale report about the
    previous set, still in flight when the new one is published, from counting for it.
    """

    def __init__(self, threshold=0.95, hold_time=1.0, rearm_after=None):
        self.threshold = float(threshold)
        self.hold_time = float(hold_time)
        self.rearm_after = float(rearm_after) if rearm_after is not None else 3.0 * self.hold_time + 1.0
        self.published_at = None
        self.armed = False
        self.above_since = None

    def reset(self, now):
        """A new goal set was published at now."""
        self.published_at = now
        self.armed = False
        self.above_since = None

    def update(self, value, now) -> bool:
        """Feed one completion report; True once the set is formed (and for every report after
        it while completion stays up)."""
        if self.published_at is None:
            return False
        below = as_float32(value) < as_float32(self.threshold)
        if not self.armed:
            if below or now - self.published_at >= self.rearm_after:
                self.armed = True
            else:
                return False
        if below:
            self.above_since = None
            return False
        if self.above_since is None:
            self.above_since = now
        return now - self.above_since >= self.hold_time


class ChainSequencer:
    """Holds the goal sets of one prompt and says when to move to the next one (FormationHold)."""

    def __init__(self, threshold=0.95, hold_time=1.0, rearm_after=None):
        self.hold = FormationHold(threshold, hold_time, rearm_after)
        self.goal_sets = []
        self.prompts = []
        self.index = -1

    @property
    def threshold(self):
        return self.hold.threshold

    @threshold.setter
    def threshold(self, value):
        self.hold.threshold = float(value)

    @property
    def hold_time(self):
        return self.hold.hold_time

    @hold_time.setter
    def hold_time(self, value):
        self.hold.hold_time = float(value)

    @property
    def current(self):
        return self.goal_sets[self.index] if 0 <= self.index < len(self.goal_sets) else None

    @property
    def has_next(self):
        return self.index + 1 < len(self.goal_sets)

    def start(self, goal_sets, prompts, now):
        """A new chain; returns the first goal set (to publish now)."""
        self.goal_sets = list(goal_sets)
        self.prompts = list(prompts)
        self.index = 0
        self.hold.reset(now)
        return self.current

    def on_completion(self, value, now):
        """Feed one completion report; returns the next goal set when it is due, else None."""
        if not self.has_next or not self.hold.update(value, now):
            return None
        self.index += 1
        self.hold.reset(now)
        return self.current
