"""Goals for more robots than a shape's outline holds (K in the hundreds or thousands, where the
outline cannot hold K even drawn `max_lanes` thick): a closed outline is filled as drone shows
fill it, with the outline itself plus a hexagonal lattice inside it; open strokes and text are drawn
as many lanes thick as it takes, as long as they stay legible (BOLD_FRACTION, PART_GAP_SPACINGS,
the geometry's OPENING_SPACINGS)."""
import math

import numpy as np

from .errors import ShapeDoesNotFit
from .geometry import (OPENING_SPACINGS, OPENING_TOUCH, _bold_at, _bold_count, _select,
                       min_pairwise_distance, points_along, resample_to_k, shape_opening, stroke_capacity)

BOLD_FRACTION = 1.0 / 6.0   # lanes at most this thick (x a text's height, else the shape's larger side):
#                             about the stems of a bold font; a bar thicker than that is no longer a letter
PART_GAP_SPACINGS = 2.0     # separate parts (the letters of a word) keep at least this many spacings
#                             between their outer lanes: one missing lane at least
RING_CLOSE = 1e-9           # a stroke whose ends are this close (x the shape's size) is a closed ring
SEARCH_PRECISION = 1e-4     # the fill's spacing is searched to this fraction of itself
LANE_PRECISION = 0.01       # the lanes' spacing to this fraction (the thinning takes off the few extra goals)


def beyond_outline(strokes, cfg, fill, lanes_tried=1):
    """(goals [K, 2], "") for a shape whose outline cannot hold cfg.robots goals even drawn
    lanes_tried lanes thick, or (None, why not).

    strokes: the shape in world units, centred, at its nominal placement. fill=True: where every
    stroke is a closed ring, the silhouette they bound is filled (`fill_silhouette`); otherwise,
    and for fill=False (text: a filled O is a disc), the strokes are drawn in more lanes
    (`legible_lanes`). The goals are >= cfg.min_spacing apart inside |x|, |y| <= cfg.arena_limit.
    cfg.max_lanes = 1 (never thicken) leaves the shape refused."""
    if cfg.max_lanes < 2 or not cfg.min_spacing > 0:
        return None, ""
    try:
        rings = closed_rings(strokes) if fill else None
        if rings is not None:
            return fill_silhouette(rings, cfg.robots, cfg.min_spacing, cfg.arena_limit), ""
        return legible_lanes(strokes, cfg.robots, cfg.min_spacing, cfg.arena_limit, text=not fill,
                             first_lanes=lanes_tried + 1), ""
    except ShapeDoesNotFit as exc:
        return None, f"; {exc}"


def closed_rings(strokes):
    """The strokes as closed rings [n, 2] (first point = last) when every one of them is one, else None."""
    strokes = [np.asarray(s, dtype=float).reshape(-1, 2) for s in strokes]
    pts = np.concatenate(strokes)
    tol = RING_CLOSE * max(1.0, float(np.ptp(pts, axis=0).max()))
    if not all(len(s) >= 4 and np.allclose(s[0], s[-1], atol=tol) for s in strokes):
        return None
    return strokes


def silhouette(rings):
    """The region the rings bound, by the even-odd rule (a ring inside another cuts a hole, as a
    circle drawn inside a square does), as a shapely (Multi)Polygon."""
    from shapely import make_valid
    from shapely.geometry import MultiPolygon, Polygon

    region = None
    for ring in rings:
        poly = make_valid(Polygon(ring))
        region = poly if region is None else region.symmetric_difference(poly)
    parts = [g for g in getattr(region, "geoms", [region]) if isinstance(g, (Polygon, MultiPolygon))]
    polys = [p for g in parts for p in getattr(g, "geoms", [g]) if not p.is_empty and p.area > 0]
    return MultiPolygon(polys) if len(polys) != 1 else polys[0]


def _boundary_rings(region):
    polys = getattr(region, "geoms", [region])
    return [np.asarray(r.coords, dtype=float) for p in polys for r in [p.exterior, *p.interiors]]


def hex_lattice(region, spacing, centre):
    """Points of the hexagonal lattice of this spacing (rows along x, one through `centre`) that lie
    inside the region: [n, 2]."""
    import shapely

    if region.is_empty:
        return np.zeros((0, 2))
    x0, y0, x1, y1 = region.bounds
    row = spacing * math.sqrt(3.0) / 2.0
    js = np.arange(math.floor((y0 - centre[1]) / row), math.ceil((y1 - centre[1]) / row) + 1)
    is_ = np.arange(math.floor((x0 - centre[0]) / spacing) - 1, math.ceil((x1 - centre[0]) / spacing) + 2)
    ii, jj = np.meshgrid(is_, js)
    x = centre[0] + (ii + 0.5 * (jj % 2)) * spacing
    y = centre[1] + jj * row
    inside = shapely.contains_xy(region, x.ravel(), y.ravel())
    return np.column_stack((x.ravel()[inside], y.ravel()[inside]))


def _fill_count(region, rings, centre, spacing):
    inner = region.buffer(-spacing * (1.0 + 1e-9))
    return stroke_capacity(rings, spacing) + len(hex_lattice(inner, spacing, centre))


def fill_silhouette(rings, k, min_spacing, limit):
    """Exactly k goals filling the silhouette of closed rings: the outline walked at spacing d
    (its corners kept, `points_along`) and the hexagonal lattice of spacing d inside the region
    shrunk by d, with d as large as holds k (to SEARCH_PRECISION); the lattice points nearest the
    outline go first where that holds more than k. The shape stays at its nominal size where that
    holds k at min_spacing, else it is grown until it touches |x|, |y| <= limit. Raises
    ShapeDoesNotFit when even that holds fewer than k."""
    lo = min_spacing * (1.0 + 1e-8)
    extent = float(np.abs(np.concatenate(rings)).max())
    grown = max(1.0, limit / extent) if extent > 0 else 1.0
    for scale in ([1.0, grown] if grown > 1.0 else [1.0]):
        scaled = [r * scale for r in rings]
        region = silhouette(scaled)
        bx0, by0, bx1, by1 = region.bounds
        centre = ((bx0 + bx1) / 2.0, (by0 + by1) / 2.0)
        if _fill_count(region, _boundary_rings(region), centre, lo) >= k:
            break
    else:
        largest = _fill_count(region, _boundary_rings(region), centre, lo)
        raise ShapeDoesNotFit(f"even filled, its silhouette holds at most {largest} robots at spacing "
                              f"{min_spacing:.2f}", largest_k=largest)
    boundary = _boundary_rings(region)
    # Hexagonal packing holds about 2 / (sqrt(3) d^2) points per unit area: d beyond that holds fewer.
    hi = math.sqrt(2.0 * region.area / (math.sqrt(3.0) * k)) * 1.5 + lo
    diameter = math.hypot(bx1 - bx0, by1 - by0)   # beyond it a spacing holds one goal per corner at most
    while hi < diameter and _fill_count(region, boundary, centre, hi) >= k:
        lo, hi = hi, hi * 1.5
    while hi - lo > SEARCH_PRECISION * lo:
        mid = 0.5 * (lo + hi)
        if _fill_count(region, boundary, centre, mid) >= k:
            lo = mid
        else:
            hi = mid
    outline = points_along(boundary, lo, lo)
    lattice = hex_lattice(region.buffer(-lo * (1.0 + 1e-9)), lo, centre)
    excess = len(outline) + len(lattice) - k
    if excess > len(lattice):       # a region too thin for a lattice at d: the outline alone, k on it
        return resample_to_k(boundary, k, lo, max_scale=1.0)
    if excess > 0:
        import shapely
        near = shapely.distance(region.boundary, shapely.points(lattice))
        lattice = lattice[np.sort(np.argsort(near, kind="stable")[excess:])]
    return np.concatenate([outline, lattice])


def legible_lanes(strokes, k, min_spacing, limit, text=False, first_lanes=2):
    """Exactly k goals on the strokes drawn in the fewest lanes from first_lanes on that hold them
    (the lanes of `geometry.lane_strokes`, spaced as widely as fits, inside |x|, |y| <= limit),
    where those lanes stay legible: at most BOLD_FRACTION of the size thick (text: its height; else
    the larger side), separate parts (letters of a word) PART_GAP_SPACINGS spacings apart and every
    opening OPENING_SPACINGS spacings wide. Raises ShapeDoesNotFit saying which of these fails
    first."""
    stroke_list = [np.asarray(s, dtype=float).reshape(-1, 2) for s in strokes]
    lo = min_spacing * (1.0 + 2e-9)
    lanes = max(2, int(first_lanes)) - 1
    count, walk = _bold_count(stroke_list, lanes, lo, limit) if lanes > 1 else (0, None)
    while count < k:
        lanes += 1
        _, scale = _bold_at(stroke_list, lanes, lo, limit, with_scale=True)
        why = _illegible(stroke_list, scale, lanes, lo, text)
        if why:
            held = f" ({lanes - 1} hold {count})" if count else ""
            raise ShapeDoesNotFit(f"drawn {lanes} lanes thick{held}, it would {why}", largest_k=count or None)
        count, walk = _bold_count(stroke_list, lanes, lo, limit)
    # The widest spacing (to LANE_PRECISION) at which the lanes hold k and stay legible.
    best = lo

    def holds(spacing):
        scale = _bold_at(stroke_list, lanes, spacing, limit, with_scale=True)[1]
        if _illegible(stroke_list, scale, lanes, spacing, text):
            return None
        count, found = _bold_count(stroke_list, lanes, spacing, limit)
        return found if count >= k else None

    hi = lo * 1.25
    while (found := holds(hi)) is not None:
        best, walk, hi = hi, found, hi * 1.25
    while hi - best > LANE_PRECISION * best:
        mid = 0.5 * (best + hi)
        found = holds(mid)
        best, walk, hi = (mid, found, hi) if found is not None else (best, walk, mid)
    spacing, (dense, anchors) = best, walk
    goals = _select(dense, anchors, spacing, k)
    if len(goals) != k or min_pairwise_distance(goals) < min_spacing:
        raise ShapeDoesNotFit(f"drawn {lanes} lanes thick it keeps {len(goals)} of {k} robots apart",
                              largest_k=None)
    return goals


def _illegible(stroke_list, scale, lanes, spacing, text):
    """Why the strokes scaled by `scale` and drawn `lanes` thick at this spacing are not legible,
    or "" when they are."""
    from shapely.geometry import LineString, Point
    from shapely.ops import unary_union

    if not scale > 0:
        return "not fit in the arena"
    centre = [s * scale for s in stroke_list]
    pts = np.concatenate(centre)
    size = float(np.ptp(pts[:, 1])) if text else float(np.ptp(pts, axis=0).max())
    thick = (lanes - 1) * spacing
    if thick > BOLD_FRACTION * size:
        what = "its height" if text else "its size"
        return f"be {thick:.2f} thick, more than {BOLD_FRACTION:.2f} of {what} ({size:.1f})"
    larger = float(np.ptp(pts, axis=0).max())
    geoms = []
    for s in centre:
        keep = np.concatenate([[True], np.linalg.norm(np.diff(s, axis=0), axis=1) > 0])
        s = s[keep]
        geoms.append(Point(s[0]) if len(s) == 1 else LineString(s))
    # Parts: the strokes that touch (within OPENING_TOUCH of the larger side, as font data leaves
    # an A's bar a little off its legs) form one part.
    touch = OPENING_TOUCH * (size if text else larger)
    grown = unary_union(geoms).buffer(touch / 2.0)
    parts = list(getattr(grown, "geoms", [grown]))
    if len(parts) > 1:
        gap = min(a.distance(b) for i, a in enumerate(parts) for b in parts[i + 1:]) + touch
        if gap - thick < PART_GAP_SPACINGS * spacing:
            return (f"bring two of its parts within {max(gap - thick, 0.0):.2f} of each other (less than "
                    f"{PART_GAP_SPACINGS:g} spacings of {spacing:.2f})")
    opening = shape_opening(centre)
    if math.isfinite(opening) and opening - thick < OPENING_SPACINGS * spacing:
        return f"narrow its opening of {opening:.2f} to less than {OPENING_SPACINGS:g} spacings"
    return ""
