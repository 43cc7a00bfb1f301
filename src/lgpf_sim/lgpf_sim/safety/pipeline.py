"""The one safety pipeline both back ends and the evaluation run: velocity offsets pass through the
finishing assist (robots stranded off every goal are pulled to the uncovered ones), then, with the shield,
the vacancy walk (seated robots step into enclosed empty goals, lgpf_sim.safety.vacancy), then the collision
shield (no pair closer than 2R). Either switch may be off; with both off the offsets pass unchanged. The
walk goes with the shield because it is the shield that keeps a free robot out of a seated crowd.

Two forms of the same composition: `team` for every robot at once (the sim node's SimWorld, lgpf-eval),
`robot` for one robot against the robots around it (the bridge, which answers one offset at a time).
"""
from __future__ import annotations

import numpy as np

from lgpf_sim.safety.assist import FinishingAssist
from lgpf_sim.safety.shield import SafetyShield
from lgpf_sim.safety.vacancy import VacancyWalk
from lgpf_sim.world.config import WorldConfig


class SafetyPipeline:
    """Assist, then (with the shield) the vacancy walk, then the shield. `shield` and `assist` may be replaced
    while it runs (a parameter change). walk: False leaves the vacancy walk out."""

    def __init__(self, shield: SafetyShield | None = None, assist: FinishingAssist | None = None, walk: bool = True):
        self.shield, self.assist, self.walk = shield, assist, bool(walk)
        self._walk: VacancyWalk | None = None

    def _walker(self) -> VacancyWalk | None:
        """The vacancy walk for the shield's world, while the shield is on and the walk not left out."""
        if self.shield is None or not self.walk:
            return None
        if self._walk is None or self._walk.cfg != self.shield.cfg:
            self._walk = VacancyWalk(self.shield.cfg)
        return self._walk

    @classmethod
    def build(cls, cfg: WorldConfig, shield: bool = False, assist: float | None = None,
              walk: bool = True) -> "SafetyPipeline":
        """From switches: the shield on or off, the assist off (None) or on with this patience (s), the
        vacancy walk with the shield or not."""
        return cls(SafetyShield(cfg) if shield else None,
                   None if assist is None else FinishingAssist(cfg, patience=assist), walk)

    @property
    def active(self) -> bool:
        return self.shield is not None or self.assist is not None

    def new_goals(self, now: float | None = None) -> None:
        """A new goal set arrived at now: the assist's patience and the walk's holds start again (the shield
        keeps no per-goal-set state)."""
        if self.assist is not None:
            self.assist.reset(now)
        if self._walk is not None:
            self._walk.reset(now)

    def team(self, pos, vel, goals, u, now: float, active=None) -> np.ndarray:
        """u [K, 2] for every robot. active: bool [K], robots whose policy steers them (the others may
        not be assisted and are obstacles that do not move for the shield); None: all."""
        if self.assist is not None:
            u = self.assist.apply(pos, vel, goals, u, now, active=active)
        walker = self._walker()
        if walker is not None:
            u = walker.apply(pos, vel, goals, u, now, active=active, busy=self._assisted(len(pos)),
                             reserved=self._assist_goals(len(pos)))
        if self.shield is not None:
            u = self.shield.filter(pos, vel, u, cooperative=active)
        return u

    def robot(self, n: int, pos, vel, goals, u_n, now: float, active) -> np.ndarray:
        """Robot n's offset u_n [2], over the robots pos/vel [M, 2] around it (n among them). active:
        bool [M] as in team; the shield sees a robot that is not active as standing still."""
        if self.assist is not None:
            rows = np.zeros_like(pos)
            rows[n] = u_n
            u_n = self.assist.apply(pos, vel, goals, rows, now, active=active)[n]
        walker = self._walker()
        if walker is not None:
            rows = np.zeros_like(pos)
            rows[n] = u_n
            u_n = walker.apply(pos, vel, goals, rows, now, active=active, busy=self._assisted(len(pos)),
                               reserved=self._assist_goals(len(pos)))[n]
        if self.shield is not None:
            others = np.arange(len(pos)) != n
            if others.any():
                cooperative = np.asarray(active, dtype=bool)[others]
                u_n = self.shield.filter_one(pos[n], vel[n], u_n, pos[others],
                                             np.where(cooperative[:, None], vel[others], 0.0), cooperative)
        return u_n

    def _assisted(self, k: int):
        """bool [k]: the robots the assist moves now (None without the assist)."""
        target = None if self.assist is None else self.assist.target
        return None if target is None or len(target) != k else target >= 0

    def _assist_goals(self, k: int):
        """The goals the assist moves robots to now (None without the assist)."""
        assisted = self._assisted(k)
        return None if assisted is None else self.assist.target[assisted]

    def stats(self) -> dict:
        """The stages' counters for diagnostics: shield_<name>, assist_<name>, walk_<name>."""
        out = {}
        if self._walker() is not None:
            out.update({f"walk_{k}": v for k, v in self._walk.stats.items()})
        if self.shield is not None:
            out.update({f"shield_{k}": v for k, v in self.shield.stats.items()})
        if self.assist is not None:
            out.update({f"assist_{k}": v for k, v in self.assist.stats.items()})
        return out
