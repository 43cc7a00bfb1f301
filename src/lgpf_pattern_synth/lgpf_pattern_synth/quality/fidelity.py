"""Geometric fidelity of a pattern to a reference outline (the built-in shape of the same name).

Both are centred on their bounding boxes and scaled so the larger side is 1, so every distance is
a fraction of the shape's size and placement does not count (the synthesizer centres and scales
every shape anyway). The outline is sampled densely along its strokes (REF_STEP apart).
"""
from dataclasses import asdict, dataclass

import numpy as np

REF_STEP = 0.002   # outline sample spacing, as a fraction of the shape's size
# N evenly spread points leave no part of an outline of length L farther than L / 2N from a point;
# coverage allows 20 % more than that.
COVERAGE_SLACK = 1.2


@dataclass
class Fidelity:
    chamfer: float
    """Symmetric Chamfer distance: mean of (pattern -> outline) and (outline -> pattern) mean
    nearest distances. 0 for the outline itself."""
    hausdorff: float
    """Largest distance from any pattern point to the outline, or from any outline sample to the
    pattern."""
    coverage: float
    """Fraction of the outline within 1.2 half even spacings (1.2 x outline length / 2N) of a
    pattern point: 1 when the N points are spread evenly along all of it."""
    spacing_cv: float
    """Coefficient of variation (std / mean) of the points' nearest-neighbour distances:
    0 for perfectly even spacing."""

    def as_dict(self):
        return asdict(self)


def normalise(points):
    """Centres a point set on its bounding box and scales its larger side to 1."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    extent = float((hi - lo).max())
    if not extent > 0:
        raise ValueError("the point set has no extent; it needs at least two distinct points")
    return (pts - (lo + hi) / 2.0) / extent, (lo + hi) / 2.0, extent


def outline_samples(strokes, step):
    """Points at most `step` apart along every polyline (the vertices included)."""
    out = []
    for s in strokes:
        s = np.asarray(s, dtype=float).reshape(-1, 2)
        out.append(s[:1])
        for a, b in zip(s[:-1], s[1:]):
            n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
            t = np.arange(1, n + 1)[:, None] / n
            out.append(a + t * (b - a))
    return np.concatenate(out)


def reference_samples(reference_strokes):
    """The dense outline fidelity() compares with, normalised, image orientation (y down)."""
    strokes = [np.asarray(s, dtype=float).reshape(-1, 2) for s in reference_strokes]
    _, centre, extent = normalise(np.concatenate(strokes))
    return outline_samples([(s - centre) / extent for s in strokes], REF_STEP)


def fidelity(points, reference_strokes, points_y_up=True):
    """Scores a pattern against a reference outline.

    points: [N, 2] pattern (world goals, y up, by default; image points with points_y_up=False).
    reference_strokes: polylines in image coordinates (y down), e.g. builtin_shapes.shape_strokes.
    """
    from scipy.spatial import cKDTree
    pts = np.asarray(points, dtype=float).reshape(-1, 2).copy()
    if points_y_up:
        pts[:, 1] = -pts[:, 1]
    strokes = [np.asarray(s, dtype=float).reshape(-1, 2) for s in reference_strokes]
    _, _, extent = normalise(np.concatenate(strokes))
    ref = reference_samples(strokes)
    pts_n, _, _ = normalise(pts)
    d_pr, _ = cKDTree(ref).query(pts_n)      # pattern -> outline
    d_rp, _ = cKDTree(pts_n).query(ref)      # outline -> pattern
    length = float(sum(np.linalg.norm(np.diff(s, axis=0), axis=1).sum() for s in strokes)) / extent
    tol = COVERAGE_SLACK * length / (2.0 * max(len(pts_n), 1))
    if len(pts_n) >= 2:
        nn, _ = cKDTree(pts_n).query(pts_n, k=2)
        nn = nn[:, 1]
        spacing_cv = float(nn.std() / nn.mean()) if nn.mean() > 0 else float("inf")
    else:
        spacing_cv = float("nan")
    return Fidelity(chamfer=float(0.5 * (d_pr.mean() + d_rp.mean())),
                    hausdorff=float(max(d_pr.max(), d_rp.max())),
                    coverage=float((d_rp <= tol).mean()),
                    spacing_cv=spacing_cv)


def outline_distance(strokes_a, strokes_b):
    """Symmetric Chamfer distance between two drawings (polylines, image coordinates), each
    normalised as fidelity() normalises a pattern and its outline: 0 for the same drawing at any
    size or place, a fraction of the shape's size otherwise. The dense outline of strokes_a is
    scored as a pattern against strokes_b (REF_STEP apart, so sampling adds < 0.001)."""
    return fidelity(reference_samples(strokes_a), strokes_b, points_y_up=False).chamfer
