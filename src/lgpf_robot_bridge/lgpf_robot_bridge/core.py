"""ROS-free core of the robot bridge: the paper's sim-to-real alignment (IV-E) for K robots.

velocity offset u (policy) x gain -> position target relative to the tracked pose; after
``halt_after`` seconds (0.1 s in the paper) the robot is halted. Two outputs: position targets for
position-controlled robots, or unicycle velocity commands (cmd_vel) that drive a velocity-controlled
differential-drive base to the target and are zeroed after ``halt_after``. A watchdog halts a robot
whose commands or poses go stale. Observations for the policy are built from the tracked poses with
``lgpf_sim.world.observation.observe`` (the one observation function of the project).

All times are seconds on one clock chosen by the caller (the node passes its ROS clock).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from lgpf_sim.safety.assist import FinishingAssist
from lgpf_sim.safety.pipeline import SafetyPipeline
from lgpf_sim.safety.shield import SafetyShield
from lgpf_sim.world.assignment import UNPLANNED_AFTER, UNPLANNED_RETURN
from lgpf_sim.world.config import ROBOTS, WorldConfig, deployed_world
from lgpf_sim.world.goal_sets import GoalSetCheck, check_goal_set
from lgpf_sim.world.metrics import completion_rate
from lgpf_sim.world.observation import WorldObserver, world_obs_dim

from lgpf_robot_bridge.follower import Follower, FollowerConfig

MODES = ("target_position", "cmd_vel")
FOLLOWER = FollowerConfig()   # a TurtleBot-class base
STANDING_DRIFT = 0.03
"""m: a robot this bridge does not drive stands still, for the follower's escape, while its settled position
(its poses smoothed over SETTLE_TIME) stays within this of where it settled, for STANDING_TIME; the finite-
difference speed of poses with 1 cm noise is too noisy to tell a standing robot from a slow one."""
STANDING_TIME = 1.0
"""s: how long a robot's settled position stays put before it counts as standing."""
SETTLE_TIME = 0.3
"""s: the time constant of the settled position's exponential smoothing of the tracked poses."""
GOAL_HOLD_CLEARANCE = 3.0
"""A robot held on a goal is let go while a robot held on none is closer than this many radii (3R: the
closest two goals may lie, so two robots held on neighbouring goals keep each other held)."""


@dataclass(frozen=True)
class BridgeConfig:
    """Parameters of the bridge (ROS parameters of the same names in config/bridge.yaml)."""

    robots: int = ROBOTS
    """Robots robot_0 .. robot_<robots-1>."""
    robot_id: int = -1
    """-1: drive every robot (one bridge for the swarm); i >= 0: one-robot mode, the bridge of robot_<i>
    alone, running on that robot's host: it tracks every robot (obstacles, the observation) but
    commands, watches and observes robot i only."""
    mode: str = "target_position"
    """'target_position' (position-controlled robots) or 'cmd_vel' (velocity-controlled bases)."""
    gain: float = 0.2
    """World units of position offset per unit of velocity offset (the paper's constant factor)."""
    halt_after: float = 0.1
    """Seconds a robot moves towards a new target before it is halted (0 disables the halt)."""
    command_timeout: float = 0.5
    """A robot whose last velocity offset is older than this is halted by the watchdog."""
    pose_timeout: float = 0.5
    """A robot whose last tracked pose is older than this is halted and gets no observation."""
    world: WorldConfig | None = None
    """The swarm's world: the arena [-half_width, half_width]^2 in frame_id (m; REP 103: x, y on the floor),
    the robot radius R (a goal is covered within R, robots collide closer than 2R) and the observation the
    policies get (k_nearest, observation, sensing_radius). None: the deployed world for `robots`."""
    clip_to_arena: bool = True
    """Keep targets inside the arena (|x|, |y| <= half_width - radius)."""
    velocity_smoothing: float = 0.5
    """Weight of the newest finite-difference velocity in the tracked velocity (1 = no smoothing)."""
    # cmd_vel mode: the robot's geometry, its limits and the follower (lgpf_robot_bridge.follower)
    wheel_base: float = FOLLOWER.wheel_base
    """m between the wheels (TurtleBot3 Burger: 0.16)."""
    max_wheel_speed: float = FOLLOWER.max_wheel_speed
    """m/s: largest rim speed commanded to either wheel (TurtleBot3 Burger: 0.22)."""
    max_wheel_accel: float = FOLLOWER.max_wheel_accel
    """m/s^2: largest change of either wheel's rim speed per second; halts ramp down at this rate too
    (only the watchdog stops at once)."""
    linear_gain: float = FOLLOWER.linear_gain
    """1/s: forward speed per metre to the target. Half the simulated firmware's 1/dt: this follower
    steers on tracked poses (motion capture, 20 Hz in the sim), not on the robot's own odometry, which
    lag (lgpf_robot_bridge README: the measurements)."""
    angular_gain: float = FOLLOWER.angular_gain
    """1/s: turn rate per radian of heading error."""
    heading_tolerance: float = FOLLOWER.heading_tolerance
    """rad: heading error above which the robot stops driving and turns on the spot."""
    heading_resume: float = FOLLOWER.heading_resume
    """rad: heading error below which a robot turning on the spot drives again (<= heading_tolerance)."""
    arrive_tolerance: float = FOLLOWER.arrive_tolerance
    """m: a robot this close to its target is seated and held still."""
    depart_tolerance: float = FOLLOWER.depart_tolerance
    """m: a seated robot moves again only for a target farther than this (>= arrive_tolerance)."""
    clearance: float = FOLLOWER.clearance
    """m (cmd_vel mode; 0 = off): the follower's clearance brake keeps this gap beyond contact (2R) to every
    tracked robot: its forward speed toward one is capped so that it stops within its half of the gap left
    (lgpf_robot_bridge.follower). The cmd_vel mode's collision layer, on by default: a diff-drive base cannot
    sidestep a robot driving at it, as the policy's avoidance, learned on holonomic robots, expects."""
    goal_hold: float = 0.1
    """m (cmd_vel mode; 0 = off): a robot this close to a goal, the goal's nearest robot, is held still
    there until new goals (released beyond 1.6x, out of pose noise's reach); the policy's offsets to it are
    not followed (a diff-drive base would turn on the spot for them)."""
    goal_release: float = 0.8
    """cmd_vel mode (0 = never): a robot held on its goal whose policy's offset is at least this long (|u|; 1 is
    full speed) is let go and follows its policy off that goal, not held on it again until it has left it or new
    goals come. An assigning actor (sensed/5) moves a seated robot on to another goal so that a neighbour can take
    its own: held, the pair would wait for each other. Above the dithering a policy gives a seated robot (0.7
    in the tests), which the hold is for."""
    shield: bool = False
    """Filter each velocity offset through lgpf_sim.safety.shield.SafetyShield against the tracked robots.
    A position-controlled robot moves at most gain * u towards its target before the halt: the shield
    models it as that single integrator (MPE with damping -> 1, gain = sensitivity dt^2 / mass), so a
    robot never moves more than its share of the gap to any neighbour; robots whose commands or poses
    are stale count as obstacles that do not move."""
    assist: bool = False
    """Pass each offset through lgpf_sim.safety.assist.FinishingAssist over the tracked robots (before the
    shield): a robot off every goal for assist_patience seconds is pulled to an uncovered goal; the
    others' offsets pass unchanged. Off by default: the shipped actor forms alone behind the bridge in
    both modes (lgpf_robot_bridge README: the measurements)."""
    assist_patience: float = 10.0
    """s off every goal before the assist takes a robot (0: at once)."""

    def __post_init__(self):
        if not (isinstance(self.robots, int) and not isinstance(self.robots, bool) and self.robots >= 1):
            raise ValueError(f"robots must be an integer >= 1, got {self.robots!r}")
        if self.world is None:   # frozen dataclass: the default world is the one of its robots
            object.__setattr__(self, "world", deployed_world(self.robots))
        if not (isinstance(self.robot_id, int) and -1 <= self.robot_id < self.robots):
            raise ValueError(f"robot_id must be -1 (every robot) or one of 0 .. {self.robots - 1}, "
                             f"got {self.robot_id!r}")
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        if not isinstance(self.world, WorldConfig):
            raise ValueError(f"world must be a lgpf_sim.world.config.WorldConfig, got {self.world!r}")
        for name in ("gain", "command_timeout", "pose_timeout"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive finite number, got {value!r}")
        if not (isinstance(self.halt_after, (int, float)) and math.isfinite(self.halt_after)
                and self.halt_after >= 0):
            raise ValueError(f"halt_after must be >= 0 seconds (0 disables the halt), got {self.halt_after!r}")
        if not (0.0 < self.velocity_smoothing <= 1.0):
            raise ValueError(f"velocity_smoothing must lie in (0, 1], got {self.velocity_smoothing!r}")
        if not (isinstance(self.goal_hold, (int, float)) and math.isfinite(self.goal_hold) and self.goal_hold >= 0):
            raise ValueError(f"goal_hold must be >= 0 m (0 = off), got {self.goal_hold!r}")
        if not (isinstance(self.goal_release, (int, float)) and math.isfinite(self.goal_release)
                and self.goal_release >= 0):
            raise ValueError(f"goal_release must be >= 0 (0 = never), got {self.goal_release!r}")
        if not (isinstance(self.assist_patience, (int, float)) and math.isfinite(self.assist_patience)
                and self.assist_patience >= 0):
            raise ValueError(f"assist_patience must be >= 0 seconds, got {self.assist_patience!r}")
        self.follower()  # validates the cmd_vel parameters

    def follower(self) -> FollowerConfig:
        """The cmd_vel mode's follower (lgpf_robot_bridge.follower), checked."""
        return FollowerConfig(**{f.name: getattr(self, f.name) for f in fields(FollowerConfig)})


@dataclass(frozen=True)
class TargetCommand:
    """A position target for one robot (a halt is a target at the robot's tracked position)."""
    robot: int
    x: float
    y: float
    halt: bool = False
    reason: str = ""


@dataclass(frozen=True)
class VelocityCommand:
    """A unicycle command (forward speed m/s, turn rate rad/s) for one robot. halt: the command that
    starts a halt (halt_after's: the first step of a ramp down at max_wheel_accel, the zero twist
    follows; the watchdog's: a zero twist at once)."""
    robot: int
    linear: float
    angular: float
    halt: bool = False
    reason: str = ""


def pose_time(stamp: float, arrival: float, tolerance: float) -> tuple[float, bool]:
    """(when a pose was taken, whether its stamp said so): the stamp where it lies within `tolerance` s
    of the bridge's clock at arrival (the tracker shares the clock: sim time, or hosts kept in step by
    NTP/PTP), no later than the arrival (a stamp a little ahead is a skew, not a pose from the future);
    the arrival otherwise (no stamp, another clock, or tolerance 0)."""
    if tolerance > 0 and stamp > 0 and abs(arrival - stamp) <= tolerance:
        return min(stamp, arrival), True
    return arrival, False


def velocity_offset_to_target(position, offset, gain: float, half_width: float | None = None,
                              radius: float = 0.0) -> np.ndarray:
    """Position target = tracked position + gain * u, clipped to the arena when half_width is given."""
    target = np.asarray(position, dtype=float)[:2] + gain * np.asarray(offset, dtype=float)[:2]
    if half_width is not None:
        limit = half_width - radius
        target = np.clip(target, -limit, limit)
    return target


@dataclass
class _Robot:
    position: np.ndarray | None = None      # tracked (x, y)
    yaw: float = 0.0
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(2))
    pose_time: float | None = None
    offset_time: float | None = None
    back_since: float | None = None          # heard again after UNPLANNED_AFTER of silence, since then
    target: np.ndarray | None = None
    target_time: float | None = None
    moving: bool = False                      # between a new target and its halt
    stale: str = ""                          # why the watchdog halted it ('' when healthy)
    follower: Follower | None = None         # cmd_vel mode: its wheel speeds, seated, turning
    held_goal: int | None = None             # cmd_vel mode: the goal it is held on (goal_hold)
    released_goal: int | None = None         # cmd_vel mode: the goal its policy's offset took it off (goal_release)
    settled: np.ndarray | None = None        # its poses smoothed over SETTLE_TIME
    still_at: np.ndarray | None = None       # where its settled position last came to rest ...
    still_since: float | None = None         # ... and since when (it has not drifted STANDING_DRIFT from there)


class BridgeCore:
    """Per-robot state of the bridge; the node feeds it messages and publishes what it returns."""

    def __init__(self, cfg: BridgeConfig):
        self.robots = [_Robot() for _ in range(cfg.robots)]
        self.goals = np.zeros((0, 2))
        self.goal_problem = ""
        self.halts = 0
        self.watchdog_halts = 0
        self.dropped_offsets = 0
        self.reordered_poses = 0
        self.safety = SafetyPipeline()
        self.cfg = None
        self.reconfigure(cfg)

    def reconfigure(self, cfg: BridgeConfig) -> None:
        """New parameters for the same robots (their tracked state is kept)."""
        if self.cfg is not None and (cfg.robots, cfg.robot_id) != (self.cfg.robots, self.cfg.robot_id):
            raise ValueError("robots and robot_id cannot change while the bridge runs")
        old, self.cfg = self.cfg, cfg
        world = cfg.world
        if old is None or world != self.world:
            # a new observer forgets what sensed_memory remembered; a parameter change that leaves the
            # observation's world as it was (gain, shield, watchdog, ...) keeps the memory
            self.world, self.observer = world, WorldObserver(world)
        follower = cfg.follower()
        for r in self.robots:   # new limits and gains; each keeps its wheel speeds and deadband states
            if r.follower is None:
                r.follower = Follower(follower)
            r.follower.cfg = follower
        safety = self.safety
        if not cfg.shield:
            safety.shield = None
        elif safety.shield is None or (old.gain, old.world.half_width) != (cfg.gain, world.half_width):
            step = 0.1  # the shield's result does not depend on it when damping -> 1
            safety.shield = SafetyShield(WorldConfig(half_width=world.half_width, radius=world.radius,
                                                   k_nearest=world.k_nearest, dt=step, damping=1.0 - 1e-9,
                                                   sensitivity=cfg.gain / step ** 2))
        if not cfg.assist:
            safety.assist = None
        elif safety.assist is None or old.assist_patience != cfg.assist_patience:
            safety.assist = FinishingAssist(WorldConfig(half_width=world.half_width, radius=world.radius),
                                          patience=cfg.assist_patience)

    # ---- inputs -------------------------------------------------------------------------------
    def _robot(self, i: int) -> _Robot:
        if not 0 <= i < len(self.robots):
            raise IndexError(f"robot {i} is not one of robot_0 .. robot_{len(self.robots) - 1}")
        return self.robots[i]

    def drives(self, i: int) -> bool:
        """True for the robots this bridge commands (all, or robot_id alone in one-robot mode)."""
        return self.cfg.robot_id < 0 or i == self.cfg.robot_id

    @property
    def driven(self) -> list[int]:
        return [i for i in range(len(self.robots)) if self.drives(i)]

    def on_pose(self, i: int, t: float, x: float, y: float, yaw: float = 0.0) -> bool:
        """A tracked pose (motion capture or the simulator) of robot i, taken at time t (its stamp, or its
        arrival where the stamp's clock is not the bridge's: pose_time). False when it is dropped: a
        tracking glitch (non-finite, or far outside the arena) or older than the pose already held."""
        r = self._robot(i)
        p = np.array([x, y], dtype=float)
        if not np.all(np.abs(p) <= 2 * self.world.half_width) or not math.isfinite(yaw):
            return False
        if r.pose_time is not None and t < r.pose_time:
            self.reordered_poses += 1
            return False
        if r.position is not None and r.pose_time is not None and t > r.pose_time:
            measured = (p - r.position) / (t - r.pose_time)
            a = self.cfg.velocity_smoothing
            r.velocity = a * measured + (1 - a) * r.velocity
        elif r.position is None:
            r.velocity = np.zeros(2)
        if r.settled is None:
            r.settled = p.copy()
        else:
            a = 1.0 - math.exp(-max(t - r.pose_time, 0.0) / SETTLE_TIME)
            r.settled = a * p + (1 - a) * r.settled
        if r.still_at is None or np.hypot(*(r.settled - r.still_at)) > STANDING_DRIFT:
            r.still_at, r.still_since = r.settled.copy(), t
        r.position, r.yaw, r.pose_time = p, float(yaw), t
        return True

    def on_offset(self, i: int, t: float, ux: float, uy: float) -> list:
        """A velocity offset from robot i's policy: the new target (or, in cmd_vel mode, the first
        velocity command towards it). Ignored while the robot's pose is unknown or stale."""
        r = self._robot(i)
        if not self.drives(i):
            raise IndexError(f"robot {i} is not driven by this bridge (robot_id {self.cfg.robot_id})")
        if not (math.isfinite(ux) and math.isfinite(uy)):
            self.dropped_offsets += 1
            return []
        self._heard(r, t)
        if r.position is None or self._pose_stale(r, t):
            self.dropped_offsets += 1
            return []
        u = np.clip([ux, uy], -1.0, 1.0)
        if self.safety.active:
            u = self._safe(i, t, u)
        cfg = self.cfg
        r.target = velocity_offset_to_target(r.position, u, cfg.gain,
                                             self.world.half_width if cfg.clip_to_arena else None, self.world.radius)
        if cfg.mode == "cmd_vel" and self._holds_goal(i, r, u):
            r.target = r.position.copy()     # seated on a goal: held still there (the follower's arrival)
        r.target_time = t
        r.moving = True
        r.stale = ""
        if cfg.mode == "target_position":
            return [TargetCommand(i, float(r.target[0]), float(r.target[1]))]
        return [self._drive(i, r, t)]

    def _safe(self, i: int, t: float, u) -> np.ndarray:
        """Robot i's offset through the safety pipeline (lgpf_sim.safety), over every tracked robot (a
        robot with a stale pose is an obstacle at its last position). Only robots with a fresh pose and a
        policy that speaks may be assisted (the watchdog holds the others, so a goal assigned to one
        would stay empty) or count as moving for the shield."""
        ids, pos, vel = self.tracked()
        n = int(np.flatnonzero(ids == i)[0])
        active = np.array([self._speaks(self.robots[j], t) for j in ids])
        return self.safety.robot(n, self.predicted(ids, pos, vel, t), vel, self.goals, u, t, active)

    def predicted(self, ids, pos, vel, t: float) -> np.ndarray:
        """Age-aware positions: each tracked robot where its last pose and tracked velocity put it at t (its
        pose's age, at most pose_timeout: a robot whose pose is older is halted or an obstacle standing
        still). Under loss, a neighbour's last pose is up to pose_timeout old while it keeps moving; the
        shield and the assist see it where it is likely to be now, not where it was."""
        age = np.array([min(max(t - self.robots[j].pose_time, 0.0), self.cfg.pose_timeout) for j in ids])
        return pos + vel * age[:, None] if len(ids) else pos

    def _holds_goal(self, i: int, r: _Robot, u) -> bool:
        """cmd_vel mode's goal hold: robot i, within goal_hold of a goal that no other robot is held on and
        no robot held on none is nearer, is held there until new goals come or a robot held on none passes
        within GOAL_HOLD_CLEARANCE radii (released only beyond 1.6 goal_hold, where pose noise cannot
        take it), or its policy's offset u reaches goal_release: then it is not held on that goal again
        until it has gone beyond 1.6 goal_hold of it. A diff-drive robot cannot follow the small sideways
        offsets a policy trained on holonomic robots keeps giving a robot on its goal: it turns on the spot
        instead."""
        hold, release = self.cfg.goal_hold, self.cfg.goal_release
        if hold <= 0 or len(self.goals) == 0:
            r.held_goal = r.released_goal = None
            return False
        d = np.hypot(*(self.goals - r.position).T)
        if r.released_goal is not None and d[r.released_goal] > 1.6 * hold:
            r.released_goal = None
        g = int(np.argmin(d)) if r.held_goal is None else r.held_goal
        if d[g] > (1.6 * hold if r.held_goal is not None else hold) or g == r.released_goal:
            r.held_goal = None
            return False
        if release > 0 and float(np.hypot(*u)) >= release:
            r.held_goal, r.released_goal = None, g
            return False
        for other in self.robots:
            if other is r or other.position is None:
                continue
            # the goal is another's (held on it, or nearer it and held on none), or a free robot is passing
            # close by: the held robot follows its policy again and can make way
            if other.held_goal == g or (other.held_goal is None and (
                    np.hypot(*(other.position - self.goals[g])) < d[g] - 1e-12
                    or np.hypot(*(other.position - r.position)) < GOAL_HOLD_CLEARANCE * self.world.radius)):
                r.held_goal = None
                return False
        r.held_goal = g
        return True

    def on_peer_offset(self, i: int, t: float) -> None:
        """One-robot mode: robot i (driven by its own host's bridge) was sent an offset at t, so its policy
        speaks. The shield counts it as cooperative and the finishing assist may take it; a robot whose
        host went silent is neither (the assist would otherwise pick the halted robot, still tracked
        next to a free goal, to fill it)."""
        if self.drives(i):
            raise IndexError(f"robot {i} is driven by this bridge: its offsets go to on_offset")
        self._heard(self._robot(i), t)

    def set_goals(self, goals) -> GoalSetCheck:
        """A new goal set, checked by lgpf_sim.world.goal_sets (unusable goals left out, a set no swarm can
        hold refused: the previous goals stay). Returns the check (goal_problem keeps what was wrong)."""
        check = check_goal_set(goals, self.world.half_width, self.world.radius)
        self.goal_problem = check.problem
        if check.refused:
            return check
        self.goals = check.goals
        for r in self.robots:
            r.held_goal = r.released_goal = None
        self.safety.new_goals()
        return check

    # ---- periodic work ------------------------------------------------------------------------
    def tick(self, t: float) -> list:
        """Halts after halt_after, cmd_vel updates (driving, and each halt's ramp down to a standstill at
        max_wheel_accel), and the watchdog; returns the commands to send."""
        out = []
        cfg = self.cfg
        for i, r in enumerate(self.robots):
            if r.position is None or not self.drives(i):
                continue
            reason = ""
            if self._pose_stale(r, t):
                reason = "pose stale"
            elif r.offset_time is not None and t - r.offset_time > cfg.command_timeout:
                reason = "command stale"
            if reason:
                if r.stale != reason:
                    r.stale = reason
                    r.moving = False
                    self.watchdog_halts += 1
                    out.append(self._halt(i, r, "watchdog: " + reason))
                continue
            r.stale = ""
            if not r.moving:
                if cfg.mode == "cmd_vel" and not r.follower.resting:
                    out.append(self._stopping(i, r, t))
                continue
            if cfg.halt_after > 0 and t - r.target_time >= cfg.halt_after - 1e-9:  # float clock
                r.moving = False
                self.halts += 1
                out.append(self._halt(i, r, "halt after %.2f s" % cfg.halt_after, t))
            elif cfg.mode == "cmd_vel":
                out.append(self._drive(i, r, t))
        return out

    def _speaks(self, r: _Robot, t: float) -> bool:
        """A fresh pose and an offset within command_timeout: the robot's policy is steering it."""
        return (not self._pose_stale(r, t) and r.offset_time is not None
                and t - r.offset_time <= self.cfg.command_timeout)

    def _heard(self, r: _Robot, t: float) -> None:
        if r.offset_time is not None and t - r.offset_time > UNPLANNED_AFTER:
            r.back_since = t
        r.offset_time = t

    def _silent(self, r: _Robot, t: float) -> bool:
        """Its policy was heard and has not been for UNPLANNED_AFTER: the base re-plans the shape without it, so
        no robot plans a goal for it; heard again, it counts once it has been heard for UNPLANNED_RETURN (a robot
        on a flaky link does not flip the others' goals with each burst it gets through). A robot never heard yet,
        as every one is before the first goals' answers, counts."""
        if r.offset_time is None:
            return False
        if t - r.offset_time > UNPLANNED_AFTER:
            return True
        return r.back_since is not None and t - r.back_since < UNPLANNED_RETURN

    def untracked(self, t: float) -> list[int]:
        """Robots without a pose newer than pose_timeout at time t."""
        return [i for i, r in enumerate(self.robots) if self._pose_stale(r, t)]

    def _pose_stale(self, r: _Robot, t: float) -> bool:
        return r.pose_time is None or t - r.pose_time > self.cfg.pose_timeout

    def _halt(self, i: int, r: _Robot, reason: str, t: float | None = None):
        """A halt: a target where the robot is tracked, or in cmd_vel mode the first step of the ramp down
        to a standstill (t None: the watchdog's, a zero twist at once)."""
        if self.cfg.mode == "target_position":
            r.target = r.position.copy()
            return TargetCommand(i, float(r.position[0]), float(r.position[1]), halt=True, reason=reason)
        if t is None:
            r.follower.halt()
            return VelocityCommand(i, 0.0, 0.0, halt=True, reason=reason)
        return VelocityCommand(i, *r.follower.stop(t), halt=True, reason=reason)

    def _stopping(self, i: int, r: _Robot, t: float) -> VelocityCommand:
        return VelocityCommand(i, *r.follower.stop(t))

    def _drive(self, i: int, r: _Robot, t: float) -> VelocityCommand:
        """The follower's command toward r's target, its clearance brake against every other tracked robot
        where its last pose and, for a robot this bridge drives, its own last command put it now (each
        robot's follower brakes for its own half of each gap; a robot held by a standing one escapes round
        it)."""
        near = [(j, o) for j, o in enumerate(self.robots) if o is not r and o.position is not None]
        others = [self._now_at(j, o, t) for j, o in near]
        v, w = r.follower.drive((r.position[0], r.position[1], r.yaw), r.target, t, others,
                                contact=2.0 * self.world.radius, age=max(t - r.pose_time, 0.0),
                                standing=[self._standing(j, o, t) for j, o in near])
        return VelocityCommand(i, v, w)

    def _standing(self, j: int, o: _Robot, t: float) -> bool:
        """True for robot j standing still at time t: its last command from this bridge a standstill, or, for a
        robot it does not drive, its settled position within STANDING_DRIFT of one place for STANDING_TIME."""
        if self.drives(j) and self.cfg.mode == "cmd_vel":
            return o.follower.resting
        return o.still_since is not None and t - o.still_since >= STANDING_TIME

    def _now_at(self, j: int, o: _Robot, t: float) -> np.ndarray:
        """Robot j's centre at t: its last pose, advanced along its heading at the forward speed this bridge
        last commanded it for the pose's age (at most pose_timeout); a robot it does not drive at its pose."""
        if not self.drives(j) or self.cfg.mode != "cmd_vel":
            return o.position
        age = min(max(t - o.pose_time, 0.0), self.cfg.pose_timeout)
        speed = max(o.follower.unicycle()[0], 0.0)
        return o.position + speed * age * np.array([math.cos(o.yaw), math.sin(o.yaw)])

    # ---- outputs for the policy and the synthesizer -------------------------------------------
    def tracked(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(robot ids, positions [n, 2], velocities [n, 2]) of every robot with a known pose."""
        ids = [i for i, r in enumerate(self.robots) if r.position is not None]
        pos = np.array([self.robots[i].position for i in ids]).reshape(-1, 2)
        vel = np.array([self.robots[i].velocity for i in ids]).reshape(-1, 2)
        return np.array(ids, dtype=int), pos, vel

    def observations(self, t: float) -> tuple[list[int], np.ndarray]:
        """Observations of the driven robots with fresh poses, computed over every tracked robot (a robot
        with a stale pose is still an obstacle at its last position; the neighbourhood assignment plans no goal
        for a robot whose policy has gone silent). Empty before goals arrive."""
        ids, pos, vel = self.tracked()
        if len(ids) == 0 or len(self.goals) == 0:
            return [], np.zeros((0, world_obs_dim(self.world)), np.float32)
        planned = np.array([not self._silent(self.robots[i], t) for i in ids])
        obs = self.observer.observe(pos, vel, self.goals, robot_ids=ids, members=planned)
        fresh = [n for n, i in enumerate(ids) if self.drives(int(i)) and not self._pose_stale(self.robots[i], t)]
        return [int(ids[n]) for n in fresh], np.asarray(obs[fresh], dtype=np.float32)

    def completion(self) -> float | None:
        """The completion rate of the current goals from the tracked poses (None before goals)."""
        _, pos, _ = self.tracked()
        if len(self.goals) == 0 or len(pos) == 0:
            return None
        return float(completion_rate(pos, self.goals, self.world.radius))

    def status(self, t: float) -> dict:
        """Counters and per-robot health for /diagnostics."""
        tracked = sum(r.position is not None for r in self.robots)
        stale = {f"robot_{i}": r.stale for i, r in enumerate(self.robots) if r.stale}
        return {"robots": self.cfg.robots, "robot_id": self.cfg.robot_id, "tracked": tracked, "moving": sum(r.moving for r in self.robots),
                "held_on_goals": sum(r.held_goal is not None for r in self.robots),
                "halts": self.halts, "watchdog_halts": self.watchdog_halts,
                "dropped_offsets": self.dropped_offsets, "reordered_poses": self.reordered_poses, "stale": stale,
                **{k: v for k, v in self.safety.stats().items() if k.startswith("assist_")}}
