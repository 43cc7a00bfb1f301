"""The bookkeeping of an lgpf-train run, apart from the algorithm (lgpf_policy.train): the goal sets its episodes
draw, the evaluations, the run folder (log.csv, TensorBoard, curve.png, imitation.csv/png), the actor checkpoints,
the resume point state.pt, the progress bar and publishing a run's best actor."""
from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import shlex
import shutil
import signal
import sys
import time
from pathlib import Path

import numpy as np
import torch

from .checkpoint import CHECKPOINT_DIR, load_actor, make_spec, save_actor
from .networks import Actor, actor_weights


# ----------------------------------------------------------------------------- the episodes' goals

def make_goal_sampler(args, cfg, robots: int):
    """Poisson-disc random goals mixed with built-in shapes resampled to K goals."""
    from lgpf_sim.world.vec_env import MixedGoalSampler, RandomGoalSampler, ShapeGoalSampler
    random_goals = RandomGoalSampler(cfg)
    if args.shape_fraction <= 0:
        return random_goals
    shape_sets = builtin_goal_sets(args.shapes, cfg, robots)
    if not shape_sets:
        return random_goals
    return MixedGoalSampler([random_goals, ShapeGoalSampler(shape_sets)],
                            [1.0 - args.shape_fraction, args.shape_fraction])


def builtin_goal_sets(names, cfg, robots: int) -> list:
    """[G, 2] goal sets of the built-in shapes that fit K robots (shapes too small are skipped)."""
    from lgpf_pattern_synth import SynthConfig, SynthesisError, synthesize
    from lgpf_pattern_synth.builtin_shapes import builtin_shape_names
    sets = []
    synth = SynthConfig(robots=robots, half_width=cfg.half_width, radius=cfg.radius, backend="builtin")
    for name in (names or builtin_shape_names()):
        try:
            sets.append(np.asarray(synthesize(name, synth), dtype=np.float32))
        except SynthesisError:
            continue
    return sets


# ----------------------------------------------------------------------------- evaluation

@torch.no_grad()
def evaluate_actor(actor: Actor, args, cfg, robots: int, episodes: int, seed: int, device) -> dict:
    """Deterministic actor on fixed-seed episodes; the lgpf_sim metrics, mean over episodes."""
    from lgpf_sim.world import metrics
    from lgpf_sim.world.vec_env import VecFormationEnv
    env = VecFormationEnv(num_envs=episodes, num_robots=robots, cfg=cfg,
                          goal_sampler=make_goal_sampler(args, cfg, robots), device=device, seed=seed)
    obs = env.reset()
    goals = env.goals.detach().cpu().numpy().copy()
    trajectory = []
    for _ in range(cfg.episode_steps):
        act, _ = actor(obs)
        _, _, _, info = env.step(act)
        trajectory.append(info["positions"].cpu().numpy())  # before any auto-reset
        obs = env.obs
    traj = np.stack(trajectory, axis=1)  # [B, T, K, 2]
    scores = [metrics.formation_metrics(traj[b], goals[b], cfg.radius) for b in range(episodes)]
    out = {k: [np.nan if m[k] is None else m[k] for m in scores] for k in metrics.METRICS}
    return {k: float(np.mean(v)) for k, v in out.items()}   # a lone robot has no inter-agent distance: nan


def evaluate_counts(actor: Actor, args, worlds: dict, device) -> dict:
    """evaluate_actor at every trained K: the metrics averaged over K, and per K when there are
    several ('<metric>_k<K>' for completion and collisions)."""
    per_k = {K: evaluate_actor(actor, args, cfg, K, args.eval_episodes, args.eval_seed, device)
             for K, cfg in worlds.items()}
    # nanmean: K = 1 has no inter-agent distance (nan), the other K's do
    values = {name: [m[name] for m in per_k.values()] for name in next(iter(per_k.values()))}
    mean = {name: float(np.nanmean(v)) if not np.isnan(v).all() else float("nan") for name, v in values.items()}
    if len(per_k) > 1:
        mean.update({f"{name}_k{K}": m[name] for K, m in per_k.items() for name in ("completion", "collisions")})
    return mean


# ----------------------------------------------------------------------------- checkpoints and the run folder

def spec_for(args, cfg, actor: Actor, trained_robots) -> dict:
    """The actor's spec; an imitation-started actor acts deterministic: that action is what was fitted, and
    the evaluations that chose it act so (evaluate_actor)."""
    deterministic = args.imitation.teacher or (args.init_actor and load_actor(args.init_actor).action == "deterministic")
    return make_spec(cfg, actor.obs_dim, args.hidden, trained_robots, name=args.exp_name,
                     obs_scale=actor.obs_scale.cpu().numpy(),
                     action="deterministic" if deterministic else "sampled", output=actor.output)


def checkpoint_score(args, cfg, m: dict) -> float:
    """What the best checkpoint maximizes: completion, less collisions and (time_weight) time to formation."""
    return (m["completion"] - args.collision_weight * m["collisions"]
            - args.time_weight * m["time_to_formation"] / cfg.episode_steps)


def save_state(path: Path, **state):
    tmp = path.with_name(path.name + ".tmp")
    torch.save(state, tmp)
    os.replace(tmp, path)


def plot_curve(csv_path: Path, png_path: Path, title: str = "", mark: float | None = None) -> None:
    """Evaluation completion and collisions against CPU-minutes, and below them the time to formation;
    mark: CPU-minutes of a shipped actor."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = [r for r in csv.DictReader(open(csv_path)) if r.get("eval/completion")]
    if not rows:
        return
    x = [float(r["cpu_minutes"]) for r in rows]
    fig, (ax, ax3) = plt.subplots(2, 1, figsize=(6, 5), sharex=True, height_ratios=[3, 2])
    ax.plot(x, [float(r["eval/completion"]) for r in rows], "b-", label="completion")
    ax.set_ylabel("completion rate", color="b")
    ax.set_ylim(0, 1.02)
    ax2 = ax.twinx()
    ax2.plot(x, [float(r["eval/collisions"]) for r in rows], "r-", label="collisions")
    ax2.set_ylabel("collisions / episode", color="r")
    ax2.set_ylim(bottom=0)
    ax3.plot(x, [float(r["eval/time_to_formation"]) for r in rows], "k-")
    ax3.set_ylabel("time to formation\n(steps of 0.1 s)")
    ax3.set_xlabel("CPU-minutes")
    for a in (ax, ax3):
        a.grid(alpha=0.3)
        if mark is not None:
            a.axvline(mark, color="g", ls="--", lw=0.8, label="this checkpoint")
    if mark is not None:
        ax.legend(loc="lower right", fontsize=8)
    ax.set_title(title or csv_path.parent.name)
    fig.tight_layout()
    fig.savefig(png_path, dpi=90)
    plt.close(fig)


LOG_COLUMNS = ["env_steps", "updates", "cpu_minutes", "wall_s", "losses/critic_loss", "losses/actor_loss",
               "losses/logit_reg", "losses/anchor_drift", "charts/q_mean", "charts/train_reward", "charts/train_completion",
               "charts/SPS", "eval/completion", "eval/collisions", "eval/inter_agent_distance",
               "eval/time_to_formation", "eval/score"]


class RunBook:
    """A run's folder and counters: log.csv (+ TensorBoard), evaluations, actor checkpoints
    (latest.npz, best.npz), the resume point state.pt (the replay buffer is not saved: hundreds of
    MB; it is refilled) and the progress bar. As a context manager it opens the log and the bar and, however
    the run ends, writes the resume point, the latest actor and the curve."""

    def __init__(self, args, config_path: str | None, cfg, run_dir: Path, learner, counts: list, device,
                 command: str, eval_counts: list | None = None):
        self.args, self.config_path, self.cfg, self.dir, self.learner = args, config_path, cfg, run_dir, learner
        self.command = command   # the run's lgpf-train command (training_command), recorded in its actors
        self.counts = counts     # the K trained at; eval_counts: the K evaluated at (None: the same)
        evaluated = eval_counts or counts
        self.columns = LOG_COLUMNS + ([f"eval/{name}_k{K}" for K in evaluated for name in ("completion", "collisions")]
                                      if len(evaluated) > 1 else [])
        self.device = device
        self.state_path = run_dir / "state.pt"
        self.env_steps, self.updates, self.cpu_before, self.best_score = 0, 0, 0.0, -math.inf
        self.ep_reward, self.ep_completion = [], []
        self.imitation = []   # the DAgger history of an imitation warm start (written with each actor)
        self.csv_path = run_dir / "log.csv"
        self.csv_file = self.writer = self.tb = self.bar = None
        self.progress = True

    def resume(self) -> bool:
        """Counters, networks and RNG states from state.pt when resuming is on and it exists."""
        if not (self.args.resume and self.state_path.exists()):
            return False
        st = torch.load(self.state_path, map_location=self.device, weights_only=False)
        self.learner.load_state_dicts(st)
        self.env_steps, self.updates, self.cpu_before, self.best_score = (
            st["env_steps"], st["updates"], st["cpu_minutes"], st["best_score"])
        self.imitation = st.get("imitation", [])   # a finished warm start is not run again
        torch.set_rng_state(st["torch_rng"])
        np.random.set_state(st["numpy_rng"])
        print(f"[lgpf-train] resumed {self.dir} at {self.env_steps} env steps, {self.updates} updates, "
              f"{self.cpu_before:.1f} CPU-min", file=sys.stderr)
        return True

    def __enter__(self) -> "RunBook":
        from tqdm import tqdm
        self.open_log()
        # a resumed run may stand at or past the total already (the last round overshoots it): never past
        self.bar = tqdm(total=self.args.total_env_steps, initial=min(self.env_steps, self.args.total_env_steps),
                        unit="step", disable=not self.progress, dynamic_ncols=True, mininterval=2.0)
        return self

    def __exit__(self, *exc) -> None:
        self.bar.close()
        self.close()

    def advance(self, steps: int) -> None:
        """steps more transitions collected."""
        self.env_steps += steps
        self.bar.update(min(steps, self.bar.total - self.bar.n))

    def open_log(self) -> None:
        new_csv = not self.csv_path.exists()
        self.csv_file = open(self.csv_path, "a", newline="")
        self.writer = csv.DictWriter(self.csv_file, fieldnames=self.columns)
        if new_csv:
            self.writer.writeheader()
        if self.args.tensorboard:
            try:
                from torch.utils.tensorboard import SummaryWriter
                self.tb = SummaryWriter(str(self.dir / "tb"))
            except Exception:  # tensorboard not installed: CSV only
                self.tb = None
        self.cpu0, self.wall0 = time.process_time(), time.time()
        self.sps_t, self.sps_steps = time.time(), self.env_steps

    def cpu_minutes(self) -> float:
        return self.cpu_before + (time.process_time() - self.cpu0) / 60.0

    def out_of_budget(self) -> bool:
        return bool(self.args.max_cpu_minutes) and self.cpu_minutes() >= self.args.max_cpu_minutes

    def on_rollout(self, reward, completion, done) -> None:
        if done.any():
            self.ep_completion.extend(completion[done].tolist())
        self.ep_reward.append(float(reward.mean()))

    def after_update(self, stats: dict, evaluate) -> None:
        """Every 100 updates a log row; every eval_every_updates an evaluation (evaluate() -> metrics)
        and the actor checkpoints; every save_every_updates the resume point and the curve."""
        args, row = self.args, None
        if self.updates % 100 == 0:
            row = self._training_row(stats)
        if self.updates % args.eval_every_updates == 0:
            m = evaluate()
            score = checkpoint_score(args, self.cfg, m)
            row = row or self._row()
            row.update({f"eval/{k}": v for k, v in m.items()}, **{"eval/score": score})
            self.save_actor("latest", m)
            if score > self.best_score:
                self.best_score = score
                self.save_actor("best", m)
            self.bar.set_postfix(comp=f"{m['completion']:.3f}", coll=f"{m['collisions']:.2f}",
                            best=f"{self.best_score:.3f}", refresh=False)
        if row is not None:
            self._write(row)
        if self.updates % args.save_every_updates == 0:
            self.save_resume_point()
            plot_curve(self.csv_path, self.dir / "curve.png", args.exp_name)

    def _row(self) -> dict:
        return {"env_steps": self.env_steps, "updates": self.updates,
                "cpu_minutes": round(self.cpu_minutes(), 3), "wall_s": round(time.time() - self.wall0, 1)}

    def _training_row(self, stats: dict) -> dict:
        now = time.time()
        row = {"env_steps": self.env_steps, "updates": self.updates, "cpu_minutes": round(self.cpu_minutes(), 3),
               "wall_s": round(now - self.wall0, 1), "losses/critic_loss": stats["critic_loss"],
               "losses/actor_loss": stats["actor_loss"], "losses/logit_reg": stats["logit_reg"],
               "losses/anchor_drift": stats.get("anchor_drift", ""),
               "charts/q_mean": stats["q"],
               "charts/train_reward": float(np.mean(self.ep_reward)) if self.ep_reward else "",
               "charts/train_completion": float(np.mean(self.ep_completion)) if self.ep_completion else "",
               "charts/SPS": round((self.env_steps - self.sps_steps) / max(now - self.sps_t, 1e-9), 1)}
        self.sps_t, self.sps_steps = now, self.env_steps
        self.ep_reward, self.ep_completion = self.ep_reward[-50:], self.ep_completion[-64:]
        return row

    def _write(self, row: dict) -> None:
        self.writer.writerow(row)
        self.csv_file.flush()
        if self.tb is not None:
            for k, v in row.items():
                if "/" in k and v != "":
                    self.tb.add_scalar(k, float(v), self.env_steps)

    def save_actor(self, tag: str, eval_metrics: dict | None = None) -> None:
        args = self.args
        training = {"command": self.command,
                    "config": dataclasses.asdict(args), "cpu_minutes": round(self.cpu_minutes(), 2),
                    "cpu_minutes_inherited": round(self.learner.inherited_cpu_minutes, 2),
                    "env_steps": self.env_steps, "updates": self.updates, "eval": eval_metrics or {},
                    "reward": "paper eq. 7-9" + (f" + {args.coverage_bonus} per covered goal (training only)"
                                                 if args.coverage_bonus else "")
                              + (f" + {args.formation_bonus} per goal once all are covered (training only)"
                                 if args.formation_bonus else "")}
        if self.imitation:
            training["imitation"] = {"teacher": args.imitation.teacher, "iterations": self.imitation}
        actor = self.learner.actor
        save_actor(self.dir / tag, actor_weights(actor), spec_for(args, self.cfg, actor, self.counts), training)

    def save_resume_point(self) -> None:
        save_state(self.state_path, **self.learner.state_dicts(), env_steps=self.env_steps, updates=self.updates,
                   cpu_minutes=self.cpu_minutes(), best_score=self.best_score,
                   torch_rng=torch.get_rng_state(), numpy_rng=np.random.get_state(),
                   args=dataclasses.asdict(self.args), imitation=self.imitation)

    def close(self) -> None:
        """The resume point, the latest actor, the log and the curve, however the run ends."""
        self.save_resume_point()
        self.save_actor("latest")
        self.csv_file.close()
        if self.tb is not None:
            self.tb.close()
        plot_curve(self.csv_path, self.dir / "curve.png", self.args.exp_name)


class StopOnSignals:
    """SIGINT / SIGTERM ask the loop to stop after the current step (the run is then saved)."""

    def __enter__(self):
        self.requested = False
        self.old = {s: signal.signal(s, self._stop) for s in (signal.SIGINT, signal.SIGTERM)}
        return self

    def _stop(self, signum, frame):
        self.requested = True

    def __exit__(self, *exc):
        for s, h in self.old.items():
            signal.signal(s, h)


def write_imitation_log(run_dir: Path, history: list[dict]) -> None:
    """imitation.csv (iteration, beta, samples, loss) and imitation.png (the loss per iteration)."""
    with open(run_dir / "imitation.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["iteration", "beta", "samples", "loss"], extrasaction="ignore")
        writer.writeheader()
        writer.writerows(history)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 3))
    ax.plot([h["iteration"] + 1 for h in history], [h["loss"] for h in history], "bo-")
    ax.set_xlabel("DAgger iteration (then polish passes)")
    ax.set_ylabel("weighted MSE to the teacher's u")
    ax.set_title(f"{run_dir.name}: imitation")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(run_dir / "imitation.png", dpi=90)
    plt.close(fig)


def training_command(config: dict, config_path: str | None, base: dict) -> str:
    """The lgpf-train command that trains with config (an Args as a dict): --config config_path, then a --set for
    each option whose value differs from base's (the Args that config_path alone gives, as a dict: the defaults'
    without a file)."""
    import yaml

    def text(value):   # as --set reads it back (YAML, which reads JSON's 5e-05 as a string): flow-style YAML
        return yaml.safe_dump(value, default_flow_style=True, width=math.inf).removesuffix("\n...\n").strip()
    sets = []
    for key, value in config.items():   # an option since retired (not in base) has no --set that would run
        if key == "imitation":
            sets += [f"imitation.{k}={text(v)}" for k, v in value.items()
                     if k in base["imitation"] and base["imitation"][k] != v]
        elif key in base and base[key] != value:
            sets.append(f"{key}={text(value)}")
    return shlex.join(["lgpf-train", *(["--config", config_path] if config_path else []), *(["--set", *sets] if sets else [])])


def publish(args, name: str, config_path: str | None, config_options: dict | None = None) -> Path:
    """Copies <run>/best.npz (+ .json, curve) to lgpf_policy/data/checkpoints/<name>.*; with config_path, the
    training command recorded is training_command's for it (config_options: the Args that file alone gives)."""
    run_dir = Path(args.runs_dir) / args.exp_name
    src = run_dir / "best.npz"
    if not src.exists():
        raise FileNotFoundError(f"{src} does not exist yet: train first (it appears after the first evaluation)")
    with np.load(src, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    spec = json.loads(str(arrays.pop("spec")))
    spec["name"] = name
    with open(run_dir / "best.json") as f:
        training = json.load(f)["training"]
    if config_path:
        training["command"] = training_command(training["config"], config_path, config_options)
    if "cpu_minutes_inherited" not in training:
        init = Path(args.init_state) if args.init_state else None
        training["cpu_minutes_inherited"] = round(float(torch.load(init, map_location="cpu", weights_only=False)
                                                        ["cpu_minutes"]), 2) if init and init.exists() else 0.0
    dst = save_actor(CHECKPOINT_DIR / name, arrays, spec, training)
    curve = CHECKPOINT_DIR / f"{name}_curve.png"
    curve.unlink(missing_ok=True)   # a curve of the actor this one replaces must not stay beside it
    plot_curve(run_dir / "log.csv", curve, name, mark=training.get("cpu_minutes"))
    if not curve.exists() and (run_dir / "imitation.png").exists():   # an imitation-only run: its DAgger curve
        shutil.copyfile(run_dir / "imitation.png", curve)
    return dst
