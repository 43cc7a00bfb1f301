"""Pictures of a synthesized pattern: the paper-style box image (black 20x20 boxes on a white
512x512 image) and, beside it, the K goals in world units."""
import numpy as np

BOX_PX = 20


def box_image(image_points, size=512):
    """The paper's rendering (also what CLIP scores): a PIL image with one black box per point."""
    from PIL import Image, ImageDraw
    img = Image.new("RGB", (size, size), "white")
    draw = ImageDraw.Draw(img)
    half = BOX_PX / 2.0
    for x, y in np.asarray(image_points, dtype=float).reshape(-1, 2):
        draw.rectangle([x - half, y - half, x + half - 1, y + half - 1], fill="black")
    return img


def write_png(path, result, half_width, radius):
    """Two panels: the box image of the pattern, and the K goals (robot-sized discs) in the arena."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 5.2))
    left.imshow(np.asarray(box_image(result.image_points)))
    left.set_title(f"pattern: {len(result.image_points)} boxes (512x512 image)", fontsize=10)
    left.set_xticks([0, 128, 256, 384, 511])
    left.set_yticks([0, 128, 256, 384, 511])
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
