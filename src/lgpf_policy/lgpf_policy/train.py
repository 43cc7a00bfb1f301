"""MADDPG with the permutation-invariant critic (PIC) for swarm pattern formation, in one file.

Reads top to bottom like the paper (III-C, III-D, IV-D): a shared actor pi_theta(z_i) explores with
Gumbel-softmax; a centralized critic Q_phi(z, a) (PIC GCN, or the MADDPG MLP baseline) is fitted to
the TD target y = r + gamma Q_phi_bar(z', a'), a'_j = pi_theta_bar(z'_j) (eq. 2-3); the actor
maximizes Q(z, a)|a_i = pi_theta(z_i) (eq. 1); target networks follow by Polyak averaging. An actor can
start from imitation (lgpf_policy.imitation) or from a checkpoint; the run's bookkeeping is lgpf_policy.run_book.

    lgpf-train --config config/train/imitation_claims.yaml          # resumes from runs/<exp_name>/state.pt
    lgpf-train --config config/train/imitation_pic.yaml --publish pic_assigned   # ship the best actor
"""
from __future__ import annotations

import argparse
import copy
import dataclasses
import random
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
import yaml

from .checkpoint import load_actor
from .imitation import ImitationSettings, ImitationStopped, close, expected_offset, start_from_imitation
from .networks import Actor, TwinCritic, actor_from_weights, critic_values, make_critic, soft_update
from .run_book import (RunBook, StopOnSignals, checkpoint_score, evaluate_counts, make_goal_sampler, publish,
                       training_command)


@dataclass
class Args:
    """Every hyperparameter of a training run (a YAML config sets any subset of these)."""

    # --- run ---
    exp_name: str = "pic_k10"
    """run name: outputs go to <runs_dir>/<exp_name>/"""
    runs_dir: str = "runs"
    """where run folders are created (relative to the current directory)"""
    seed: int = 1
    """seed of torch, numpy and python's random"""
    device: str = "cpu"
    """'cpu' or 'cuda' (or 'cuda:N')"""
    torch_threads: int = 1
    """torch.set_num_threads"""
    resume: bool = True
    """continue from <run>/state.pt when it exists"""
    init_state: str = ""
    """optional: start actor and critic (targets: copies) from another run's state.pt (fine-tuning at higher K)"""
    init_actor: str = ""
    """optional: then replace the actor by this checkpoint (.npz name or path), e.g. that run's best.npz"""

    # --- environment (lgpf_sim) ---
    robots: int = 10
    """K, robots (and goals) per episode"""
    robot_counts: list = field(default_factory=list)
    """train one actor across these K (one env and one replay buffer each, updates take them in turn);
    empty: `robots` only"""
    density_robots: int = 30
    """for K above this the arena's half-width grows as sqrt(K / density_robots) (the density of world's
    arena at this K); K at or below it use world.half_width"""
    num_envs: int = 32
    """parallel episodes in the vectorized env"""
    world: dict = field(default_factory=dict)
    """lgpf_sim.world.config.WorldConfig overrides (half_width, radius, episode_steps, alpha, ...)"""
    shape_fraction: float = 0.5
    """fraction of training goal sets drawn from lgpf_pattern_synth's built-in shapes (rest: Poisson-disc)"""
    shapes: list = field(default_factory=list)
    """built-in shape names to train on; empty means every builtin shape"""

    # --- reward (paper eq. 7-9 is the reference: r = r_p + alpha r_c) ---
    coverage_bonus: float = 0.0
    """training-only shaping: + coverage_bonus per goal whose nearest robot is closer than R (0 = paper's reward)"""
    formation_bonus: float = 0.0
    """training-only shaping: + formation_bonus per goal on the steps where every goal is covered, so the last
    goal's coverage, which sets the time to formation, is worth K times what coverage_bonus gives it (0 = none)"""
    reward_scale: float = 0.1
    """the reward is multiplied by this before it enters the TD target (changes no optimum)"""
    reward_per_robot: bool = False
    """divide the team reward by K before reward_scale, so one critic sees one scale at every K"""

    # --- imitation warm start (lgpf_policy.imitation; before the first update, fresh runs only) ---
    imitation: ImitationSettings = field(default_factory=ImitationSettings)
    """the DAgger warm start, a block of its own in the YAML (imitation: {teacher: free_goal_orca, steps: 600, ...});
    no teacher: none"""
    actor_delay_updates: int = 0
    """critic-only updates before the actor follows the critic (lets the critic learn an imitated actor's Q first)"""
    anchor_weight: float = 0.0
    """> 0 with an imitation warm start: the actor loss becomes -Q / mean|Q| + anchor_weight * the mean squared
    difference between the actor's expected offset and the imitated actor's (TD3+BC's form, alpha = 1 / weight),
    so MADDPG improves on the imitated actor instead of leaving it wherever the young critic points"""
    close_anchor_weight: float = 0.0
    """> 0 with anchor_weight: the anchor weight of the robot-steps whose nearest sensed robot is closer than 4 R
    (imitation.close, the steps the imitation's close_weight weighs; sensed observations only), anchor_weight the
    others', so near other robots the actor stays the imitated one and in open travel it follows the critic;
    0: anchor_weight everywhere"""

    # --- algorithm ---
    critic: str = "pic"
    """'pic' (permutation-invariant GCN critic, the paper's) or 'maddpg' (MLP over the concatenation)"""
    pic_layers: str = "authors"
    """the PIC critic's graph layers: 'authors' (each divided by N, as the authors' code: features scale as 1 / N^2,
    one critic across robot counts sees K = 10 at 9x K = 30's scale) or 'mean' (not divided: one scale at every K)"""
    pic_pool: str = "max"
    """the PIC critic's pooling over robots: 'max' (the authors': a robot's action reaches a pooled feature through
    its own node only where it holds that feature's maximum, else through the 1/N neighbour messages) or 'mean'"""
    hidden: int = 128
    """hidden units of actor and critic"""
    actor_output: str = "softmax"
    """how the actor's 5 action values come from its logits: 'softmax' (the paper's; u within |u_x| + |u_y| <= 1)
    or 'sigmoid' (each value on its own; u fills [-1, 1]^2, so diagonal moves are as fast as the dynamics allow)"""
    total_env_steps: int = 3_000_000
    """transitions (one per episode per step) to collect in total"""
    buffer_size: int = 300_000
    """replay buffer capacity in transitions"""
    batch_size: int = 1024
    """minibatch of transitions per gradient update"""
    gamma: float = 0.95
    """discount factor"""
    tau: float = 0.01
    """target smoothing rho: phi_bar <- rho phi + (1 - rho) phi_bar"""
    actor_lr: float = 1e-2
    """Adam learning rate of the actor"""
    critic_lr: float = 1e-2
    """Adam learning rate of the critic"""
    grad_clip: float = 0.5
    """max gradient norm (MADDPG's value)"""
    logit_reg: float = 1e-3
    """weight of mean(logits^2) in the actor loss (MADDPG's regulariser of the softmax policy)"""
    temperature: float = 1.0
    """Gumbel-softmax temperature"""
    explore_noise: float = 1.0
    """scale of the Gumbel (softmax) or logistic (sigmoid) noise on the logits of the actions collected (1: the
    paper's MADDPG)"""
    action_noise: float = 0.0
    """std of Gaussian noise added to each collected action value, clipped to [0, 1] (TD3's exploration; sigmoid
    actors only). Logit noise barely moves a saturated output, so where the actor drives at full speed the
    collected action is a function of the state and the critic's action gradient is not identified; this noise
    varies the action there too. 0: none"""
    twin_critics: bool = False
    """two critics (TD3's clipped double Q): the TD target takes the smaller target Q, both fit it, the actor follows
    the first; against the actor's exploiting the critic's overestimates"""
    target_noise: float = 0.0
    """with deterministic_targets, the TD target's action is a relaxed sample with this noise scale (TD3's target
    policy smoothing); 0: the deterministic action"""
    deterministic_targets: bool = False
    """the TD target and the actor loss take the actor's deterministic action (DDPG's form), so the critic learns
    the Q of the actor as it is evaluated and deployed; False: relaxed samples in both (the paper's MADDPG), the Q
    of the noisy policy"""
    learning_starts: int = 20_000
    """transitions collected before the first update"""
    transitions_per_update: int = 64
    """env transitions collected per (critic + actor) update; the authors' 8 per 100 steps is 12.5"""
    autocast_bf16: bool = False
    """run network forward passes in bfloat16 autocast (CPU or CUDA)"""

    # --- evaluation, logging, checkpoints ---
    eval_every_updates: int = 1000
    """updates between evaluations (deterministic actor, lgpf_sim.world.metrics)"""
    eval_episodes: int = 32
    """fixed-seed episodes per evaluation"""
    eval_seed: int = 12345
    """seed of the evaluation episodes (the same every time)"""
    eval_robot_counts: list = field(default_factory=list)
    """the K the training evaluation (and so the best checkpoint) runs at, each in its world grown as the trained
    ones are (density_robots); empty: the trained K"""
    collision_weight: float = 0.02
    """best checkpoint = argmax of completion - collision_weight * collisions - time_weight * time to formation"""
    time_weight: float = 0.0
    """weight of the evaluation's time to formation, as a fraction of the episode, in the best checkpoint's score"""
    save_every_updates: int = 1000
    """updates between training-state saves (resume points)"""
    max_cpu_minutes: float = 0.0
    """stop after this much process CPU time (0 = no limit)"""
    tensorboard: bool = True
    """also log to TensorBoard when it is installed"""


# ----------------------------------------------------------------------------- configuration

def config_options(path: str | None) -> dict:
    """The Args that the config file alone gives (the defaults' without one), as a dict: what a run's recorded
    command leaves out (run_book.training_command)."""
    return dataclasses.asdict(load_args(path))


def load_args(path: str | None, overrides: dict | None = None) -> Args:
    """Args from a YAML file and overrides (KEY: value; 'imitation.KEY' sets one imitation option)."""
    data = {}
    if path:
        with open(path) as f:
            data = yaml.safe_load(f) or {}
    data = {**data, "imitation": dict(data.get("imitation") or {})}
    for key, value in (overrides or {}).items():
        if key.startswith("imitation."):
            data["imitation"][key.split(".", 1)[1]] = value
        else:
            data[key] = value
    names = {f.name for f in dataclasses.fields(Args)}
    unknown = sorted(set(data) - names)
    if unknown:
        flat = [k for k in unknown if k.startswith("imitation_")]
        hint = (f"; the imitation options are one block now: imitation: {{{', '.join(k[10:] + ': ...' for k in flat)}}}"
                if flat else "")
        raise ValueError(f"unknown training option(s) {unknown} in {path}{hint}; known: {sorted(names)}")
    imitation = data.pop("imitation")
    known = {f.name for f in dataclasses.fields(ImitationSettings)}
    if set(imitation) - known:
        raise ValueError(f"unknown imitation option(s) {sorted(set(imitation) - known)} in {path}; known: {sorted(known)}")
    args = Args(**data, imitation=ImitationSettings(**imitation))
    if args.imitation.approach_weight:
        from lgpf_sim.world.observation import senses_velocities
        if not senses_velocities(world_config(args)):
            raise ValueError("imitation approach_weight needs the sensed robots' velocities: world.observation "
                             f"sensed_velocities, sensed_memory or sensed_claims, not {world_config(args).observation!r}")
    if not args.target_noise >= 0:
        raise ValueError(f"target_noise scales the TD target's noise: it must be >= 0, got {args.target_noise!r}")
    if not args.explore_noise >= 0:
        raise ValueError(f"explore_noise scales the exploration noise: it must be >= 0, got {args.explore_noise!r}")
    if not args.action_noise >= 0:
        raise ValueError(f"action_noise is a standard deviation: it must be >= 0, got {args.action_noise!r}")
    if args.action_noise > 0 and args.actor_output != "sigmoid":
        raise ValueError(f"action_noise perturbs each action value on its own: it needs actor_output: sigmoid, got "
                         f"{args.actor_output!r} (a softmax action must stay a probability vector)")
    return args


def world_config(args: Args):
    from lgpf_sim.world.config import WorldConfig
    return WorldConfig.from_mapping(args.world, "the training config's world block")


def robot_counts(args: Args, given: list | None = None) -> list[int]:
    """The K the run trains at (given: the K of another list, e.g. eval_robot_counts, else those)."""
    counts = [int(k) for k in (given or args.robot_counts or [args.robots])]
    if not counts or min(counts) < 1:
        name = "eval_robot_counts" if given else "robot_counts"
        raise ValueError(f"{name} must be robot counts >= 1, got {given or args.robot_counts!r}")
    if len(counts) > 1 and args.critic != "pic":
        raise ValueError(f"training across robot counts needs the PIC critic (it serves any K); got {args.critic!r}")
    return counts


# ----------------------------------------------------------------------------- replay buffer

class ReplayBuffer:
    """Transitions (z, a, r, z') of the whole team, stored as tensors on the training device."""

    def __init__(self, capacity: int, robots: int, obs_dim: int, device):
        self.capacity, self.size, self.ptr = capacity, 0, 0
        self.obs = torch.zeros((capacity, robots, obs_dim), device=device)
        self.next_obs = torch.zeros((capacity, robots, obs_dim), device=device)
        self.act = torch.zeros((capacity, robots, 5), device=device)
        self.rew = torch.zeros(capacity, device=device)

    def add(self, obs, act, rew, next_obs):
        n = obs.shape[0]
        idx = (torch.arange(n, device=obs.device) + self.ptr) % self.capacity
        self.obs[idx], self.act[idx], self.rew[idx], self.next_obs[idx] = obs, act, rew, next_obs
        self.ptr = (self.ptr + n) % self.capacity
        self.size = min(self.size + n, self.capacity)

    def sample(self, batch: int, gen: torch.Generator):
        idx = torch.randint(0, self.size, (batch,), generator=gen, device=gen.device)
        return self.obs[idx], self.act[idx], self.rew[idx], self.next_obs[idx]


# ----------------------------------------------------------------------------- networks

@dataclass
class Learner:
    """The shared actor, the critic, their delayed copies and their optimizers."""
    actor: Actor
    critic: torch.nn.Module
    actor_target: Actor
    critic_target: torch.nn.Module
    actor_opt: torch.optim.Optimizer
    critic_opt: torch.optim.Optimizer
    inherited_cpu_minutes: float = 0.0
    """CPU-minutes of the run (or actor) this one was fine-tuned from."""

    PARTS = ("actor", "critic", "actor_target", "critic_target", "actor_opt", "critic_opt")

    @classmethod
    def create(cls, args: Args, cfg, obs_dim: int, robots: int, device) -> "Learner":
        actor = Actor(obs_dim, args.hidden, output=args.actor_output).to(device)
        critic = make_critic(args.critic, obs_dim, robots, args.hidden, args.pic_layers, args.twin_critics,
                             args.pic_pool).to(device)
        inherited = initial_weights(args, cfg, actor, critic, device)
        return cls(actor, critic, copy.deepcopy(actor), copy.deepcopy(critic),
                   torch.optim.Adam(actor.parameters(), lr=args.actor_lr),
                   torch.optim.Adam(critic.parameters(), lr=args.critic_lr), inherited)

    def state_dicts(self) -> dict:
        return {k: getattr(self, k).state_dict() for k in self.PARTS}

    def load_state_dicts(self, state: dict) -> None:
        for k in self.PARTS:
            getattr(self, k).load_state_dict(state[k])


def load_critic(critic, state: dict) -> None:
    """A critic's weights from a run's state: a single critic's go into both of twin critics, twin critics' first
    into a single one."""
    twin_state = any(key.startswith("first.") for key in state)
    if isinstance(critic, TwinCritic) and not twin_state:
        critic.first.load_state_dict(state)
        critic.second.load_state_dict(state)
    elif not isinstance(critic, TwinCritic) and twin_state:
        critic.load_state_dict({key[len("first."):]: v for key, v in state.items() if key.startswith("first.")})
    else:
        critic.load_state_dict(state)


def initial_weights(args: Args, cfg, actor: Actor, critic, device) -> float:
    """Fine-tuning: init_state's actor and critic (the PIC critic serves any K), then init_actor's
    actor (checked against cfg but for the sensing radius, which a fine-tune may change). Returns the CPU-minutes
    they were trained for."""
    inherited = 0.0
    if args.init_state:
        init = torch.load(args.init_state, map_location=device, weights_only=False)
        inherited = float(init.get("cpu_minutes", 0.0))
        actor.load_state_dict(init["actor"])
        if args.critic == init["args"]["critic"] == "pic":
            load_critic(critic, init["critic"])
    if args.init_actor:  # after init_state, so a run's best actor can go with its critic
        from .checkpoint import load_training_info
        init = load_actor(args.init_actor)
        # a warm start may sense farther or nearer than it was trained to: the same layout, read anew
        init.check_compatible(cfg.replace(sensing_radius=init.spec.get("sensing_radius", cfg.sensing_radius)))
        if init.output != actor.output:
            raise ValueError(f"init_actor {args.init_actor} has a {init.output} output but actor_output is "
                             f"{actor.output!r}; set actor_output: {init.output}")
        actor.load_state_dict(actor_from_weights(init.weights(), init.output).to(device).state_dict())
        if not args.init_state:  # the actor's own training time counts, as init_state's does
            info = load_training_info(args.init_actor).get("training", {})
            inherited = float(info.get("cpu_minutes", 0.0)) + float(info.get("cpu_minutes_inherited", 0.0))
    return inherited


def start_from_actor(args: Args, run: RunBook, nets: Learner, worlds: dict, obs_dim: int, device):
    """A fresh run fine-tuning init_actor: its evaluation in worlds is the score to beat (it is saved as best.npz),
    the target actor starts from it. Returns the frozen init_actor that anchor_weight pulls toward, or None."""
    if not run.env_steps and not run.updates:
        nets.actor_target.load_state_dict(nets.actor.state_dict())
        start = evaluate_counts(nets.actor, args, worlds, device)
        run.best_score = checkpoint_score(args, run.cfg, start)
        run.save_actor("best", start)
        print(f"[lgpf-train] init_actor: completion {start['completion']:.3f}, collisions "
              f"{start['collisions']:.2f}, time to formation {start['time_to_formation']:.1f}", file=sys.stderr)
    if args.anchor_weight <= 0:
        return None
    init = load_actor(args.init_actor)
    anchor = Actor(obs_dim, args.hidden, output=init.output).to(device)
    anchor.load_state_dict(actor_from_weights(init.weights(), init.output).state_dict())
    return anchor.requires_grad_(False)


def prepare_run(args: Args) -> tuple:
    """(device, world config, run folder with config.yaml); a bad world block fails before the folder."""
    torch.set_num_threads(args.torch_threads)
    device = torch.device(args.device)
    if device.type == "cuda" and not torch.cuda.is_available():
        raise RuntimeError("--device cuda was asked for but torch sees no CUDA device")
    cfg = world_config(args)
    check_close_anchor(args, cfg)
    run_dir = Path(args.runs_dir) / args.exp_name
    run_dir.mkdir(parents=True, exist_ok=True)
    with open(run_dir / "config.yaml", "w") as f:
        yaml.safe_dump(dataclasses.asdict(args), f, sort_keys=False)
    return device, cfg, run_dir


def seed_everything(seed: int, device) -> torch.Generator:
    """Python's, numpy's and torch's global generators; returns the replay buffer's sampling generator."""
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
    return torch.Generator(device=device).manual_seed(seed)


def autocast(args: Args, device):
    if args.autocast_bf16:
        return torch.autocast(device.type, dtype=torch.bfloat16)
    return torch.autocast(device.type, enabled=False)


# ----------------------------------------------------------------------------- the algorithm

def collect(args: Args, actor: Actor, envs: dict, obs: dict, buffers: dict, run: RunBook) -> None:
    """One step of every env: every robot acts on its own observation z_i with the shared actor (each K); the
    team transitions go to that K's buffer. The reward is the paper's (eq. 7-9) plus the training-only coverage
    and formation bonuses, per robot with reward_per_robot."""
    for K, env in envs.items():
        act = exploring_action(args, actor, obs[K])
        next_obs, reward, done, info = env.step(act)
        completion = info["completion"].to(reward.dtype)
        # time-limit ends are truncations: the TD target always bootstraps (MPE never terminates)
        buffers[K].add(obs[K], act, training_reward(args, reward, completion, K), next_obs)
        obs[K] = env.obs
        run.on_rollout(reward, completion, done)
        if done.any():
            env.refresh_pools()  # fresh Poisson-disc starts/goals


@torch.no_grad()
def exploring_action(args: Args, actor: Actor, obs: torch.Tensor) -> torch.Tensor:
    """The action collected for observations obs [..., D]: a relaxed sample (noise on the logits, explore_noise),
    then with action_noise Gaussian noise on each value, clipped to [0, 1]."""
    act, _ = actor(obs, explore=True, temperature=args.temperature, noise_scale=args.explore_noise)
    if args.action_noise > 0:
        act = (act + args.action_noise * torch.randn_like(act)).clamp_(0.0, 1.0)
    return act


def training_reward(args: Args, reward: torch.Tensor, completion: torch.Tensor, K: int) -> torch.Tensor:
    """The reward the critic learns from, per env: the paper's team reward (eq. 7-9), + coverage_bonus per covered
    goal, + formation_bonus per goal on a step with every goal covered; divided by K with reward_per_robot, then
    times reward_scale."""
    formed = (completion >= 1.0).to(reward.dtype)
    shaping = (args.coverage_bonus * completion + args.formation_bonus * formed) * K
    return (reward + shaping) / (K if args.reward_per_robot else 1) * args.reward_scale


def update(args: Args, nets: Learner, batch, anchor: Actor | None, actor_too: bool, device, cfg=None) -> dict:
    """One critic update and, with actor_too, one actor update, then the targets. The actor loss is
    -Q / s + mean(w * drift) + logit_reg * mean(logits^2): s = 1 and drift = 0 without an anchor (the
    paper's), with one s = mean |Q| and drift = each robot-step's squared distance of the actor's offset from the
    anchor's (TD3+BC's form), w = anchor_weight, or close_anchor_weight where another robot is close (its k and R
    from cfg, the world config)."""
    z, a, r, z_next = batch
    # ---- critic: L(phi) = E[(Q_phi(z, a) - y)^2], y = r + gamma Q_phi_bar(z', pi_theta_bar(z'))  (eq. 2-3)
    with torch.no_grad(), autocast(args, device):
        smoothed = args.deterministic_targets and args.target_noise > 0
        a_next, _ = nets.actor_target(z_next, explore=smoothed or not args.deterministic_targets,
                                      temperature=args.temperature, noise_scale=args.target_noise if smoothed else 1.0)
        y = r + args.gamma * torch.stack(critic_values(nets.critic_target, z_next, a_next)).amin(0).float()
    with autocast(args, device):
        qs = critic_values(nets.critic, z, a)
    q = qs[0].float()
    critic_loss = sum(F.mse_loss(qi.float(), y) for qi in qs)
    nets.critic_opt.zero_grad(set_to_none=True)
    critic_loss.backward()
    torch.nn.utils.clip_grad_norm_(nets.critic.parameters(), args.grad_clip)
    nets.critic_opt.step()
    stats = {"critic_loss": critic_loss.item(), "actor_loss": 0.0, "logit_reg": 0.0, "q": q.mean().item()}
    if actor_too:
        # ---- actor: max_theta E[Q_phi(z, a)|a_i = pi_theta(z_i)]  (eq. 1; shared theta, all i at once)
        nets.critic.requires_grad_(False)
        with autocast(args, device):
            a_pi, logits = nets.actor(z, explore=not args.deterministic_targets, temperature=args.temperature)
            q_pi = nets.critic(z, a_pi).float()
        logit_reg = (logits.float() ** 2).mean()
        scale, drift = torch.ones(()), torch.zeros(())
        if anchor is not None:
            scale = q_pi.abs().mean().detach().clamp_min(1e-6)
            with torch.no_grad():
                anchored = expected_offset(anchor, z)
            drift = ((expected_offset(nets.actor, z) - anchored) ** 2).sum(-1)       # [B, K] per robot-step
            stats["anchor_drift"] = drift.mean().item()
            drift = (anchor_weights(args, z, cfg) * drift).mean()
        actor_loss = -q_pi.mean() / scale + drift + args.logit_reg * logit_reg
        nets.actor_opt.zero_grad(set_to_none=True)
        actor_loss.backward()
        torch.nn.utils.clip_grad_norm_(nets.actor.parameters(), args.grad_clip)
        nets.actor_opt.step()
        nets.critic.requires_grad_(True)
        soft_update(nets.actor_target, nets.actor, args.tau)
        stats.update(actor_loss=-q_pi.mean().item(), logit_reg=logit_reg.item())
    # ---- delayed parameters: phi_bar <- rho phi + (1 - rho) phi_bar, same for theta_bar
    soft_update(nets.critic_target, nets.critic, args.tau)
    return stats


def check_close_anchor(args: Args, cfg) -> None:
    """close_anchor_weight needs an anchor (anchor_weight > 0) and a sensed observation (it reads the sensed robots)."""
    from lgpf_sim.world.observation_kinds import KINDS
    if args.close_anchor_weight < 0 or (args.close_anchor_weight > 0 and args.anchor_weight <= 0):
        raise ValueError(f"close_anchor_weight must be >= 0 and needs anchor_weight > 0, got close_anchor_weight "
                         f"{args.close_anchor_weight} with anchor_weight {args.anchor_weight}")
    if args.close_anchor_weight > 0 and (cfg is None or not KINDS[cfg.observation].sensed):
        raise ValueError("close_anchor_weight reads the sensed robots: it needs a sensed world.observation, got "
                         f"{getattr(cfg, 'observation', None)!r}")


def anchor_weights(args: Args, z: torch.Tensor, cfg) -> torch.Tensor:
    """[B, K] anchor weight of each robot-step of observations z [B, K, D]: anchor_weight, close_anchor_weight where
    a sensed robot is closer than 4 R (with close_anchor_weight > 0)."""
    weight = torch.full(z.shape[:-1], float(args.anchor_weight), device=z.device)
    if args.close_anchor_weight > 0:
        check_close_anchor(args, cfg)
        weight = torch.where(close(z, cfg.k_nearest, cfg.radius), float(args.close_anchor_weight), weight)
    return weight


def train(args: Args, config_path: str | None = None, progress: bool = True) -> Path:
    from lgpf_sim.world.observation import world_obs_dim
    from lgpf_sim.world.vec_env import VecFormationEnv

    device, cfg, run_dir = prepare_run(args)
    counts = robot_counts(args)
    gen = seed_everything(args.seed, device)
    D = world_obs_dim(cfg)
    def worlds_at(ks):      # each K's world, its arena grown beyond density_robots
        return {K: cfg.for_robots(K, args.density_robots) for K in ks}
    worlds = worlds_at(counts)   # one env per robot count

    def make_envs(seed):
        return {K: VecFormationEnv(num_envs=args.num_envs, num_robots=K, cfg=worlds[K],
                                   goal_sampler=make_goal_sampler(args, worlds[K], K), device=device,
                                   seed=seed + i) for i, K in enumerate(counts)}
    envs = make_envs(args.seed)
    nets = Learner.create(args, cfg, D, counts[0], device)
    buffers = {K: ReplayBuffer(args.buffer_size // len(counts), K, D, device) for K in counts}
    # the command as the run begins (its config file may change or go during a long run)
    command = training_command(dataclasses.asdict(args), config_path, config_options(config_path))
    eval_counts = robot_counts(args, args.eval_robot_counts)
    run = RunBook(args, config_path, cfg, run_dir, nets, counts, device, command, eval_counts)
    if run.resume():
        envs = make_envs(args.seed + 1000 * (run.updates + 1))
    refill_until = run.env_steps + args.learning_starts if run.env_steps else args.learning_starts
    run.progress = progress
    pending_updates = 0.0

    eval_worlds = worlds_at(eval_counts)

    def evaluate():
        return evaluate_counts(nets.actor, args, eval_worlds, device)

    with run, StopOnSignals() as stop:
        anchor = (start_from_imitation(args, run, nets, worlds, D, device, lambda: stop.requested, eval_worlds)
                  if args.imitation.teacher
                  else start_from_actor(args, run, nets, eval_worlds, D, device) if args.init_actor else None)
        obs = {K: env.reset() for K, env in envs.items()}
        while run.env_steps < args.total_env_steps and not stop.requested:
            collect(args, nets.actor, envs, obs, buffers, run)
            run.advance(args.num_envs * len(counts))
            if run.env_steps > refill_until:
                pending_updates += args.num_envs * len(counts) / args.transitions_per_update
            while pending_updates >= 1.0 and not stop.requested:
                pending_updates -= 1.0
                # the robot counts take turns: one minibatch of one K per update
                batch = buffers[counts[run.updates % len(counts)]].sample(args.batch_size, gen)
                run.updates += 1
                stats = update(args, nets, batch, anchor, run.updates > args.actor_delay_updates, device, cfg)
                run.after_update(stats, evaluate)
                stop.requested = stop.requested or run.out_of_budget()
    print(f"[lgpf-train] {run_dir}: {run.env_steps} env steps, {run.updates} updates, {run.cpu_minutes():.1f} "
          f"CPU-min, best score {run.best_score:.3f}", file=sys.stderr)
    return run_dir


def main(argv=None):
    p = argparse.ArgumentParser(prog="lgpf-train", description=__doc__.split("\n\n")[0])
    p.add_argument("--config", help="YAML file with Args fields (config/train/*.yaml)")
    p.add_argument("--device", help="override the config's device (cpu, cuda)")
    p.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE",
                   help="override config fields, e.g. --set total_env_steps=10000 exp_name=test")
    p.add_argument("--publish", metavar="NAME",
                   help="instead of training, ship the run's best actor as data/checkpoints/NAME")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    ns = p.parse_args(argv)
    if ns.config and not Path(ns.config).is_file():
        shipped = sorted(Path(ns.config).parent.glob("*.yaml")) or sorted(Path("config/train").glob("*.yaml"))
        p.error(f"--config {ns.config}: no such file" + (f"; training configs: {', '.join(map(str, shipped))}"
                                                         if shipped else ""))
    overrides = {k: yaml.safe_load(v) for k, v in (kv.split("=", 1) for kv in ns.set)}
    if ns.device:
        overrides["device"] = ns.device
    args = load_args(ns.config, overrides)
    if ns.publish:
        print(publish(args, ns.publish, ns.config, config_options(ns.config) if ns.config else None))
        return 0
    try:
        train(args, ns.config, progress=not ns.no_progress)
    except ImitationStopped:
        print("[lgpf-train] stopped during the imitation warm start: it starts over when the command is run again",
              file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
