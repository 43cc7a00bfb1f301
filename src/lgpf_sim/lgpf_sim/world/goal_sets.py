"""Which goals of a received goal set the robots can use, and why a set is refused.

A goal set arrives over /lgpf/goals from anyone. Goals that are not finite or lie outside the arena
are left out (no robot can stand on them); a set with no usable goal, or with two goals closer than
2R (no two robots can hold both, so completion would count one robot twice), is refused and the
previous goals stay in force. The sim node and the bridge both apply this one rule.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class GoalSetCheck:
    goals: np.ndarray
    """[G, 2] the usable goals (empty when refused)."""
    problem: str = ""
    """What was wrong ('' when every goal was usable)."""
    refused: bool = False
    """True: nothing of the set may be followed; keep the previous goals."""

    def log_line(self, received: int, kept: int) -> str:
        """What a node logs on a goal set of `received` goals (a warning when problem is set); kept: the
        goals followed after it."""
        if self.refused:
            return f"goal set of {received} refused, keeping the previous {kept} goals: {self.problem}"
        return f"following {kept} goals" + (f"; {self.problem}" if self.problem else "")

    def log(self, logger, received: int, kept: int) -> None:
        """log_line on a node's logger: a warning when problem is set, else information."""
        line = self.log_line(received, kept)
        if self.problem:   # two call sites: rclpy keeps one severity per call site
            logger.warn(line)
        else:
            logger.info(line)


def goal_count_warning(goals: int, robots: int) -> str:
    """'' or the warning for a goal set of another size than the swarm (completion is then the share of
    goals covered: below 1 with more goals than robots)."""
    if goals and goals != robots:
        return f"{goals} goals for {robots} robots: completion is the share of goals covered"
    return ""


def check_goal_set(goals, half_width: float, radius: float) -> GoalSetCheck:
    g = np.asarray(goals, dtype=np.float64).reshape(-1, 2)
    if len(g) == 0:
        return GoalSetCheck(g, "an empty goal set", refused=True)
    with np.errstate(invalid="ignore"):
        inside = np.all(np.isfinite(g), axis=1) & np.all(np.abs(g) <= half_width, axis=1)
    usable = g[inside]
    problem = ""
    if not inside.all():
        problem = (f"{int((~inside).sum())} of {len(g)} goals are not finite or lie outside the arena "
                   f"(|x|, |y| <= {half_width:g})")
    if len(usable) == 0:
        return GoalSetCheck(usable[:0], problem + "; no usable goal", refused=True)
    pairs = cKDTree(usable).query_pairs(2 * radius * (1 - 1e-12), output_type="ndarray")
    if len(pairs):
        i, j = pairs[0]
        gap = float(np.linalg.norm(usable[i] - usable[j]))
        close = (f"{len(pairs)} pair{'s' * (len(pairs) > 1)} of goals closer than 2R = {2 * radius:g} "
                 f"(goals {i} and {j} are {gap:.3g} apart): no two robots can hold both")
        return GoalSetCheck(usable[:0], f"{problem}; {close}" if problem else close, refused=True)
    return GoalSetCheck(usable, problem)
