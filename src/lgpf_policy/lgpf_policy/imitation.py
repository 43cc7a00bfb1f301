"""Imitation warm start of the shared actor (DAgger, Ross et al. 2011) before MADDPG + PIC.

A decentralized classical teacher (lgpf_sim.world.baselines, e.g. free_goal_orca, which acts on the
same sensed/1 observation the actor reads) labels every state with its velocity offset u. The first
iteration rolls out the teacher; later ones roll out the actor (the teacher with probability beta per
step, beta falling to 0), so the actor learns on the states it visits itself. The offset of the
actor's deterministic action (actions_to_offset of its softmax or sigmoid) is fitted to the teacher's u
by mean squared error; steps where a sensed robot is closer than 4 R (close) weigh close_weight more, as avoidance is decided there
and such steps are few, steps where a sensed robot would come into contact within approach_horizon seconds on
the present velocities (sensed_observation.approaching; sensed/2 and sensed/3) approach_weight more still, and steps
where the robot itself moves faster than moving_speed moving_weight more. The fitted actor passes robots a little closer than its teacher (an MSE fit
smooths the teacher's sharp avoidance), so a teacher that keeps a margin beyond contact (margin) leaves
the actor clear of contact.

    lgpf-train --config config/train/imitation_claims.yaml      # imitation: {teacher: free_goal_orca, ...}
"""
from __future__ import annotations

import copy
import sys
from dataclasses import dataclass

import numpy as np
import torch

from lgpf_sim.world.controllers import Controller, run_episode
from lgpf_sim.world.dynamics import actions_to_offset
from lgpf_sim.world.sensed_observation import (approaching, closest_sensed, sensed_layout,   # the steps the *_weight
                                               stalled)                                       # options weigh

from .checkpoint import load_actor
from .networks import Actor, actor_from_weights
from .run_book import builtin_goal_sets, checkpoint_score, evaluate_counts, write_imitation_log

TEACHERS = {"free_goal_orca": "FreeGoalOrcaController", "local_orca": "LocalOrcaController",
            "assigned_orca": "AssignedGoalOrcaController"}
"""teacher name -> its class: lgpf_sim.world.baselines', or lgpf_policy.assigned_orca's for assigned_orca"""


@dataclass
class ImitationSettings:
    """The imitation warm start of lgpf_policy.train.Args (its `imitation` block)."""
    teacher: str = ""
    """'' (none), 'free_goal_orca', 'local_orca' or 'assigned_orca': the decentralized teacher the actor imitates
    first"""
    iterations: int = 6
    """DAgger iterations (the first rolls out the teacher, later ones the actor)"""
    episodes: int = 12
    """episodes per K per iteration (half random goals, half built-in shapes)"""
    episodes_at: dict | None = None
    """{K: episodes} where a robot count gets another number of episodes per iteration than `episodes` (e.g. a
    few at large K, whose episodes each hold many robots' samples)"""
    robot_counts: list | None = None
    """more K the DAgger episodes roll out at besides the run's robot_counts (in the arena grown to
    density_robots' density), with no vec env, replay buffer or evaluation of their own: large K, whose
    vec env's dense per-pair arrays would not fit in memory"""
    steps: int = 150
    """steps per imitation episode"""
    epochs: int = 4
    """passes over the gathered samples per iteration"""
    close_weight: float = 5.0
    """extra weight of the steps where a sensed robot is closer than 4 R"""
    margin: float = 0.0
    """the teacher's ORCA keeps robots 2 R (1 + this) apart: a clearance the actor's imprecision does not use up"""
    stall_weight: float = 0.0
    """extra weight of the steps where the robot has stalled off every goal while one not known held exists
    (sensed_observation.stalled): the teacher's small offsets there become standing still in an unweighted fit"""
    stall_margin: float | None = None
    """free_goal_orca only, None = off: a stalled robot counts as R (1 + this) wide in the teacher's ORCA, so the
    teacher squeezes past seated neighbours with offsets an MSE fit keeps"""
    chain_fraction: float = 0.0
    """share of the shape episodes that start on the previous shape's goals (a new prompt after a formed shape)"""
    chain_start: str = "goals"
    """where a chained episode starts: 'goals' (the previous shape's goals) or 'end' (where the episode before
    left the robots, formed or not, as in a soak)"""
    polish_epochs: int = 0
    """passes over all the DAgger samples after the last iteration, the learning rate falling along a half cosine
    to 0"""
    lr: float = 1e-3
    """Adam learning rate of the fit"""
    stall_turn: float | None = None
    """free_goal_orca only, None = off: a stalled robot's preferred velocity turns by this many degrees (negative:
    clockwise), so the teacher slides along a row of seated neighbours, round its end, instead of pressing at it"""
    batch_size: int = 1024
    """minibatch of the fit"""
    approach_weight: float = 0.0
    """extra weight of the steps where a sensed robot would come within 2 R in approach_horizon seconds if both
    kept their velocities (sensed_observation.approaching; needs sensed_velocities, sensed_memory or sensed_claims)"""
    approach_horizon: float = 1.0
    """seconds ahead that approach_weight looks"""
    moving_weight: float = 0.0
    """extra weight of the steps where the robot's own speed exceeds moving_speed: the rush to the goals, where
    braking and avoidance are decided; at dense shapes every robot-step has a robot within 4 R, so close_weight
    weighs the seated robots' near-zero offsets as much as those"""
    moving_speed: float = 0.3
    """the own speed above which moving_weight counts a step"""
    assigned_slot: bool = False
    """the DAgger observations (sensed_claims worlds only) carry the neighbourhood assignment's goal in the
    free-goal slot instead of the nearest free goal (lgpf_policy.assigned_orca.AssignedSlotPolicy): an actor fitted
    so reads sensed/5 (sensed_assigned) while its run's spec says sensed/4; benchmarks/restamp_checkpoint.py ships
    it with the sensed/5 spec (imitation_assigned)"""

    def __post_init__(self):
        self.episodes_at = {int(k): int(n) for k, n in (self.episodes_at or {}).items()}
        self.robot_counts = [int(k) for k in (self.robot_counts or [])]
        if any(k < 1 for k in self.robot_counts):
            raise ValueError(f"imitation robot_counts must be robot counts >= 1, got {self.robot_counts!r}")
        if any(n < 1 for n in self.episodes_at.values()):
            raise ValueError(f"imitation episodes_at must give each K at least 1 episode, got {self.episodes_at!r}")
        if self.chain_start not in ("goals", "end"):
            raise ValueError(f"imitation chain_start must be 'goals' or 'end', got {self.chain_start!r}")
        if self.assigned_slot and self.teacher != "assigned_orca":
            raise ValueError(f"imitation assigned_slot needs the assigned_orca teacher, not {self.teacher!r}")
        if not self.moving_weight >= 0 or not self.moving_speed >= 0:
            raise ValueError(f"imitation moving_weight and moving_speed must be >= 0, got {self.moving_weight!r} "
                             f"and {self.moving_speed!r}")
        if not self.approach_weight >= 0 or not self.approach_horizon > 0:
            raise ValueError(f"imitation approach_weight must be >= 0 and approach_horizon > 0, got "
                             f"{self.approach_weight!r} and {self.approach_horizon!r}")


class ImitationStopped(Exception):
    """A stop signal came during the warm start; it starts over when the run is started again."""


def make_teacher(name: str, cfg, margin: float = 0.0, stall_margin: float | None = None,
                 stall_turn: float | None = None):
    """The teacher by name; its ORCA keeps robots 2 R (1 + margin) apart, a stalled robot R (1 + margin) +
    R (1 + stall_margin) from the others when stall_margin is given, and a stalled robot's preferred velocity
    turns by stall_turn degrees when that is given (both free_goal_orca and assigned_orca only; assigned_orca's
    other settings are its class defaults, time horizon 0.5 s and keep 0.2)."""
    from lgpf_sim.world import baselines
    if name not in TEACHERS:
        raise ValueError(f"unknown imitation teacher {name!r}; choose from {sorted(TEACHERS)}")
    if name == "assigned_orca":
        from .assigned_orca import AssignedGoalOrcaController
        return AssignedGoalOrcaController(cfg, radius_margin=margin, stall_margin=stall_margin, stall_turn=stall_turn)
    if stall_margin is None and stall_turn is None:
        return getattr(baselines, TEACHERS[name])(cfg, radius_margin=margin)
    if name != "free_goal_orca":
        raise ValueError(f"imitation stall_margin and stall_turn need the free_goal_orca or assigned_orca teacher, "
                         f"not {name!r}")
    return baselines.FreeGoalOrcaController(cfg, radius_margin=margin, stall_margin=stall_margin, stall_turn=stall_turn)


def close(obs: torch.Tensor, k: int, radius: float) -> torch.Tensor:
    """[...] booleans from sensed observations [..., D]: a sensed robot is closer than 4 R (the steps close_weight
    weighs, where avoidance is decided)."""
    return closest_sensed(obs, k) < 4 * radius


def moving(obs: torch.Tensor, k: int, speed: float) -> torch.Tensor:
    """[...] booleans from sensed observations [..., D]: the robot's own speed exceeds speed."""
    return obs[..., sensed_layout(k)["vel"]].norm(dim=-1) > speed


def expected_offset(actor: Actor, obs: torch.Tensor) -> torch.Tensor:
    """The offset u [..., 2] of the actor's deterministic action (softmax or sigmoid: Actor.output)."""
    return actions_to_offset(actor(obs)[0])


def chained(sets: list, fraction: float, rng) -> list:
    """Episode sets [(label, starts, goals, chained)] where a share `fraction` of them (chained True)
    start on the goals of the set before (the first: of the last), as robots do when a chain of prompts
    or a new prompt replaces a formed shape: they leave a dense formation, not scattered starts. Sets of
    another size keep theirs."""
    out = []
    for i, (label, starts, goals) in enumerate(sets):
        before = sets[i - 1][2]
        link = len(sets) > 1 and len(before) == len(starts) and rng.random() < fraction
        out.append((label, np.array(before, dtype=np.float64) if link else starts, goals, link))
    return out


class DaggerController(Controller):
    """The rolled-out policy of one DAgger episode: each step the teacher labels the state with its offset, and
    the robots follow the teacher with probability beta, else the actor's deterministic action. The observations
    and labels are kept for the fit."""

    def __init__(self, actor: Actor, teacher, cfg, beta: float, rng, assigned_slot: bool = False):
        self.actor, self.teacher, self.beta, self.rng = actor, teacher, beta, rng
        self.slot = None
        if assigned_slot:   # the observations get the assignment's goal in the free-goal slot
            from .assigned_orca import AssignedSlotPolicy
            self.slot = AssignedSlotPolicy(None, cfg, keep=teacher.keep)
        # a teacher that reads this world's observation takes the one just made instead of making it again
        self.shares = getattr(teacher, "reads", lambda _: False)(cfg)
        self.xs, self.ys = [], []

    def reset(self, starts, goals) -> None:
        self.teacher.reset(starts, goals)
        if self.slot is not None:
            self.slot.reset(starts, goals)

    def act(self, pos, vel, goals, obs) -> np.ndarray:
        if self.slot is not None:
            obs = self.slot.rewrite(obs, pos, vel, np.asarray(goals, dtype=np.float64))
        x = obs.astype(np.float32)
        label = (self.teacher.act(pos, vel, goals, x, sensed=obs) if self.shares
                 else self.teacher.act(pos, vel, goals, x))
        label = np.clip(label, -1.0, 1.0)
        self.xs.append(x)
        self.ys.append(label.astype(np.float32))
        if self.rng.random() < self.beta:
            return label
        with torch.no_grad():
            return expected_offset(self.actor, torch.from_numpy(x)).numpy().astype(np.float64)


def rollout(actor: Actor, teacher, cfg, starts, goals, steps: int, beta: float, rng,
            assigned_slot: bool = False) -> tuple:
    """One episode from rest (lgpf_sim.world.controllers.run_episode); returns (observations [T K, D], teacher
    offsets [T K, 2], the positions [K, 2] after the last step)."""
    policy = DaggerController(actor, teacher, cfg, beta, rng, assigned_slot)
    trajectory = run_episode(policy, np.asarray(starts, dtype=np.float64), goals, cfg, steps=steps)
    return np.concatenate(policy.xs), np.concatenate(policy.ys), trajectory[-1]


def fit(actor: Actor, opt, x: torch.Tensor, y: torch.Tensor, weight: torch.Tensor, epochs: int,
        batch_size: int, gen: torch.Generator) -> float:
    """Weighted MSE of the expected offset against the teacher's, epochs passes; the last pass's loss."""
    loss_sum = 0.0
    for _ in range(epochs):
        order = torch.randperm(len(x), generator=gen)
        loss_sum = 0.0
        for i in range(0, len(x), batch_size):
            b = order[i:i + batch_size]
            err = ((expected_offset(actor, x[b]) - y[b]) ** 2).sum(-1)
            loss = (weight[b] * err).sum() / weight[b].sum()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            loss_sum += loss.item() * len(b)
    return loss_sum / len(x)


def imitate(actor: Actor, settings: ImitationSettings, worlds: dict, goal_sets: dict, seed: int,
            log=print, should_stop=lambda: False) -> list[dict]:
    """DAgger into actor (on the CPU, in place) at every K of worlds {K: WorldConfig}; goal_sets {K:
    [(label, goals)]} are the shape goals mixed with random ones (half each), chain_fraction of the shape
    episodes starting on the shape before (chained): on its goals (chain_start "goals") or where the
    episode before left the robots ("end": the actor's own end state, formed or not). After the last
    iteration, polish_epochs more passes over all gathered samples with the learning rate falling to 0.
    Returns one dict per iteration and polish pass: iteration, beta, samples, loss. ImitationStopped once
    should_stop() says so (checked after every episode and every fit)."""
    from lgpf_sim.world.episodes import episode_sets
    rng = np.random.default_rng(seed)
    gen = torch.Generator().manual_seed(seed)
    opt = torch.optim.Adam(actor.parameters(), lr=settings.lr)
    k = next(iter(worlds.values())).k_nearest
    radius = next(iter(worlds.values())).radius
    xs, ys, history = [], [], []
    for it in range(settings.iterations):
        beta = 1.0 if it == 0 else max(0.0, 0.5 - 0.1 * it)
        for K, cfg in worlds.items():
            teacher = make_teacher(settings.teacher, cfg, settings.margin, settings.stall_margin, settings.stall_turn)
            episodes = settings.episodes_at.get(K, settings.episodes)
            half = episodes // 2
            sets = [(*e, False) for e in episode_sets(K, episodes - half, cfg, 1000 * seed + 2 * it)]
            shapes = goal_sets.get(K) or []
            if shapes:   # the next shapes in turn, so every iteration sees others
                turn = (it * half) % len(shapes)
                sets += chained(episode_sets(K, half, cfg, 1000 * seed + 2 * it + 1, shapes[turn:] + shapes[:turn]),
                                settings.chain_fraction, rng)
            end = None
            for _, starts, goals, link in sets:
                if link and settings.chain_start == "end" and end is not None:
                    starts = end    # where the robots stopped, formed or not, as in a soak
                if should_stop():
                    raise ImitationStopped
                x, y, end = rollout(actor, teacher, cfg, starts, goals, settings.steps, beta, rng,
                                    settings.assigned_slot)
                xs.append(x)
                ys.append(y)
        x, y = torch.from_numpy(np.concatenate(xs)), torch.from_numpy(np.concatenate(ys))
        weight = 1.0 + settings.close_weight * close(x, k, radius).to(x.dtype)
        if settings.stall_weight:
            weight = weight + settings.stall_weight * stalled(x, k, radius).to(x.dtype)
        if settings.moving_weight:
            weight = weight + settings.moving_weight * moving(x, k, settings.moving_speed).to(x.dtype)
        if settings.approach_weight:
            weight = weight + settings.approach_weight * approaching(x, k, radius,
                                                                     settings.approach_horizon).to(x.dtype)
        loss = fit(actor, opt, x, y, weight, settings.epochs, settings.batch_size, gen)
        history.append({"iteration": it, "beta": beta, "samples": len(x), "loss": loss})
        log(f"[lgpf-train] imitation {it + 1}/{settings.iterations}: beta {beta:.1f}, {len(x)} samples, "
            f"loss {loss:.4f}")
    for epoch in range(settings.polish_epochs):
        # the learning rate falls along a half cosine toward 0, so the last passes settle the fit instead of
        # moving it as far as the earlier ones did
        for group in opt.param_groups:
            group["lr"] = settings.lr * 0.5 * (1 + np.cos(np.pi * epoch / settings.polish_epochs))
        if should_stop():
            raise ImitationStopped
        loss = fit(actor, opt, x, y, weight, 1, settings.batch_size, gen)
        history.append({"iteration": settings.iterations + epoch, "beta": 0.0, "samples": len(x), "loss": loss})
        log(f"[lgpf-train] imitation polish {epoch + 1}/{settings.polish_epochs}: lr "
            f"{opt.param_groups[0]['lr']:.2e}, loss {loss:.4f}")
    return history


def dagger_worlds(args, cfg, worlds: dict) -> dict:
    """The worlds {K: WorldConfig} the DAgger episodes roll out in: the run's, then args.imitation.robot_counts'
    (cfg, the run's world, grown to density_robots' density)."""
    return {**worlds, **{K: cfg.for_robots(K, args.density_robots) for K in args.imitation.robot_counts
                         if K not in worlds}}


def warm_start(args, nets, worlds: dict, device, should_stop=lambda: False) -> list[dict]:
    """DAgger from args.imitation.teacher (on the CPU) into nets.actor at every K of worlds (dagger_worlds); the
    actor's target copy and optimizer then start from the imitated actor. Returns the DAgger history (imitate)."""
    shapes = {K: [(str(i), g) for i, g in enumerate(builtin_goal_sets(args.shapes, cfg, K))]
              for K, cfg in worlds.items()} if args.shape_fraction > 0 else {}
    student = copy.deepcopy(nets.actor).cpu()
    history = imitate(student, args.imitation, worlds, shapes, args.seed, log=lambda line: print(line, file=sys.stderr),
                      should_stop=should_stop)
    nets.actor.load_state_dict(student.to(device).state_dict())
    nets.actor_target.load_state_dict(nets.actor.state_dict())
    nets.actor_opt = torch.optim.Adam(nets.actor.parameters(), lr=args.actor_lr)
    return history


def start_from_imitation(args, run, nets, worlds: dict, obs_dim: int, device, should_stop=lambda: False,
                         eval_worlds: dict | None = None):
    """A fresh run: the imitation warm start, its history and evaluation, the imitated actor saved as
    imitated.npz and best.npz, then a resume point, so that running the command again (an imitation-only
    run, or one stopped in its MADDPG phase) resumes after the warm start instead of repeating it. A warm
    start stopped part-way starts over. Returns the frozen imitated actor that anchor_weight pulls toward
    (read back from imitated.npz, so a resumed run gets it too), or None without anchor_weight. The DAgger runs in
    worlds, the evaluation in eval_worlds (None: worlds)."""
    if not run.env_steps and not run.imitation:
        run.imitation = warm_start(args, nets, dagger_worlds(args, run.cfg, worlds), device, should_stop)
        run.imitation[-1]["cpu_minutes"] = round(run.cpu_minutes(), 2)
        write_imitation_log(run.dir, run.imitation)
        imitated = evaluate_counts(nets.actor, args, eval_worlds or worlds, device)
        run.best_score = checkpoint_score(args, run.cfg, imitated)
        run.save_actor("imitated", imitated)
        run.save_actor("best", imitated)   # MADDPG's actors replace it only when they score higher
        run.save_resume_point()
        print(f"[lgpf-train] imitated actor: completion {imitated['completion']:.3f}, collisions "
              f"{imitated['collisions']:.2f}", file=sys.stderr)
    if args.anchor_weight <= 0:
        return None
    imitated = load_actor(run.dir / "imitated.npz")
    anchor = Actor(obs_dim, args.hidden, output=imitated.output).to(device)
    anchor.load_state_dict(actor_from_weights(imitated.weights(), imitated.output).state_dict())
    return anchor.requires_grad_(False)
