"""Patterns as pictures, the way the paper shows and scores them: a white image of the image frame
(image_frame.py) with a BOX_PX x BOX_PX black box centred on each point."""
import numpy as np

from ..image_frame import BOX_PX, IMAGE_SIZE, normalized

SPAN_PX = 444.0   # a shape's larger side at the nominal placement: IMAGE_SIZE * 2.6 / 3.0


def fit_to_image(points, size=IMAGE_SIZE, span=SPAN_PX, flip_y=False):
    """Centres a point set in the image and scales its larger side to `span` pixels.

    Goals in world units (y up) need flip_y=True; LLM answers are image coordinates already.
    Scoring on the fitted picture makes the scores independent of where and how large a pattern
    was placed, as the synthesizer centres and scales every shape anyway."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2).copy()
    if flip_y:
        pts[:, 1] = -pts[:, 1]
    if len(pts) == 0:
        return pts
    return normalized([pts], span / 2.0)[0] + size / 2.0


def box_image_array(points, size=IMAGE_SIZE, box=BOX_PX):
    """uint8 [size, size] grey image: 255 background, 0 in every box (boxes are clipped)."""
    img = np.full((size, size), 255, dtype=np.uint8)
    half = box / 2.0
    for x, y in np.asarray(points, dtype=float).reshape(-1, 2):
        x0, x1 = int(round(x - half)), int(round(x + half))
        y0, y1 = int(round(y - half)), int(round(y + half))
        img[max(y0, 0):max(min(y1, size), 0), max(x0, 0):max(min(x1, size), 0)] = 0
    return img


def box_image(points, size=IMAGE_SIZE, box=BOX_PX):
    """The same picture as an RGB PIL image (what CLIP is given)."""
    from PIL import Image
    return Image.fromarray(box_image_array(points, size, box)).convert("RGB")


def median_spacing(points):
    """Median nearest-neighbour distance of a point set (inf for fewer than two points)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) < 2:
        return float("inf")
    from scipy.spatial import cKDTree
    d, _ = cKDTree(pts).query(pts, k=2)
    return float(np.median(d[:, 1]))
