"""Table I of the paper, reproduced: the learned policies and the classical baselines on the same
fixed-seed episodes, scored with lgpf_sim.world.metrics, the paper's figures beside ours.

    lgpf-eval --robots 10 20 30 --episodes 100                       # the shipped actor beside PIC, ORCA, CAPT
    lgpf-eval --robots 10 20 30 --episodes 100 --controllers pic maddpg orca   # the paper's Table I rows
    lgpf-eval --robots 20 --episodes 20 --controllers imitation_claims capt --shapes "the letter E" "a heart"
    lgpf-eval ... --json     # only {"<K>": {"<controller>": {metric: mean}}} on stdout

Writes <out>/eval.md (the tables), eval.csv (mean/std per K, controller), episodes.csv (every
episode), bars.png, one GIF per controller of an episode on a letter shape, and report.html (the
tables, bars and GIFs in one file).
"""
from __future__ import annotations

import argparse
import csv
import json
import re
import sys
from pathlib import Path

import numpy as np
from lgpf_sim.safety.pipeline import SafetyPipeline
from lgpf_sim.world import baselines
from lgpf_sim.world import episodes as lgpf_episodes
from lgpf_sim.world.config import shipped_observation
from lgpf_sim.world.metrics import METRICS, formation_metrics
from lgpf_sim.world.observation_kinds import KINDS

from .checkpoint import CheckpointError, default_checkpoint, resolve_checkpoint

HEADERS = {"completion": "completion", "collisions": "collisions",
           "inter_agent_distance": "inter-agent dist (R)", "time_to_formation": "time to formation (steps)"}
PAPER_ROWS = {"pic": "LGPF", "maddpg": "MADDPG", "orca": "ORCA"}
LEARNED = {"shipped": (None, None), "pic": ("pic", "paper"), "maddpg": ("maddpg", "paper"), "imitation_claims": ("imitation", "sensed_claims"),
           "imitation_pic": ("pic", "sensed_assigned"), "imitation_assigned": ("imitation", "sensed_assigned")}
"""controller name -> (checkpoint family, observation kind it reads: lgpf_sim.world.observation_kinds.KINDS): which
shipped actor serves it; (None, None): the one the nodes run for K by default."""
ALGORITHMS = {"shipped": "the shipped actor for K, what the nodes run with no flags (lgpf_sim.world.config."
                         "SHIPPED_OBSERVATIONS)",
              "pic": "MADDPG + PIC, paper observation (the paper's method)",
              "maddpg": "MADDPG, MLP critic, paper observation (the paper's baseline)",
              "imitation_claims": f"imitation (DAgger from free-goal ORCA), {KINDS['sensed_claims'].spec}",
              "imitation_pic": "imitation + MADDPG/PIC (imitation_assigned fine-tuned, "
                               f"config/train/imitation_pic.yaml), {KINDS['sensed_assigned'].spec}",
              "imitation_assigned": "imitation (imitation_claims DAgger-tuned to assigned-goal ORCA on the "
                                    "assignment slot, sensing 8 m, config/train/imitation_assigned_wide.yaml), "
                                    f"{KINDS['sensed_assigned'].spec}",
              "imitation_claims_assigned": "imitation_claims reading sensed/4 with its free-goal slot from the "
                                           "neighbourhood assignment (lgpf_policy.assigned_orca.AssignedSlotPolicy)",
              "orca": "ORCA after a central assignment", "capt": "CAPT: central optimal assignment",
              "greedy": "greedy nearest goal", "local_orca": "decentralized ORCA, nearest goal",
              "free_goal_orca": "decentralized ORCA, nearest free goal (imitation_claims' teacher)",
              "assigned_orca": "decentralized ORCA, each robot's goal of the optimal assignment among the robots it "
                               "senses (lgpf_policy.assigned_orca)"}
"""controller name -> the algorithm that made its rows (printed under every table)."""
DEFAULT_CONTROLLERS = ["shipped", "pic", "free_goal_orca", "orca", "capt"]
"""lgpf-eval's default set: the shipped actor for K, the paper's PIC, a decentralized ORCA and the central limits.
The paper's Table I rows alone: --controllers pic maddpg orca."""
BASELINES = {"orca": "OrcaController", "capt": "CaptController", "greedy": "GreedyController",
             "local_orca": "LocalOrcaController", "free_goal_orca": "FreeGoalOrcaController"}


class EvaluationError(Exception):
    """The evaluation cannot run as asked (unknown controller, missing checkpoint or module)."""


def paper_table() -> dict:
    """Table I of the paper: {K: {row: [completion, collisions, inter-agent distance]}}."""
    path = Path(__file__).resolve().parent / "data" / "paper_table1.json"
    with open(path) as f:
        return {int(k): v for k, v in json.load(f).items()}


def checkpoint_for(kind: str, robots: int, overrides: dict) -> str:
    """The shipped checkpoint of a learned controller at K robots: of its family and observation,
    <family>_k<K> when shipped, else the one trained at the nearest robot count ('shipped': the nodes' default
    for K)."""
    if kind in overrides:
        return overrides[kind]
    family, observation = LEARNED[kind]
    try:
        return default_checkpoint(robots, family, observation)
    except CheckpointError as e:
        raise EvaluationError(f"no shipped checkpoint for controller {kind!r} ({e}); pass --checkpoint "
                              f"{kind}=PATH") from None


class SafeController:
    """Wraps a controller: its offsets pass through lgpf_sim.safety.pipeline.SafetyPipeline (the
    finishing assist, then the shield), as on the sim node."""

    def __init__(self, inner, cfg, shield: bool, assist: float | None):
        self.inner, self.cfg = inner, cfg
        self.safety = SafetyPipeline.build(cfg, shield=shield, assist=assist)
        self.name = inner.name + ("+assist" if assist is not None else "") + ("+shield" if shield else "")
        self.steps = 0

    def reset(self, starts, goals):
        """A new episode: the assist starts again, the shield's counters count this episode."""
        self.inner.reset(starts, goals)
        self.safety.new_goals(0.0)
        if self.safety.shield is not None:
            self.safety.shield.reset()
        self.steps = 0

    def act(self, pos, vel, goals, obs):
        u = self.safety.team(pos, vel, goals, self.inner.act(pos, vel, goals, obs), self.steps * self.cfg.dt)
        self.steps += 1
        return u


def make_controller(name: str, robots: int, cfg, overrides: dict, shield: bool, action: str = "auto",
                    assist: float | None = None):
    """A controller by name; action: how learned ones act ('auto': as their checkpoint declares,
    'sampled' or 'deterministic'); a deterministic one is named <name>(deterministic)."""
    if name in LEARNED:
        from .checkpoint import load_actor
        from .controllers import PolicyController
        actor = load_actor(checkpoint_for(name, robots, overrides))
        mode = actor.action if action == "auto" else action
        ctrl = PolicyController(actor, cfg, sample_seed=robots if mode == "sampled" else None)
        ctrl.name = name + ("" if mode == "sampled" else "(deterministic)")
    elif name == "imitation_claims_assigned":   # the shipped actor, its free-goal slot from the assignment
        from .assigned_orca import AssignedSlotPolicy
        ctrl = AssignedSlotPolicy(checkpoint_for("imitation_claims", robots, overrides) if name not in overrides
                                  else overrides[name], cfg)
    elif name == "assigned_orca":   # the teacher of lgpf_policy, at its measured settings
        from .assigned_orca import AssignedGoalOrcaController
        ctrl = AssignedGoalOrcaController(cfg)
        ctrl.name = name
    elif name in BASELINES:
        ctrl = getattr(baselines, BASELINES[name])(cfg)
        ctrl.name = name
    else:
        raise EvaluationError(f"unknown controller {name!r}; choose from "
                              f"{', '.join((*LEARNED, *BASELINES, 'assigned_orca', 'imitation_claims_assigned'))}")
    return SafeController(ctrl, cfg, shield, assist) if shield or assist is not None else ctrl


def episode_sets(robots: int, episodes: int, cfg, shapes, seed: int):
    """lgpf_sim.world.episodes.episode_sets: random Poisson-disc goals (4.5 R apart, as the authors
    trained) or, with shapes, the built-in synthesizer's goal sets of those prompts in turn."""
    return lgpf_episodes.episode_sets(robots, episodes, cfg, seed, shape_goal_sets(shapes, robots, cfg))


def shape_goal_sets(prompts, robots: int, cfg) -> list:
    """[(prompt, goals [K, 2])] from lgpf_pattern_synth's built-in backend in cfg's arena."""
    if not prompts:
        return []
    from lgpf_pattern_synth import SynthConfig, SynthesisError, synthesize
    synth = SynthConfig(robots=robots, half_width=cfg.half_width, radius=cfg.radius, backend="builtin")
    sets = []
    for p in prompts:
        try:
            sets.append((p, np.asarray(synthesize(p, synth), dtype=np.float64)))
        except SynthesisError as e:   # a shape the built-in cannot draw, or one that does not fit K
            raise EvaluationError(f"--shapes {p!r} at K = {robots}: {e} (quote each prompt: "
                                  f"--shapes \"the letter E\" \"a heart\")") from None
    return sets


def score_episode(trajectory, goals, radius) -> dict:
    """lgpf_sim.world.metrics.formation_metrics as floats (the per-episode rows of episodes.csv); a metric that
    is undefined (the inter-agent distance of a single robot) is nan."""
    return {k: float("nan") if v is None else float(v) for k, v in formation_metrics(trajectory, goals, radius).items()}


def evaluate(robots_list, episodes, controllers, world, shapes=(), seed=0, overrides=None, shield=False,
             progress=True, action="auto", assist=None, density_robots=0):
    """Returns (summary {K: {controller: {metric: (mean, std)}}}, per-episode rows). density_robots > 0:
    K above it run in an arena grown to the density world has at that K (WorldConfig.for_robots)."""
    from lgpf_sim.world.controllers import run_episode
    overrides = overrides or {}
    summary, rows = {}, []
    for K in robots_list:
        cfg = world.for_robots(K, density_robots) if density_robots else world
        sets = episode_sets(K, episodes, cfg, shapes, seed)
        summary[K] = {}
        for name in controllers:
            ctrl = make_controller(name, K, cfg, overrides, shield, action, assist)
            scores = []
            for e, (label, starts, goals) in enumerate(sets):
                traj = run_episode(ctrl, starts, goals, cfg)
                s = score_episode(traj, goals, cfg.radius)
                scores.append(s)
                rows.append({"robots": K, "controller": ctrl.name, "episode": e, "goals": label, **s})
            summary[K][name] = {m: (float(np.mean([s[m] for s in scores])), float(np.std([s[m] for s in scores])))
                                for m in METRICS}
            if progress:
                m = summary[K][name]
                print(f"[lgpf-eval] K={K} {ctrl.name}: completion {m['completion'][0]:.3f}, "
                      f"collisions {m['collisions'][0]:.2f}", file=sys.stderr)
    return summary, rows


def markdown_tables(summary, episodes, shapes, shield, action="auto", cfg=None, assist=None, overrides=None) -> str:
    paper = paper_table()
    spacing = 4.5 if cfg is None else cfg.goal_spacing / cfg.radius
    goals = "shapes: " + ", ".join(shapes) if shapes else f"random Poisson-disc goals ({spacing:.3g} R apart)"
    lines = []
    for K, by_ctrl in summary.items():
        steps = f", {cfg.episode_steps} steps" if cfg is not None and cfg.episode_steps != 75 else ""
        helped = f", assist after {assist:g} s" if assist is not None else ""
        lines.append(f"### K = {K} ({episodes} episodes{steps}, {goals}{', shield on' if shield else ''}{helped}"
                     f"{'' if action == 'auto' else ', learned policies ' + action}; mean ± std; "
                     f"paper = Table I of the LGPF paper)")
        lines.append("")
        lines.append("| controller | completion | paper | collisions | paper | inter-agent dist (R) | paper "
                     "| time to formation (steps) |")
        lines.append("| --- | --- | --- | --- | --- | --- | --- | --- |")
        for name, m in by_ctrl.items():
            ref = paper.get(K, {}).get(PAPER_ROWS.get(name, ""), None) if not shapes else None
            p = [f"{ref[0]:.3f}", f"{ref[1]:.2f}", f"{ref[2]:.2f}"] if ref else ["–", "–", "–"]
            lines.append(f"| {name}{'+assist' if assist is not None else ''}{'+shield' if shield else ''} | {m['completion'][0]:.3f} ± {m['completion'][1]:.3f} "
                         f"| {p[0]} | {m['collisions'][0]:.2f} ± {m['collisions'][1]:.2f} | {p[1]} "
                         f"| {m['inter_agent_distance'][0]:.2f} ± {m['inter_agent_distance'][1]:.2f} | {p[2]} "
                         f"| {m['time_to_formation'][0]:.1f} ± {m['time_to_formation'][1]:.1f} |")
        lines.append("")
    lines.extend(made_by(summary, overrides))
    return "\n".join(lines)


def made_by(summary, overrides=None) -> list[str]:
    """One line per controller of the tables: the algorithm and, for learned ones, the checkpoint that ran."""
    lines = []
    for name in next(iter(summary.values())):
        what = ALGORITHMS.get(name, name)
        if name in LEARNED:
            ran = {K: Path(str(checkpoint_for(name, K, overrides or {}))).stem for K in summary}
            what += "; checkpoint " + (next(iter(ran.values())) if len(set(ran.values())) == 1 else
                                       ", ".join(f"{c} at K = {K}" for K, c in ran.items()))
        lines.append(f"- {name}: {what}")
    return lines + [""]


def write_outputs(out_dir: Path, summary, rows, markdown):
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "eval.md").write_text(markdown + "\n")
    with open(out_dir / "eval.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["robots", "controller"] + [f"{m}_{s}" for m in METRICS for s in ("mean", "std")])
        for K, by_ctrl in summary.items():
            for name, m in by_ctrl.items():
                w.writerow([K, name] + [f"{v:.6g}" for met in METRICS for v in m[met]])
    with open(out_dir / "episodes.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["robots", "controller", "episode", "goals", *METRICS])
        w.writeheader()
        w.writerows(rows)
    bar_chart(summary, out_dir / "bars.png")


def bar_chart(summary, path: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    Ks = list(summary)
    ctrls = list(next(iter(summary.values())))
    from lgpf_ros.html_report import zero_based_ylim
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    width = 0.8 / max(1, len(ctrls))
    for ax, metric in zip(axes, ("completion", "collisions", "inter_agent_distance")):
        for i, c in enumerate(ctrls):
            means = [summary[K][c][metric][0] for K in Ks]
            stds = [summary[K][c][metric][1] for K in Ks]
            # every metric is >= 0: the lower whisker stops at 0 (mean - std may be negative)
            yerr = [np.minimum(stds, np.maximum(means, 0.0)), stds]
            ax.bar(np.arange(len(Ks)) + i * width - 0.4 + width / 2, means, width, yerr=yerr, capsize=2, label=c)
        ax.set_xticks(np.arange(len(Ks)), [f"K={K}" for K in Ks])
        ax.set_title(HEADERS[metric])
        if metric == "collisions":
            ax.set_yscale("symlog", linthresh=1.0)
        zero_based_ylim(ax, [summary[K][c][metric][0] + summary[K][c][metric][1] for K in Ks for c in ctrls])
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def render_gif(trajectory, goals, cfg, path: Path, title: str, size: int = 320):
    """Animated GIF of one episode, drawn as lgpf-up draws a run (lgpf_sim.world.recording.draw_frame):
    the title and the step under each frame."""
    from lgpf_sim.world.recording import draw_frame, write_gif
    frames = [draw_frame(goals, trajectory[t], f"{title}\nstep {t}", cfg.half_width, cfg.radius, size)
              for t in range(len(trajectory))]
    write_gif(frames, path, 80)


def file_name(name: str) -> str:
    """name with only letters, digits, '.', '-' and '_' (imitation_claims(deterministic) ->
    imitation_claims_deterministic): a file name no shell or URL needs quoting for."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_") or "controller"


def episode_gifs(out_dir: Path, controllers, robots, cfg, shape, seed, overrides, shield, action="auto",
                 assist=None):
    from lgpf_sim.world.controllers import run_episode
    try:
        label, starts, goals = episode_sets(robots, 1, cfg, [shape], seed)[0]
    except Exception as e:  # synthesis unavailable or the shape does not fit: a random goal set
        print(f"[lgpf-eval] GIF on {shape!r} not possible ({e}); using random goals", file=sys.stderr)
        label, starts, goals = episode_sets(robots, 1, cfg, [], seed)[0]
    paths = []
    for name in controllers:
        ctrl = make_controller(name, robots, cfg, overrides, shield, action, assist)
        traj = run_episode(ctrl, starts, goals, cfg)
        p = out_dir / f"episode_{file_name(ctrl.name)}_k{robots}.gif"
        render_gif(traj, goals, cfg, p, f"{ctrl.name} K={robots} {label}")
        paths.append(p)
    return paths


def json_summary(summary) -> dict:
    """DESIGN.md's command contract: {"<K>": {"<controller>": {metric: mean}}}."""
    return {str(K): {c: {m: v[m][0] for m in METRICS} for c, v in by_ctrl.items()} for K, by_ctrl in summary.items()}


def argument_parser() -> argparse.ArgumentParser:
    """lgpf-eval's command line."""
    p = argparse.ArgumentParser(prog="lgpf-eval", description=__doc__.split("\n\n")[0])
    p.add_argument("--robots", type=int, nargs="+", default=[10, 20, 30], help="robot counts K")
    p.add_argument("--episodes", type=int, default=100, help="episodes per K (the same for every controller)")
    p.add_argument("--controllers", nargs="+", default=DEFAULT_CONTROLLERS,
                   help="shipped (the actor the nodes run for K: imitation_assigned_small at K = 1-6, imitation_assigned "
                        "at 7-100, imitation_claims above), imitation_claims, imitation_assigned, pic, maddpg (the paper's, shipped checkpoints), "
                        "imitation_pic (imitation + MADDPG/PIC, the RL stage: a pic_* checkpoint reading sensed/5, "
                        "none shipped: --checkpoint imitation_pic=resume/imitation_pic/best.npz), "
                        "local_orca, free_goal_orca (decentralized), orca, capt, greedy (lgpf_sim.world.baselines), "
                        "assigned_orca (decentralized, lgpf_policy.assigned_orca), imitation_claims_assigned ("
                        "imitation_claims, its free-goal slot from assigned_orca's assignment); "
                        f"default: {' '.join(DEFAULT_CONTROLLERS)}; the paper's Table I: pic maddpg orca")
    p.add_argument("--shapes", nargs="*", default=[], help="prompts for lgpf_pattern_synth's built-in "
                   "backend (e.g. 'the letter E' 'a heart'); default: random Poisson-disc goals")
    p.add_argument("--shield", action="store_true", help="filter every controller through lgpf_sim.safety.shield.SafetyShield")
    p.add_argument("--assist", type=float, nargs="?", const=10.0, default=None, metavar="PATIENCE",
                   help="pass every controller through lgpf_sim.safety.assist.FinishingAssist (before the shield): "
                        "robots off every goal for PATIENCE s (default 10) are pulled to the uncovered goals; "
                        "longer than the 7.5 s episode it changes nothing, so use it with --world episode_steps=600")
    p.add_argument("--action", choices=("auto", "sampled", "deterministic"), default="auto",
                   help="how learned controllers act: auto (the default, as their checkpoint declares and the "
                   "nodes act: MADDPG-trained actors sampled, imitation-started ones deterministic), sampled "
                   "(the Gumbel-softmax samples, seeded) or deterministic (softmax)")
    p.add_argument("--checkpoint", nargs="*", default=[], metavar="CTRL=PATH",
                   help="use these checkpoints instead of the shipped ones, e.g. pic=runs/pic_k10/best.npz")
    p.add_argument("--seed", type=int, default=0, help="seed of the episode set")
    p.add_argument("--out", default="out/eval", help="folder for eval.md, report.html, eval.csv, bars.png and GIFs")
    p.add_argument("--gif-shape", default="the letter R", help="shape of the GIF episodes ('' for none)")
    p.add_argument("--json", action="store_true", help="print only the JSON means on stdout")
    p.add_argument("--world", nargs="*", default=[], metavar="KEY=VALUE",
                   help="WorldConfig overrides of the nodes' world (the shipped actor's observation for the first K, "
                        "and its sensing radius; learned controllers always get the observation their checkpoint reads)")
    p.add_argument("--density-robots", type=int, default=0, metavar="N",
                   help="K above N run in an arena grown to the density of N robots (half-width x sqrt(K/N)); "
                        "0: every K in the same arena")
    return p


def main(argv=None):
    ns = argument_parser().parse_args(argv)
    import yaml
    from lgpf_sim.world.config import WorldConfig
    try:
        bad = [kv for kv in ns.world if "=" not in kv]
        if bad:
            raise EvaluationError(f"--world wants KEY=VALUE, got {bad[0]!r}")
        cfg = WorldConfig.from_mapping({**shipped_observation(ns.robots[0]), **{k: yaml.safe_load(v) for k, v in
                                                                 (kv.split("=", 1) for kv in ns.world)}}, "--world")
        overrides = {}
        for kv in ns.checkpoint:
            if "=" not in kv:
                raise EvaluationError(f"--checkpoint wants CTRL=PATH, got {kv!r}")
            k, v = kv.split("=", 1)
            resolve_checkpoint(v)
            overrides[k] = v
        if ns.density_robots < 0:
            raise EvaluationError(f"--density-robots wants N >= 0 (0: every K in the same arena), "
                                  f"got {ns.density_robots}")
        # the arena of the first K (grown with --density-robots): its controllers are checked, its GIF drawn
        first_cfg = cfg.for_robots(ns.robots[0], ns.density_robots) if ns.density_robots else cfg
        for robots in ns.robots:   # fail before any episode runs: every controller at every K, in its arena
            robots_cfg = cfg.for_robots(robots, ns.density_robots) if ns.density_robots else cfg
            for c in ns.controllers:
                try:
                    make_controller(c, robots, robots_cfg, overrides, ns.shield, assist=ns.assist)
                except CheckpointError as e:
                    raise EvaluationError(f"controller {c} at K = {robots}: {e} (leave {c} out of --controllers, "
                                          f"or pass --checkpoint {c}=PATH)") from None
        summary, rows = evaluate(ns.robots, ns.episodes, ns.controllers, cfg, ns.shapes, ns.seed, overrides,
                                 ns.shield, progress=not ns.json, action=ns.action, assist=ns.assist,
                                 density_robots=ns.density_robots)
        markdown = markdown_tables(summary, ns.episodes, ns.shapes, ns.shield, ns.action, cfg,
                                   ns.assist, overrides)
        out = Path(ns.out)
        write_outputs(out, summary, rows, markdown)
        gifs = episode_gifs(out, ns.controllers, ns.robots[0], first_cfg, ns.gif_shape, ns.seed, overrides, ns.shield,
                            ns.action, ns.assist) if ns.gif_shape else []
        from lgpf_ros.html_report import write_markdown_report
        write_markdown_report(out / "report.html", "lgpf-eval", markdown, [out / "bars.png", *gifs],
                              intro=["lgpf-eval " + " ".join(argv if argv is not None else sys.argv[1:])])
    except (EvaluationError, CheckpointError, ValueError) as e:
        print(f"lgpf-eval: error: {e}", file=sys.stderr)
        return 2
    if ns.json:
        print(json.dumps(json_summary(summary)))
        print(markdown, file=sys.stderr)
    else:
        print(markdown)
        print(f"(written: {out}/eval.md, report.html, eval.csv, episodes.csv, bars.png"
              + (", episode_*.gif)" if ns.gif_shape else ")"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
