"""A run as it was recorded (ROS-free): the per-step trajectory rebuilt from pose messages, split into the
chain's goal sets, scored with the four metrics, and drawn as frames, a GIF and a final-formation panel.
lgpf-up's monitor and lgpf-replay feed it; the gym envs draw with draw_frame, so every picture matches.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lgpf_sim.world.metrics import colliding_robots, completion_rate, formation_metrics


@dataclass
class Segment:
    """One goal set of the chain and the trajectory steps recorded while it was the goal set."""
    goals: np.ndarray
    label: str
    start_step: int
    wall_start: float
    formed_wall: float | None = None
    shape: int = 1
    """its place in the chain of the prompt that made it (1-based) ..."""
    shapes: int = 1
    """... and that chain's length"""


class TrajectoryRecorder:
    """Rebuilds the per-step trajectory [T, K, 2] from /robot_<i>/pose messages stamped in sim time.

    A step is round(stamp / dt); a robot missing from a step (best-effort drop) keeps its last position.
    """

    def __init__(self, robots: int, dt: float):
        self.robots, self.dt = robots, dt
        self.latest = np.full((robots, 2), np.nan)
        self.rows: dict[int, np.ndarray] = {}
        self.last_step = -1
        self.segments: list[Segment] = []

    def on_pose(self, i: int, stamp: float, x: float, y: float) -> None:
        step = int(round(stamp / self.dt))
        self.latest[i] = (x, y)
        if step not in self.rows:
            if step < self.last_step:
                return  # a late message of a finished step
            self.rows[step] = self.latest.copy()
            self.last_step = step
        self.rows[step][i] = (x, y)

    def on_goals(self, goals, label: str, wall: float, shape: int = 1, shapes: int = 1) -> None:
        self.segments.append(Segment(np.asarray(goals, float).reshape(-1, 2), label, self.last_step + 1, wall,
                                     shape=shape, shapes=shapes))

    def trajectory(self, index: int) -> np.ndarray:
        """[T, K, 2] of segment index (rows with a robot never seen are left out)."""
        seg = self.segments[index]
        end = self.segments[index + 1].start_step if index + 1 < len(self.segments) else math.inf
        steps = sorted(s for s in self.rows if seg.start_step <= s < end)
        rows = [self.rows[s] for s in steps if np.all(np.isfinite(self.rows[s]))]
        return np.array(rows).reshape(-1, self.robots, 2)

    def metrics(self, index: int, radius: float) -> dict:
        seg = self.segments[index]
        traj = self.trajectory(index)
        if len(traj) == 0 or len(seg.goals) == 0:
            return {"shape": seg.label, "steps": int(len(traj)), "completion": None}
        return {
            "shape": seg.label,
            "goals": int(len(seg.goals)),
            "steps": int(len(traj)),
            **formation_metrics(traj, seg.goals, radius),
            "formed": seg.formed_wall is not None,
            "wall_seconds": None if seg.formed_wall is None else round(seg.formed_wall - seg.wall_start, 2),
        }


def named_shape(values: dict) -> tuple[str, int, int]:
    """(label, shape, shapes) of the goal set a synth node status names (its goals_stamp): the part of
    the prompt that made it, whoever sent that prompt (lgpf-up, the live view, `ros2 topic pub`), and
    its place in that prompt's chain; ("", 0, 0) from a synth node that does not say."""
    def number(key):
        return int(values[key]) if str(values.get(key, "")).isdigit() else 0
    return values.get("goals_prompt", ""), number("shape"), number("shapes")


def shape_label(named: tuple[str, int, int], labels: list[str], goal_set: int) -> tuple[str, int, int]:
    """named (named_shape's) where the synth node said; else the goal_set-th (1-based) shape of labels,
    the chain of the prompt given on the command line (or the first prompt in a bag)."""
    if named[0] and named[1] >= 1:
        return named[0], named[1], max(named[1], named[2])
    k = min(goal_set, len(labels)) if labels else 1
    return (labels[k - 1] if labels else "?"), k, max(len(labels), 1)


def draw_frame(goals, pos, caption: str, half_width: float, radius: float, size: int = 480):
    """One PIL image: the arena's edge, the robots (blue; red while closer than 2R to another), the goals
    as hollow green rings over them (a covered goal stays visible), and under it the caption, one or more
    lines in the largest of Pillow's scalable sizes (15 .. 10 px) that fits the width. A 20 px margin
    keeps a robot at the edge whole."""
    from PIL import Image, ImageDraw, ImageFont

    lines = caption.split("\n")
    font = next(f for f in (ImageFont.load_default(size=s) for s in (15, 14, 13, 12, 11, 10))
                if max(f.getlength(line) for line in lines) <= size - 16 or f.size == 10)
    scale = (size - 40) / (2 * half_width)

    def px(x, y):
        return 20 + (x + half_width) * scale, 20 + (half_width - y) * scale

    img = Image.new("RGB", (size, size + len(lines) * (font.size + 2) + 10), "white")
    d = ImageDraw.Draw(img)
    d.rectangle([*px(-half_width, half_width), *px(half_width, -half_width)], outline=(120, 120, 120))
    r = radius * scale
    hit = colliding_robots(pos, radius)
    for (x, y), h in zip(pos, hit):
        cx, cy = px(x, y)
        d.ellipse([cx - r, cy - r, cx + r, cy + r], fill=(220, 30, 30) if h else (40, 90, 220))
    for gx, gy in goals:
        cx, cy = px(gx, gy)
        d.ellipse([cx - r, cy - r, cx + r, cy + r], outline=(20, 150, 40), width=2)
    d.multiline_text((8, size + 4), caption, fill=(0, 0, 0), font=font, spacing=2)
    return img


def write_gif(frames, path: Path, frame_ms: int) -> Path:
    """The frames (PIL images) as a looping GIF, frame_ms milliseconds each."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    frames[0].save(path, save_all=True, append_images=frames[1:], loop=0, duration=max(20, int(frame_ms)))
    return Path(path)


def _caption(recorder, k, t, pos, radius):
    seg = recorder.segments[k]
    done = completion_rate(pos, seg.goals, radius) if len(seg.goals) else 0.0
    return f"shape {seg.shape}/{seg.shapes} {seg.label!r}   t = {t * recorder.dt:5.1f} s   completion {done:.2f}"


def write_recording(recorder: TrajectoryRecorder, path: Path, half_width: float, radius: float,
                    max_frames: int = 240) -> list[Path]:
    """A GIF (path.gif, at twice the simulated speed) of the whole run, and a PNG (path.png) with the
    final formation of each shape side by side."""
    from PIL import Image

    trajectories = [recorder.trajectory(k) for k in range(len(recorder.segments))]
    items = [(k, t) for k, traj in enumerate(trajectories) for t in range(len(traj))]
    if not items:
        return []
    path.parent.mkdir(parents=True, exist_ok=True)
    written = []
    if path.suffix.lower() == ".gif":
        stride = max(1, math.ceil(len(items) / max_frames))
        picked = items[::stride] + ([items[-1]] if (len(items) - 1) % stride else [])
        frames = [draw_frame(recorder.segments[k].goals, trajectories[k][t],
                             _caption(recorder, k, t, trajectories[k][t], radius), half_width, radius)
                  for k, t in picked]
        written.append(write_gif(frames, path, 1000 * recorder.dt * stride / 2))
    finals = [draw_frame(recorder.segments[k].goals, traj[-1], _caption(recorder, k, len(traj) - 1, traj[-1], radius),
                         half_width, radius) for k, traj in enumerate(trajectories) if len(traj)]
    panel = Image.new("RGB", (sum(f.width for f in finals), finals[0].height), "white")
    for n, f in enumerate(finals):
        panel.paste(f, (n * f.width, 0))
    png = path.with_suffix(".png")
    panel.save(png)
    written.append(png)
    return written


def print_shape_metrics(shapes: list[dict]) -> None:
    """One line per shape of the chain: its four metrics (lgpf-up's summary and lgpf-replay's)."""
    for m in shapes:
        if m.get("completion") is None:
            print(f"  {m['shape']!r}: no steps recorded")
            continue
        iad = m["inter_agent_distance"]
        print(f"  {m['shape']!r}: completion {m['completion']:.3f}, collisions {m['collisions']}, "
              f"inter-agent distance {'n/a' if iad is None else f'{iad:.2f}'} R, time to formation "
              f"{m['time_to_formation']} of {m['steps']} steps")
