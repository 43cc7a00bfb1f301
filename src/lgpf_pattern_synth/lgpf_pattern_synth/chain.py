"""Stepping through a chain of goal sets: the next set is due once the completion rate has
stayed at or above a threshold for a hold time (ROS-free, so the rule is unit-testable)."""


class ChainSequencer:
    """Holds the goal sets of one prompt and says when to move to the next one.

    A completion report only counts once the current set is armed: after a report below the
    threshold (the robots saw the new goals), or rearm_after seconds after the set was published
    (two identical consecutive shapes never drop below it). This stops a stale report about the
    previous set from skipping the next one.
    """

    def __init__(self, threshold=0.95, hold_time=1.0, rearm_after=None):
        self.threshold = float(threshold)
        self.hold_time = float(hold_time)
        self.rearm_after = float(rearm_after) if rearm_after is not None else 3.0 * self.hold_time + 1.0
        self.goal_sets = []
        self.prompts = []
        self.index = -1
        self._published_at = None
        self._armed = False
        self._above_since = None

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
        self._mark_published(now)
        return self.current

    def _mark_published(self, now):
        self._published_at = now
        self._armed = False
        self._above_since = None

    def on_completion(self, value, now):
        """Feed one completion report; returns the next goal set when it is due, else None."""
        if not self.has_next or self._published_at is None:
            return None
        if not self._armed:
            if value < self.threshold or now - self._published_at >= self.rearm_after:
                self._armed = True
            else:
                return None
        if value < self.threshold:
            self._above_since = None
            return None
        if self._above_since is None:
            self._above_since = now
        if now - self._above_since >= self.hold_time:
            self.index += 1
            self._mark_published(now)
            return self.current
        return None
