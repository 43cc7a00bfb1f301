"""The simulated swarm that the sim node steps (ROS-free): holonomic MPE robots driven by velocity
offsets, or differential-drive robots driven by position targets (emulated position-control
firmware) or by cmd_vel, plus the running metrics of the current goal set.

A robot with no fresh command holds still: its command is older than ``command_timeout`` seconds of
simulated time (holonomic: u = 0 and v = 0; diff-drive: the target is dropped, wheels stop).
Holonomic mode passes the offsets through a lgpf_sim.safety.pipeline.SafetyPipeline (the finishing
assist, then the shield, either may be off; robots that hold still are not assisted and count as
non-cooperating obstacles for the shield).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lgpf_sim.safety.pipeline import SafetyPipeline
from lgpf_sim.world.assignment import UNPLANNED_AFTER
from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.diff_drive import DiffDriveParams, diff_drive_step, limit_wheel_speeds, position_target_command
from lgpf_sim.world.dynamics import mpe_step
from lgpf_sim.world.goal_sets import GoalSetCheck, check_goal_set
from lgpf_sim.world.metrics import FormationRecord, colliding_pairs, completion_rate
from lgpf_sim.world.observation import WorldObserver

DYNAMICS = ("holonomic", "diff_drive")
DRIVE_INPUTS = ("target_position", "cmd_vel")


@dataclass(frozen=True)
class DiffDriveConfig:
    """How the diff-drive mode runs the robots of lgpf_sim.world.diff_drive (world units, seconds)."""

    substep: float = 0.02
    """Integration step (also the /clock resolution of the diff-drive mode)."""
    drive_input: str = "target_position"
    """'target_position': robots drive themselves to /robot_<i>/target_position (position-control
    firmware, lgpf_sim.world.diff_drive.position_target_command); 'cmd_vel': robots follow /robot_<i>/cmd_vel."""
    robot: DiffDriveParams = DiffDriveParams()
    """Wheel base, wheel-speed limit and the firmware's follower gains."""

    def __post_init__(self):
        if not (isinstance(self.substep, (int, float)) and math.isfinite(self.substep) and self.substep > 0):
            raise ValueError(f"diff_drive.substep must be a positive number of seconds, got {self.substep!r}")
        if self.drive_input not in DRIVE_INPUTS:
            raise ValueError(f"diff_drive.drive_input must be one of {', '.join(DRIVE_INPUTS)}, "
                             f"got {self.drive_input!r}")


class SimWorld:
    """K simulated robots, their latest commands, the goals, and the metrics of the current goal set."""

    def __init__(self, cfg: WorldConfig, starts, dynamics: str = "holonomic", command_timeout: float = 0.25,
                 diff_drive: DiffDriveConfig | None = None, start_yaws=None, max_record_steps: int = 20000,
                 safety: SafetyPipeline | None = None):
        if dynamics not in DYNAMICS:
            raise ValueError(f"dynamics must be one of {', '.join(DYNAMICS)}, got {dynamics!r}")
        if not (command_timeout > 0):
            raise ValueError(f"command_timeout must be > 0 seconds, got {command_timeout!r}")
        starts = np.asarray(starts, dtype=np.float64)
        if starts.ndim != 2 or starts.shape[1] != 2 or len(starts) < 1:
            raise ValueError(f"start positions must be [K, 2] with K >= 1, got shape {starts.shape}")
        limit = cfg.half_width
        if np.any(np.abs(starts) > limit):
            raise ValueError(f"start positions must lie inside the arena |x|, |y| <= {limit}")
        self.cfg, self.dynamics, self.command_timeout = cfg, dynamics, float(command_timeout)
        self.observer = WorldObserver(cfg)   # sensed_memory: what each robot remembers, until new goals
        self.safety = safety or SafetyPipeline()
        self.dd = diff_drive or DiffDriveConfig()
        k = len(starts)
        self.pos = starts.copy()
        self.vel = np.zeros_like(self.pos)
        self.yaw = np.zeros(k) if start_yaws is None else np.asarray(start_yaws, dtype=np.float64).copy()
        self.time = 0.0
        self.steps = 0
        self.u = np.zeros((k, 2))                        # holonomic: latest velocity offsets
        self.command = np.zeros((k, 2))                  # diff-drive cmd_vel: (v, w)
        self.target = np.full((k, 2), np.nan)            # diff-drive position targets
        self.command_time = np.full(k, -np.inf)
        self.fresh_fraction = 0.0
        self.robot_steps = 0        # holonomic, with goals: robot-steps that wanted a command ...
        self.missed_cycles = 0      # ... and those whose latest command was older than one step
        self._observed = False      # observations went out after the last step (it had goals)
        self.goals = np.zeros((0, 2))
        self.goals_time = 0.0
        self.first_goals_time: float | None = None   # when the first goal set came (silent: a robot never heard)
        self.goal_problem = ""      # what was wrong with the last goal set received ('' when nothing)
        self.max_record_steps = max_record_steps
        self._reset_record()

    @property
    def num_robots(self) -> int:
        return len(self.pos)

    @property
    def step_dt(self) -> float:
        """Simulated seconds per call of step()."""
        return self.cfg.dt if self.dynamics == "holonomic" else self.dd.substep

    # ---- commands -----------------------------------------------------------------------------
    def set_offset(self, i: int, u) -> None:
        """Holonomic mode: robot i's velocity offset (clipped to [-1, 1]^2)."""
        if len(u) != 2:
            return
        x, y = float(u[0]), float(u[1])
        if math.isfinite(x) and math.isfinite(y):
            self.u[i] = (min(1.0, max(-1.0, x)), min(1.0, max(-1.0, y)))
            self.command_time[i] = self.time

    def set_target(self, i: int, xy) -> None:
        """Diff-drive mode: robot i's position target."""
        xy = np.asarray(xy, dtype=np.float64)
        if xy.shape == (2,) and np.all(np.isfinite(xy)):
            self.target[i] = xy
            self.command_time[i] = self.time

    def set_cmd_vel(self, i: int, linear: float, angular: float) -> None:
        """Diff-drive mode: robot i's forward speed and turn rate."""
        if math.isfinite(linear) and math.isfinite(angular):
            self.command[i] = (linear, angular)
            self.command_time[i] = self.time

    def set_goals(self, goals) -> GoalSetCheck:
        """A new goal set, checked by lgpf_sim.world.goal_sets (unusable goals left out, a set no swarm can
        hold refused: the previous goals stay); the metrics start again from the current state when it
        is taken. Returns the check (goal_problem keeps what was wrong)."""
        check = check_goal_set(goals, self.cfg.half_width, self.cfg.radius)
        self.goal_problem = check.problem
        if check.refused:
            return check
        self.goals = check.goals
        self.goals_time = self.time
        if self.first_goals_time is None:
            self.first_goals_time = self.time
        self.safety.new_goals(self.time)
        self._reset_record()
        return check

    # ---- stepping -----------------------------------------------------------------------------
    def answered(self) -> np.ndarray:
        """bool [K]: robots whose command arrived after the last step (an answer to its observation)."""
        return self.command_time >= self.time

    def fresh(self) -> np.ndarray:
        """bool [K]: robots whose latest command is not older than command_timeout."""
        return self.time - self.command_time <= self.command_timeout + 1e-9

    def silent(self, grace: float = 1.0) -> np.ndarray:
        """Indices of robots that have sent no command for max(grace, command_timeout) seconds while
        there were goals to follow (a dead or stuck policy; they hold still): since their last command, or for
        a robot that never sent one, since the first goals came (a new goal set does not make a dead robot live)."""
        if len(self.goals) == 0:
            return np.zeros(0, int)
        since = np.where(np.isfinite(self.command_time), self.command_time, self.first_goals_time)
        return np.flatnonzero(self.time - since > max(grace, self.command_timeout))

    def step(self) -> None:
        fresh = self.fresh()
        self.fresh_fraction = float(fresh.mean())
        if self.dynamics == "holonomic" and len(self.goals) and self._observed:
            # the policy answers each step's observation before the next step, or misses a cycle
            # (the first step of the first goal set has had no observation to answer)
            self.robot_steps += self.num_robots
            self.missed_cycles += int(np.count_nonzero(self.time - self.command_time > 0.5 * self.step_dt))
        if self.dynamics == "holonomic":
            u = np.where(fresh[:, None], self.u, 0.0)
            vel = np.where(fresh[:, None], self.vel, 0.0)      # holds still, not coasting
            u = self.safety.team(self.pos, vel, self.goals, u, self.time, active=fresh)
            self.pos, self.vel = mpe_step(self.pos, vel, u, self.cfg)
            self.vel = np.where(fresh[:, None], self.vel, 0.0)
        else:
            dd = self.dd
            linear, angular = np.zeros(self.num_robots), np.zeros(self.num_robots)
            active = fresh & np.all(np.isfinite(self.target), axis=1)
            pose = np.column_stack([self.pos, self.yaw])
            if dd.drive_input == "cmd_vel":
                linear, angular = limit_wheel_speeds(np.where(fresh, self.command[:, 0], 0.0),
                                                     np.where(fresh, self.command[:, 1], 0.0), dd.robot)
            elif active.any():
                v, w = position_target_command(pose[active], self.target[active], dd.robot)
                linear[active], angular[active] = v, w
            new_pose = diff_drive_step(pose, linear, angular, dd.substep)
            self.vel = (new_pose[:, :2] - self.pos) / dd.substep
            self.pos, self.yaw = new_pose[:, :2], new_pose[:, 2]
        # robots stay in the arena (a wall, as the real arena has)
        self.pos = np.clip(self.pos, -self.cfg.half_width, self.cfg.half_width)
        self.time = round(self.time + self.step_dt, 9)
        self.steps += 1
        if self.steps % max(1, round(self.cfg.dt / self.step_dt)) == 0:
            self._record()
        self._observed = bool(len(self.goals))

    # ---- outputs ------------------------------------------------------------------------------
    def observations(self) -> np.ndarray:
        """[K, D] observations (lgpf_sim.world.observation.WorldObserver: the kind cfg.observation names); the
        neighbourhood assignment plans no goal for a robot silent for UNPLANNED_AFTER (a dead or stuck policy:
        an obstacle)."""
        planned = np.ones(self.num_robots, dtype=bool)
        planned[self.silent(grace=UNPLANNED_AFTER)] = False
        return np.asarray(self.observer.observe(self.pos, self.vel, self.goals, members=planned), dtype=np.float32)

    def completion(self) -> float | None:
        if len(self.goals) == 0:
            return None
        return completion_rate(self.pos, self.goals, self.cfg.radius)

    def colliding_pairs(self) -> np.ndarray:
        """[n, 2] index pairs of robots closer than 2R now."""
        return colliding_pairs(self.pos, self.cfg.radius)

    def _reset_record(self) -> None:
        self.record = FormationRecord(self.goals, self.cfg.radius, self.max_record_steps)

    def _record(self) -> None:
        """One metrics step every cfg.dt of simulated time (so metrics count steps as in training)."""
        if len(self.goals):
            self.record.add(self.pos)

    def metrics(self) -> dict:
        """The DESIGN.md metrics of the current goal set so far ({} before goals arrive), with completion
        of the robots as they stand now (a diff-drive world records one step per cfg.dt)."""
        m = self.record.summary()
        if m:
            m["completion"] = self.completion()
        return m
