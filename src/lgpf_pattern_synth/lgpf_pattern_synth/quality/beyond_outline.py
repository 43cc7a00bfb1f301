"""Judges for the drawings of silhouette.beyond_outline (more robots than an outline holds): a filled
silhouette scored by the outline's own judge (fidelity) on the goals that draw its outline plus how
evenly the rest fill it, and a word drawn in bold lanes read letter by letter by the letter judge.

Both normalise as fidelity() does (bounding box centred, larger side 1), so placement and size do
not count."""
from dataclasses import asdict, dataclass

import numpy as np

from .fidelity import Fidelity, fidelity, normalise, outline_samples, reference_samples

ON_OUTLINE = 0.5     # a goal this close to the outline (x the goals' median spacing) draws it
AREA_REACH = 1.0     # a point of the silhouette this close to a goal (x that spacing) is covered
AREA_STEP = 0.25     # the silhouette is sampled on a grid this fine (x that spacing)


@dataclass
class FillFidelity:
    outline: Fidelity
    """fidelity() of the goals that draw the outline (within ON_OUTLINE spacings of it) against it."""
    outline_goals: int
    """How many goals those are."""
    area_coverage: float
    """Fraction of the silhouette within AREA_REACH spacings of a goal: 1 for an even fill."""
    outside: float
    """Fraction of the goals farther than ON_OUTLINE spacings outside the silhouette: 0 for a fill."""

    def as_dict(self):
        out = asdict(self)
        out["outline"] = self.outline.as_dict()
        return out


def fill_fidelity(points, reference_strokes, points_y_up=True):
    """Scores a filled pattern against the closed outline it fills.

    points: [N, 2] goals (world, y up, by default). reference_strokes: the closed rings in image
    coordinates (y down), e.g. the built-in shape's; their silhouette is taken by the even-odd rule
    as silhouette.silhouette takes it."""
    import shapely
    from scipy.spatial import cKDTree

    from ..silhouette import closed_rings, silhouette

    pts = np.asarray(points, dtype=float).reshape(-1, 2).copy()
    if points_y_up:
        pts[:, 1] = -pts[:, 1]
    strokes = [np.asarray(s, dtype=float).reshape(-1, 2) for s in reference_strokes]
    if closed_rings(strokes) is None:
        raise ValueError("fill_fidelity needs a reference of closed rings (a silhouette to fill)")
    pts_n, _, _ = normalise(pts)
    _, centre, extent = normalise(np.concatenate(strokes))
    region = silhouette([(s - centre) / extent for s in strokes])
    spacing = float(np.median(cKDTree(pts_n).query(pts_n, k=2)[0][:, 1]))
    near, _ = cKDTree(reference_samples(strokes)).query(pts_n)
    on = near <= ON_OUTLINE * spacing
    outline = fidelity(pts_n[on], strokes, points_y_up=False)
    x0, y0, x1, y1 = region.bounds
    step = AREA_STEP * spacing
    gx, gy = np.meshgrid(np.arange(x0, x1 + step, step), np.arange(y0, y1 + step, step))
    inside = shapely.contains_xy(region, gx.ravel(), gy.ravel())
    grid = np.column_stack((gx.ravel()[inside], gy.ravel()[inside]))
    reach, _ = cKDTree(pts_n).query(grid)
    outside = ~shapely.contains_xy(region.buffer(ON_OUTLINE * spacing), pts_n[:, 0], pts_n[:, 1])
    return FillFidelity(outline=outline, outline_goals=int(on.sum()),
                        area_coverage=float((reach <= AREA_REACH * spacing).mean()),
                        outside=float(outside.mean()))


def glyph_parts(strokes, touch):
    """The strokes grouped into glyphs: strokes within `touch` of each other are one glyph (an A's
    bar a little off its legs); [[stroke index, ...], ...] in order of x."""
    from shapely.geometry import LineString, Point

    geoms = [Point(s[0]) if len(s) == 1 else LineString(s) for s in strokes]
    parent = list(range(len(geoms)))

    def root(i):
        while parent[i] != i:
            i = parent[i]
        return i

    for i in range(len(geoms)):
        for j in range(i + 1, len(geoms)):
            if geoms[i].distance(geoms[j]) <= touch:
                parent[root(i)] = root(j)
    groups = {}
    for i in range(len(geoms)):
        groups.setdefault(root(i), []).append(i)
    return sorted(groups.values(), key=lambda g: min(float(strokes[i][:, 0].min()) for i in g))


def word_letter_scores(points, word, recognizer, points_y_up=True, touch=0.05):
    """The letter judge's score of each letter of a word drawn by the points: each goal goes to the
    glyph of the word's built-in drawing (builtin_shapes.text_strokes) it lies nearest, and each
    glyph's goals are read as one symbol. touch: strokes this close (x the text's height) are one
    glyph. Raises ValueError where the drawing's glyphs are not the word's letters one each (a
    lower-case i's dot)."""
    from scipy.spatial import cKDTree

    from ..builtin_shapes import text_strokes

    letters = [c for c in word if not c.isspace()]
    strokes = [np.asarray(s, dtype=float).reshape(-1, 2) for s in text_strokes(word)]
    allpts = np.concatenate(strokes)
    groups = glyph_parts(strokes, touch * float(np.ptp(allpts[:, 1])))
    if len(groups) != len(letters):
        raise ValueError(f"{word!r} is drawn as {len(groups)} glyphs, not its {len(letters)} letters")
    pts = np.asarray(points, dtype=float).reshape(-1, 2).copy()
    if points_y_up:
        pts[:, 1] = -pts[:, 1]
    pts_n, _, _ = normalise(pts)
    _, centre, extent = normalise(allpts)
    samples, labels = [], []
    for g, members in enumerate(groups):
        dense = outline_samples([(strokes[i] - centre) / extent for i in members], 0.002)
        samples.append(dense)
        labels.append(np.full(len(dense), g))
    _, nearest = cKDTree(np.concatenate(samples)).query(pts_n)
    glyph = np.concatenate(labels)[nearest]
    original = np.asarray(points, dtype=float).reshape(-1, 2)
    return [float(recognizer.score(original[glyph == g], ch, image_points=not points_y_up))
            for g, ch in enumerate(letters)]
