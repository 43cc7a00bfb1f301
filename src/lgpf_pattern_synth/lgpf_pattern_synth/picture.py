"""The PNG of a synthesized pattern (lgpf-synth --png): the paper-style box image of its points in
the image frame (quality.render.box_image, what CLIP scores) and, beside it, the K goals in world
units."""
import numpy as np

from .image_frame import IMAGE_SIZE
from .quality.render import box_image


def write_png(path, result, half_width, radius):
    """Two panels: the box image of the pattern, and the K goals (robot-sized discs) in the arena."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 5.2))
    left.imshow(np.asarray(box_image(result.image_points)))
    left.set_title(f"pattern: {len(result.image_points)} boxes ({IMAGE_SIZE}x{IMAGE_SIZE} image)", fontsize=10)
    ticks = [round(IMAGE_SIZE * f) for f in (0, 0.25, 0.5, 0.75)] + [IMAGE_SIZE - 1]
    left.set_xticks(ticks)
    left.set_yticks(ticks)
    goals = np.asarray(result.goals)
    for x, y in goals:
        right.add_patch(plt.Circle((x, y), radius, color="tab:blue", alpha=0.8))
    right.add_patch(plt.Rectangle((-half_width, -half_width), 2 * half_width, 2 * half_width,
                                  fill=False, color="black", lw=1))
    pad = 0.05 * half_width
    right.set_xlim(-half_width - pad, half_width + pad)
    right.set_ylim(-half_width - pad, half_width + pad)
    right.set_aspect("equal")
    right.grid(alpha=0.3)
    right.set_xlabel("x (world units)")
    right.set_ylabel("y (world units)")
    right.set_title(f"{len(goals)} goals, frame world (disc = robot radius {radius:g})", fontsize=10)
    fig.suptitle(f"{result.prompt!r} ({result.backend})", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
