"""Shape geometry: image -> world mapping, ordering loose points into strokes, and resampling
a set of strokes to exactly K goals spread evenly along them with a minimum spacing."""
import bisect
import math

import numpy as np

from .errors import ShapeDoesNotFit, SynthesisError
from .image_frame import IMAGE_SIZE


def _as_stroke_list(strokes):
    if isinstance(strokes, np.ndarray):
        strokes = [strokes]
    out = [np.asarray(s, dtype=float).reshape(-1, 2) for s in strokes]
    out = [s for s in out if len(s)]
    if not out:
        raise SynthesisError("the shape has no points")
    return out


def _same_point(a, b, atol=1e-8):
    """np.allclose(a, b, atol=atol) for two 2-d points (|a - b| <= atol + 1e-5 |b| in x and in y),
    without numpy's cost per call: the resampling asks it of every stroke in every walk."""
    ax, ay, bx, by = float(a[0]), float(a[1]), float(b[0]), float(b[1])
    return abs(ax - bx) <= atol + 1e-5 * abs(bx) and abs(ay - by) <= atol + 1e-5 * abs(by)


def image_to_world(strokes, half_width=3.0, margin=0.4, size=1.0):
    """Maps image-frame coordinates (image_frame.py: y down) to world coordinates (y up).

    The bounding box of all points is centred on the origin and scaled so that its larger side
    spans +-(half_width - margin) * size (DESIGN.md, shape placement). Accepts one [N, 2] array
    or a list of them (strokes share one mapping) and returns the same kind.
    """
    single = isinstance(strokes, np.ndarray) and np.asarray(strokes).ndim == 2
    stroke_list = _as_stroke_list(strokes)
    allpts = np.concatenate(stroke_list)
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    centre = (lo + hi) / 2.0
    extent = float((hi - lo).max())
    if not extent > 0:
        raise SynthesisError("the shape is a single point; it needs at least two distinct points")
    half = (half_width - margin) * size
    if not half > 0:
        raise SynthesisError(f"half_width {half_width} leaves no room inside the margin {margin}")
    scale = 2.0 * half / extent
    out = [np.column_stack(((s[:, 0] - centre[0]) * scale, -(s[:, 1] - centre[1]) * scale))
           for s in stroke_list]
    return out[0] if single else out


def world_to_image(points, half_width=3.0, margin=0.4):
    """Inverse of the nominal mapping for a shape that spans the full image: for pictures only."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    scale = IMAGE_SIZE / (2.0 * (half_width - margin))
    return np.column_stack((pts[:, 0] * scale + IMAGE_SIZE / 2, -pts[:, 1] * scale + IMAGE_SIZE / 2))


def order_into_strokes(points, gap_factor=2.5, close_factor=1.6):
    """Orders an unordered point set (e.g. box centres from an LLM) into polylines.

    The points are joined by their minimum spanning tree, which follows the shape's strokes and
    also its branches (where the bar of an R meets the stem), unlike a single nearest-neighbour
    chain. Tree edges longer than gap_factor times the median edge are dropped, so separate parts
    (letters of a word) stay apart. The tree breaks every loop (an O, the bowl of an R) at one
    edge, so a leaf whose nearest point not already near it in the tree lies within close_factor
    median edges is joined to it again. The graph is then cut into polylines at ends and
    junctions; loops without either become closed polylines.
    """
    from scipy.sparse.csgraph import minimum_spanning_tree

    pts = np.unique(np.asarray(points, dtype=float).reshape(-1, 2), axis=0)
    n = len(pts)
    if n < 3:
        return [pts]
    dist = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=-1)
    # Coincident points were merged above, so every off-diagonal distance is > 0 and the
    # spanning tree sees the full graph.
    tree = minimum_spanning_tree(dist).tocoo()
    edges = list(zip(tree.row.tolist(), tree.col.tolist(), tree.data.tolist()))
    step = float(np.median([w for _, _, w in edges]))
    neighbours = [set() for _ in range(n)]
    for a, b, w in edges:
        if w <= gap_factor * step:
            neighbours[a].add(b)
            neighbours[b].add(a)
    for leaf in [i for i in range(n) if len(neighbours[i]) == 1]:
        near = set(neighbours[leaf])
        for j in list(near):
            near |= neighbours[j]
        candidates = [j for j in np.argsort(dist[leaf]) if j != leaf and j not in near]
        if candidates and dist[leaf, candidates[0]] <= close_factor * step:
            neighbours[leaf].add(int(candidates[0]))
            neighbours[int(candidates[0])].add(leaf)

    strokes, used = [], set()

    def walk(start, nxt):
        path = [start, nxt]
        used.add(frozenset((start, nxt)))
        while len(neighbours[path[-1]]) == 2 and path[-1] != start:
            a, b = neighbours[path[-1]]
            step_to = a if frozenset((path[-1], a)) not in used else b
            if frozenset((path[-1], step_to)) in used:
                break
            used.add(frozenset((path[-1], step_to)))
            path.append(step_to)
        return pts[path]

    for i in range(n):   # polylines from every end and junction
        if len(neighbours[i]) != 2:
            for j in sorted(neighbours[i]):
                if frozenset((i, j)) not in used:
                    strokes.append(walk(i, j))
    for i in range(n):   # what is left are loops without ends or junctions
        for j in sorted(neighbours[i]):
            if frozenset((i, j)) not in used:
                strokes.append(walk(i, j))
    strokes += [pts[[i]] for i in range(n) if not neighbours[i]]
    return strokes


def stroke_length(strokes):
    return float(sum(np.linalg.norm(np.diff(s, axis=0), axis=1).sum() for s in _as_stroke_list(strokes)))


def _row_lengths(v):
    """np.linalg.norm(v, axis=1) for an [n, 2] array, to the last bit, without its checks."""
    return np.sqrt(np.add.reduce(v * v, axis=1))


def _densify(strokes, step):
    """Each stroke as points at most `step` apart along it, with cumulative arc length (the walk
    interpolates between them, so the step bounds only the error on curved strokes)."""
    dense = []
    for s in strokes:
        if len(s) > 1:
            # Repeated vertices would make the arc length stall (np.interp needs it increasing).
            seg = np.diff(s, axis=0)
            seglen = _row_lengths(seg)
            if not (seglen > 0).all():
                s = s[np.concatenate([[True], seglen > 0])]
                seg = np.diff(s, axis=0)
                seglen = _row_lengths(seg)
        if len(s) == 1:
            dense.append((s.copy(), np.zeros(1)))
            continue
        if not math.isfinite(step):   # the vertices themselves
            dense.append((s.copy(), np.concatenate([[0.0], np.cumsum(seglen)])))
            continue
        pieces = [s[:1]]
        for a, v, length in zip(s[:-1], seg, seglen):
            m = max(1, int(math.ceil(length / step))) if math.isfinite(step) else 1
            t = np.arange(1, m + 1)[:, None] / m
            pieces.append(a + t * v)
        pts = np.concatenate(pieces)
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        dense.append((pts, arc))
    return dense


CORNER_DEGREES = 55.0   # a polyline vertex turning more than this is a corner worth a goal


def shape_anchors(strokes):
    """Points a reader needs to see: ends of open strokes and sharp corners (the corner of an L,
    the tips of a star). Resampling places these first, then fills the strokes between them."""
    anchors = []
    cos_limit = math.cos(math.radians(CORNER_DEGREES))
    for s in strokes:
        if len(s) < 2:
            anchors.append(s[0])
            continue
        closed = len(s) > 2 and _same_point(s[0], s[-1])
        if not closed:
            anchors.extend([s[0], s[-1]])
        pts = s[:-1] if closed else s
        n = len(pts)
        if n < 3:
            continue
        idx = np.arange(n) if closed else np.arange(1, n - 1)
        a = pts[idx] - pts[idx - 1]
        b = pts[(idx + 1) % n] - pts[idx]
        na, nb = _row_lengths(a), _row_lengths(b)
        ok = (na > 0) & (nb > 0)
        cos = np.einsum("ij,ij->i", a, b) / np.where(ok, na * nb, 1.0)
        anchors.extend(pts[idx[ok & (cos < cos_limit)]])
    return np.array(anchors, dtype=float).reshape(-1, 2)


def stroke_crossings(strokes):
    """Points where strokes cross (the middle of an X, where a Q's tail goes through its bowl, the
    waist of an 8 drawn as one stroke): [n, 2], not counting the strokes' ends (a stroke ending on
    another, the bar of an H, has its end for an anchor already) nor strokes that run together."""
    from shapely.geometry import LineString
    from shapely.ops import unary_union

    stroke_list = [s for s in _as_stroke_list(strokes) if len(s) >= 2]
    if not stroke_list:
        return np.zeros((0, 2))
    allpts = np.concatenate(stroke_list)
    tol = 1e-9 * max(1.0, float(np.ptp(allpts, axis=0).max()))
    lines = [LineString(s) for s in stroke_list]
    found = []
    for i in range(len(lines)):
        for j in range(i + 1, len(lines)):
            if lines[i].distance(lines[j]) > tol:
                continue
            meet = lines[i].intersection(lines[j])
            found += [g.coords[0] for g in getattr(meet, "geoms", [meet]) if g.geom_type == "Point"]
        if not lines[i].is_simple:
            # Noded at its self-crossings, the line's pieces end four at a time where it crosses.
            ends = {}
            for piece in getattr(unary_union(lines[i]), "geoms", []):
                for c in (piece.coords[0], piece.coords[-1]):
                    key = (round(c[0] / tol), round(c[1] / tol))
                    ends[key] = (ends.get(key, (0, c))[0] + 1, c)
            found += [c for n, c in ends.values() if n >= 4]
    if not found:
        return np.zeros((0, 2))
    found = np.array(found, dtype=float)
    stroke_ends = np.array([e for s in stroke_list for e in (s[0], s[-1])])
    far = np.linalg.norm(found[:, None, :] - stroke_ends[None], axis=-1).min(axis=1) > tol
    return np.unique(found[far], axis=0).reshape(-1, 2)


def _greedy_walk(dense, spacing, anchors=(), origins=None, fixed=(), stop=None):
    """Keeps the anchors first, then walks every stroke in order and keeps a point whenever it is
    at least `spacing` from every point kept so far: arc-length resampling that also respects
    corners and crossings between strokes. With a list as origins, appends (stroke index, arc
    position) of every kept point, (-1, 0) for anchors. stop: the walk ends once it has kept that
    many points (for a search that asks only whether it keeps as many)."""
    stop = math.inf if stop is None else stop
    cell = spacing
    grid = {}
    kept = []
    # A hair of tolerance so that arc positions summed in floating point still land exactly
    # one spacing apart (the caller's scale-up adds the hair back).
    sq = spacing * spacing * (1.0 - 1e-9)

    floor = math.floor
    # Each kept point is listed in its grid cell and the eight around it: the points that may
    # block p are those listed in p's own cell.

    def blocker(p):
        """A kept point closer to p than the spacing, or None where p is free."""
        for q in grid.get((int(floor(p[0] / cell)), int(floor(p[1] / cell))), ()):
            if (p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 < sq:
                return q
        return None

    def keep(p):
        kept.append(p)
        cx, cy = int(floor(p[0] / cell)), int(floor(p[1] / cell))
        for ix in (cx - 1, cx, cx + 1):
            for iy in (cy - 1, cy, cy + 1):
                grid.setdefault((ix, iy), []).append(p)

    for a, always in [(a, True) for a in fixed] + [(a, False) for a in anchors]:   # fixed points always
        p = (float(a[0]), float(a[1]))
        if always or blocker(p) is None:
            keep(p)
            if origins is not None:
                origins.append((-1, 0.0))
    # Where a candidate is blocked (a crossing, a tight curve), the walk steps on in `scan` steps:
    # straight to the first step past where the stroke leaves the blocking point's disc (every
    # step before it is blocked by that point), so the points kept are those of scanning step by step.
    scan = spacing / 32.0
    bisect_right, get = bisect.bisect_right, grid.get
    for index, (pts, arc) in enumerate(dense):
        if len(kept) >= stop:
            break
        # Plain lists and bisect: this loop runs thousands of times per walk, and np.interp on
        # one scalar costs more than the rest of the iteration together.
        arcs, xs, ys = arc.tolist(), pts[:, 0].tolist(), pts[:, 1].tolist()
        total, last = arcs[-1], len(arcs) - 1
        pos = 0.0
        while pos <= total + 1e-12:
            j = min(max(bisect_right(arcs, pos), 1), last) if last else 0
            if last:
                seg = arcs[j] - arcs[j - 1]   # 0 where a piece is shorter than arc's last bit
                t = min(1.0, max(0.0, (pos - arcs[j - 1]) / seg)) if seg > 0 else 1.0
                vx, vy = xs[j] - xs[j - 1], ys[j] - ys[j - 1]
                px, py = xs[j - 1] + t * vx, ys[j - 1] + t * vy
            else:
                px, py = xs[0], ys[0]
            p = (px, py)
            q = None   # blocker(p), written out: the call costs as much as the test
            for r in get((int(floor(px / cell)), int(floor(py / cell))), ()):
                if (px - r[0]) ** 2 + (py - r[1]) ** 2 < sq:
                    q = r
                    break
            if q is None:
                keep(p)
                if origins is not None:
                    origins.append((index, pos))
                if len(kept) >= stop:
                    break
                # Nothing closer along the stroke than one spacing of arc length can fit.
                pos += spacing
            elif not last or not seg > 0:
                pos += scan
            else:
                pos = _beyond_disc(q, p, pos, j, (seg, vx, vy), (arcs, xs, ys), spacing, scan)
    return np.array(kept, dtype=float).reshape(-1, 2)


def _beyond_disc(q, p, pos, j, segment, stroke, spacing, scan):
    """Where a walk blocked at p (arc position pos, on segment j of the stroke (arcs, xs, ys); segment =
    its (length, vx, vy)) by the kept point q goes on: the first of the steps pos + n scan (n >= 1) past
    where the stroke leaves q's disc, found past the vertices inside the disc and then on the segment
    where it leaves; p + u (v / |v|) leaves it at the larger root u of |p - q + u v / |v||^2 = spacing^2."""
    arcs, xs, ys = stroke
    seg, vx, vy = segment
    last, sq = len(arcs) - 1, spacing * spacing * (1.0 - 1e-9)   # the walk's own tolerance
    qx, qy = q
    m, start = j, pos
    while m < last and (xs[m] - qx) ** 2 + (ys[m] - qy) ** 2 < sq:
        m += 1
    if m > j:
        start, p = arcs[m - 1], (xs[m - 1], ys[m - 1])
        seg, vx, vy = arcs[m] - arcs[m - 1], xs[m] - xs[m - 1], ys[m] - ys[m - 1]
    if seg > 0:
        ux, uy = vx / seg, vy / seg
        rx, ry = p[0] - qx, p[1] - qy
        b = rx * ux + ry * uy
        c = rx * rx + ry * ry - spacing * spacing
        leave = min(start - b + math.sqrt(max(b * b - c, 0.0)), arcs[m])
    else:
        leave = arcs[m]
    # one step less than the exit's: the last steps are taken one by one, as the scan took them, so
    # the step that lands is the scan's to the last bit of its floating-point sum
    steps = max(0, math.ceil((leave - pos) / scan) - 2)
    pos += steps * scan
    return pos + scan


def _thin_indices(points, k, protected):
    """Farthest-point thinning: drops the most crowded point until k remain, protected points
    last. Returns the indices kept, in their original order. After a drop only the points that had
    the dropped one among their two nearest are measured again (the choices are those of
    measuring every point again: the other points' two nearest distances are unchanged)."""
    points = np.asarray(points, dtype=float)
    n = len(points)
    if n <= k:
        return np.arange(n)
    protected = np.asarray(protected, dtype=bool).copy()
    alive = np.ones(n, dtype=bool)
    nearest = np.full((n, 2), np.inf)           # the two nearest distances of every point
    near_idx = np.full((n, 2), -1)              # and which points those are

    def measure(rows):
        idx = np.flatnonzero(alive)
        for chunk in range(0, len(rows), 256):  # 256 rows at a time: memory stays small at any K
            r = rows[chunk:chunk + 256]
            d = np.linalg.norm(points[r][:, None, :] - points[idx][None, :, :], axis=-1)
            d[r[:, None] == idx[None, :]] = np.inf
            two = min(2, d.shape[1])
            order = np.argpartition(d, two - 1, axis=1)[:, :two]
            order = np.take_along_axis(order, np.argsort(np.take_along_axis(d, order, axis=1), axis=1), axis=1)
            nearest[r] = np.inf
            near_idx[r] = -1
            nearest[r, :two] = np.take_along_axis(d, order, axis=1)
            near_idx[r, :two] = idx[order]
        # a point's own distance (inf) is one of its two when there is only one other point
        nearest[rows] = np.where(near_idx[rows] == rows[:, None], np.inf, nearest[rows])

    measure(np.arange(n))
    while alive.sum() > k:
        idx = np.flatnonzero(alive)
        # The point with the nearest neighbour, ties broken by the second nearest.
        crowd = nearest[idx, 0] + 1e-3 * nearest[idx, 1]
        if not protected[idx].all():
            crowd = np.where(protected[idx], np.inf, crowd)
        drop = int(idx[int(np.argmin(crowd))])
        alive[drop] = False
        stale = np.flatnonzero(alive & (near_idx == drop).any(axis=1))
        if len(stale):
            measure(stale)
    return np.flatnonzero(alive)


def _arc_positions_on(pts, arc, points, tol):
    """Sorted arc positions along the polyline (pts, arc) of those points that lie on it."""
    if not len(points) or len(pts) < 2:
        return np.zeros(0)
    a, v = pts[:-1], np.diff(pts, axis=0)                       # [S, 2]
    vv = np.maximum((v * v).sum(axis=1), 1e-300)
    rel = points[:, None, :] - a[None, :, :]                    # [P, S, 2]
    t = np.clip((rel * v[None]).sum(-1) / vv[None], 0.0, 1.0)   # [P, S]
    dist = np.linalg.norm(rel - t[..., None] * v[None], axis=-1)
    seg = dist.argmin(axis=1)
    rows = np.arange(len(points))
    on = dist[rows, seg] <= tol
    return np.unique(arc[seg[on]] + t[rows, seg][on] * (arc[seg[on] + 1] - arc[seg[on]]))


def _runs(dense, points, origins):
    """The runs of walk points between fixed ones along each stroke: (stroke, b0, b1, members,
    loop) with b0 < b1 arc positions of two kept anchors or fixed points on the stroke, also where
    they are no vertex of it (the end of a P's bowl halfway down its stem); on a closed stroke b1
    may pass its length (positions wrap). members: indices of the walk points strictly between,
    sorted along the stroke (possibly none). loop: a closed stroke without anchors (b0 = the first
    member's position, b1 = b0 + its length)."""
    anchor_pts = points[origins[:, 0] < 0]
    out = []
    for s, (pts, arc) in enumerate(dense):
        if len(pts) < 2:
            continue
        length = arc[-1]
        closed = len(pts) > 2 and _same_point(pts[0], pts[-1])
        members = np.flatnonzero(origins[:, 0] == s)
        members = members[np.argsort(origins[members, 1])]
        pos = origins[members, 1]
        bounds = _arc_positions_on(pts, arc, anchor_pts, tol=1e-9 * max(1.0, length))
        if closed:
            bounds = np.unique(np.where(bounds >= length - 1e-12, 0.0, bounds))
            if not len(bounds):
                if len(members):
                    out.append((s, pos[0], pos[0] + length, members, True))
                continue
            cyclic = np.concatenate([bounds, [bounds[0] + length]])
            unwrapped = np.where(pos < bounds[0], pos + length, pos)
            pairs = zip(cyclic[:-1], cyclic[1:])
        else:
            unwrapped = pos
            pairs = zip(bounds[:-1], bounds[1:])
        for b0, b1 in pairs:
            if not b1 > b0 + 1e-12:
                continue
            inside = (unwrapped > b0 + 1e-12) & (unwrapped < b1 - 1e-12)
            out.append((s, b0, b1, members[inside], False))
    return out


def _points_at(pts, arc, positions):
    """The points [n, 2] at arc positions along the polyline pts (cumulative arc length arc)."""
    return np.column_stack((np.interp(positions, arc, pts[:, 0]), np.interp(positions, arc, pts[:, 1])))


def _run_targets(dense, s, b0, b1, m, loop=False):
    """m arc positions spread evenly strictly between b0 and b1 on stroke s (a loop: from b0 on
    round the whole stroke), and the points there."""
    pts, arc = dense[s]
    if loop:
        targets = (b0 + (b1 - b0) * np.arange(m) / m) % arc[-1]
    else:
        targets = b0 + (b1 - b0) * np.arange(1, m + 1) / (m + 1)
        if b1 > arc[-1]:
            targets = targets % arc[-1]
    return targets, _points_at(pts, arc, targets)


def _fits(points, members, new, sq):
    """Whether points moved to `new` (at the indices `members`) stay sqrt(sq) from all the others
    and from each other."""
    others = np.delete(points, members, axis=0)
    if len(others) and ((new[:, None, :] - others[None, :, :]) ** 2).sum(-1).min() < sq:
        return False
    if len(new) > 1:
        inner = ((new[:, None, :] - new[None, :, :]) ** 2).sum(-1)
        np.fill_diagonal(inner, np.inf)
        if inner.min() < sq:
            return False
    return True


def _rebalance(dense, points, origins, spacing):
    """Evens out the walk's points between fixed ones along each stroke.

    The walk leaves a gap of up to twice the spacing before each anchor (it cannot look ahead);
    here each run of walk points between two kept anchors on a stroke (or around a closed stroke
    without anchors) is re-spaced evenly by arc length. A run is moved only if every moved point
    stays `spacing` away from all other points, so the spacing guarantee is kept. Returns the
    points and their origins (stroke, arc position; -1 for fixed points).
    """
    points = points.copy()
    origins = np.array(origins, dtype=float).reshape(-1, 2)
    sq = spacing * spacing * (1.0 - 1e-9)
    for s, b0, b1, run, loop in _runs(dense, points, origins):
        if not len(run):
            continue
        targets, new = _run_targets(dense, s, b0, b1, len(run), loop)
        if _fits(points, run, new, sq):
            points[run] = new
            origins[run, 1] = targets
    return points, origins


EVEN_FRACTION = 0.75  # evening the runs out may bring goals this close (x the walk's spacing)
EVEN_GAIN = 0.05      # ... where it lowers the longest / shortest gap between runs by this much


def _allot_runs(dense, points, origins, floor):
    """The runs' goals allotted again all at once, so that the longest gap along the strokes is as
    short as it can be: one goal at a time to the run whose gap is then the longest, no run's gap
    below `floor`. Made where it lowers the longest / shortest gap ratio over all runs by
    EVEN_GAIN and every goal stays `floor` from all others; else the points as they were.

    One goal moved at a time (`_even_runs`) can leave two short runs side by side without a goal
    each where neither move alone lowers the ratio enough: the bar and the stem of a 5 for 10 robots
    keep only their corners (gaps 2.48 and 2.24, the bowl's 1.33; read as an 8), and both take one
    from the bowl at once (1.24, 1.12, 1.87: read as a 5)."""
    runs = [r for r in _runs(dense, points, origins) if not r[4]]
    if len(runs) < 2:
        return points, origins
    lengths = np.array([b1 - b0 for _, b0, b1, _, _ in runs])
    have = np.array([len(r[3]) for r in runs])
    room = np.maximum(np.floor(lengths / floor * (1.0 - 1e-9)).astype(int) - 1, 0)   # gaps >= floor
    alloc = np.zeros(len(runs), dtype=int)
    for _ in range(int(have.sum())):
        gaps = np.where(alloc < room, lengths / (alloc + 1), -np.inf)
        if not np.isfinite(gaps.max()):
            return points, origins
        alloc[int(np.argmax(gaps))] += 1

    def ratio(members):
        gaps = lengths / (members + 1)
        return gaps.max() / gaps.min()
    if (alloc == have).all() or ratio(alloc) > (1.0 - EVEN_GAIN) * ratio(have):
        return points, origins
    pool = iter([int(i) for r in runs for i in r[3]])
    members, new, targets, strokes = [], [], [], []
    for (s, b0, b1, _, _), m in zip(runs, alloc):
        if m:
            t, at = _run_targets(dense, s, b0, b1, int(m))
            members += [next(pool) for _ in range(m)]
            new.append(at)
            targets.append(t)
            strokes += [s] * int(m)
    new = np.concatenate(new)
    if not _fits(points, np.array(members), new, floor * floor * (1.0 - 1e-9)):
        return points, origins
    points, origins = points.copy(), origins.copy()
    points[members], origins[members, 0], origins[members, 1] = new, strokes, np.concatenate(targets)
    return points, origins


def _even_runs(dense, points, origins, floor):
    """Moves goals from the runs where they lie closest along the stroke to the runs where they
    lie farthest apart, while that lowers the larger of the two gaps and every goal stays `floor`
    from all others.

    The walk spaces goals as widely as the shape allows, but each run between two anchors holds
    a whole number of gaps, so one run can be left with gaps up to twice as long as the rest (the
    stem of a P below its bowl; the package README, even runs, has the numbers). Here a goal goes
    from the run whose gaps would stay the shortest to the one with the longest gaps, and both are
    re-spaced evenly, where both runs' new gaps are shorter than the longest was and the ratio of
    the longest to the shortest gap over all runs drops by at least EVEN_GAIN (a move that only
    trades one uneven run for another is not made). First the runs' goals are allotted all at
    once (`_allot_runs`), where that does better than moves one at a time."""
    points, origins = _allot_runs(dense, points, origins, floor)
    points = points.copy()
    origins = origins.copy()
    sq = floor * floor * (1.0 - 1e-9)
    for _ in range(len(points)):
        runs = [r for r in _runs(dense, points, origins) if not r[4]]
        gaps = [(b1 - b0) / (len(m) + 1) for _, b0, b1, m, _ in runs]
        moved = False
        for ri in np.argsort(gaps)[::-1]:
            rs, rb0, rb1, rm, _ = runs[ri]
            new_r_gap = (rb1 - rb0) / (len(rm) + 2)
            if new_r_gap < floor:
                continue
            donors = sorted(((runs[d][2] - runs[d][1]) / len(runs[d][3]), d)
                            for d in range(len(runs)) if d != ri and len(runs[d][3]))
            for new_d_gap, di in donors:
                if max(new_r_gap, new_d_gap) >= gaps[ri] * (1.0 - 1e-6):
                    break
                trial = list(gaps)
                trial[ri], trial[di] = new_r_gap, new_d_gap
                if max(trial) / min(trial) > (1.0 - EVEN_GAIN) * max(gaps) / min(gaps):
                    continue
                ds, db0, db1, dm, _ = runs[di]
                give, stay = dm[-1], dm[:-1]
                r_members = np.concatenate([rm, [give]]).astype(int)
                r_targets, r_new = _run_targets(dense, rs, rb0, rb1, len(r_members))
                d_targets, d_new = _run_targets(dense, ds, db0, db1, len(stay))
                members = np.concatenate([r_members, stay]).astype(int)
                if not _fits(points, members, np.concatenate([r_new, d_new]), sq):
                    continue
                points[r_members], origins[r_members, 0], origins[r_members, 1] = r_new, rs, r_targets
                if len(stay):
                    points[stay], origins[stay, 1] = d_new, d_targets
                moved = True
                break
            if moved:
                break
        if not moved:
            break
    return points, origins


HAIRPIN_DEGREES = (150.0, 210.0)   # a run turning this far, all one way, is a hairpin ...
HAIRPIN_STRAIGHT = 0.5   # ... where each of its end segments is at least this x its curved part
HAIRPIN_WEIGHT = 1.0     # there a radian of turn counts as this many spacings of arc
HAIRPIN_FRACTION = 0.55  # and goals on it may come this close (x the walk's spacing)


def _turn_at_vertices(pts):
    """Signed turning angle (radians) at each vertex of a polyline, 0 at its two ends."""
    v = np.diff(pts, axis=0)
    heading = np.arctan2(v[:, 1], v[:, 0])
    return np.concatenate([[0.0], (np.diff(heading) + np.pi) % (2 * np.pi) - np.pi, [0.0]])


def _is_hairpin(arc, turn, b0, b1):
    """Whether the stroke between arc positions b0 < b1 is two straight pieces joined by a curve
    that turns back (the arms and bowl of a U): HAIRPIN_DEGREES of turn, all in one sense, and
    both straight end pieces at least HAIRPIN_STRAIGHT x as long as the curve. arc, turn: the
    stroke's cumulative arc length and turn (`_turn_at_vertices`) at each vertex."""
    if b1 > arc[-1] or len(arc) < 4:
        return False
    inside = (arc > b0 + 1e-9) & (arc < b1 - 1e-9)
    total, net = np.abs(turn[inside]).sum(), abs(turn[inside].sum())
    if not (HAIRPIN_DEGREES[0] <= math.degrees(total) <= HAIRPIN_DEGREES[1]) or net < 0.95 * total:
        return False
    first = min(arc[np.flatnonzero(arc > b0 + 1e-9)[0]], b1) - b0
    last = b1 - max(arc[np.flatnonzero(arc < b1 - 1e-9)[-1]], b0)
    curve = (b1 - b0) - first - last
    return min(first, last) >= HAIRPIN_STRAIGHT * curve


def _round_hairpins(dense, points, origins, spacing, floor):
    """Gives the curve of each hairpin run more of its goals than its arc length alone would.

    Spread evenly by arc length, a U for few robots has as many goals on each arm as on its bowl,
    and the bowl reads as the point of a V (the package README, hairpins). Here the goals of a hairpin run
    (`_is_hairpin`) are spread evenly in arc length plus HAIRPIN_WEIGHT spacings per radian of
    turn, half of each vertex's turn on either side of it, so the bowl holds about half as many
    goals again. The run is moved only if every goal stays `floor` from all others."""
    points = points.copy()
    sq = floor * floor * (1.0 - 1e-9)
    for s, b0, b1, run, loop in _runs(dense, points, origins):
        pts, arc = dense[s]
        if loop or not len(run) or len(pts) < 4:
            continue
        turn = _turn_at_vertices(pts)
        if not _is_hairpin(arc, turn, b0, b1):
            continue
        turn = np.abs(turn)
        warped = arc + HAIRPIN_WEIGHT * spacing * (np.cumsum(turn) - 0.5 * turn)
        w0, w1 = np.interp([b0, b1], arc, warped)
        targets = np.interp(w0 + (w1 - w0) * np.arange(1, len(run) + 1) / (len(run) + 1), warped, arc)
        new = _points_at(pts, arc, targets)
        if _fits(points, run, new, sq):
            points[run] = new
    return points


def _select(dense, anchors, spacing, k, fixed=(), floor=None, min_spacing=None):
    """The walk at this spacing, thinned to k and evened out: [<= k, 2] points >= spacing apart
    (the fixed points among themselves only >= the minimum spacing they were placed at). With a
    floor below the spacing, goals may then move between runs to even out the gaps along the
    strokes (`_even_runs`), staying >= floor apart. With min_spacing, the goals of a hairpin (the
    arms and bowl of a U) then crowd onto its curve (`_round_hairpins`), staying >=
    max(HAIRPIN_FRACTION x spacing, min_spacing) apart."""
    origins = []
    pts = _greedy_walk(dense, spacing, anchors, origins, fixed)
    protected = np.array([o[0] < 0 for o in origins], dtype=bool)
    keep = _thin_indices(pts, k, protected)
    points, origins = _rebalance(dense, pts[keep], [origins[i] for i in keep], spacing)
    if floor is not None and floor < spacing:
        points, origins = _even_runs(dense, points, origins, floor)
    if min_spacing is not None:
        points = _round_hairpins(dense, points, origins, spacing,
                                 max(HAIRPIN_FRACTION * spacing, min_spacing * (1.0 + 1e-8)))
    return points


def _largest_spacing_for(dense, anchors, k, diag, fixed=()):
    """Largest spacing d (to 0.1 %) at which the greedy walk still keeps >= k points, and those
    points."""
    hi = diag * 1.01 + 1e-9
    # The walk keeps at most one point per spacing of arc on each stroke, plus one per stroke
    # and per anchor, so beyond length / (k - strokes - anchors) it keeps fewer than k.
    length = sum(arc[-1] for _, arc in dense)
    spare = k - len(dense) - len(anchors) - len(fixed)
    if spare >= 1:
        hi = min(hi, length / spare * 1.001 + 1e-12)
    # Whether a walk keeps >= k is all the search asks: each walk stops at its k-th point.
    lo = hi / 2.0
    lo_pts = _greedy_walk(dense, lo, anchors, fixed=fixed, stop=k)
    while len(lo_pts) < k:
        hi = lo
        lo /= 2.0
        if lo < 1e-9:
            return lo, lo_pts
        lo_pts = _greedy_walk(dense, lo, anchors, fixed=fixed, stop=k)

    def walk(d):
        pts = _greedy_walk(dense, d, anchors, fixed=fixed, stop=k)
        return len(pts), pts
    return _largest_holding(walk, k, lo, lo_pts, hi)


SEARCH_TOLERANCE = 1e-3   # the spacing searches stop with the largest spacing known to 0.1 %


def _largest_holding(count_at, k, lo, lo_value, hi):
    """Bisection: the largest spacing (to SEARCH_TOLERANCE) at which count_at(d) -> (count,
    value) still counts >= k, and its value, from lo (which does, value lo_value) and hi (which
    does not)."""
    while (hi - lo) > SEARCH_TOLERANCE * hi:
        mid = 0.5 * (lo + hi)
        count, value = count_at(mid)
        if count >= k:
            lo, lo_value = mid, value
        else:
            hi = mid
    return lo, lo_value


SHORT_STROKE_GOALS = 4   # a short open stroke (Q's tail, G's bar) gets up to this many goals
SHORT_STROKE_SHARE = 0.5   # ... while the short strokes' fixed goals are at most this share of k


def _short_stroke_points(dense, k, floor):
    """Goals fixed evenly along each short open stroke, ends included, before the walk.

    A stroke's share of k goals is k * its length / the total length (in spacings). An open stroke
    with a share below SHORT_STROKE_GOALS - 1 gets ceil(share) + 1 goals, at most
    SHORT_STROKE_GOALS and no closer than `floor` (to each other, also across strokes): without them a short stroke that crosses or
    touches a longer one walked before it (the tail of a Q through its bowl) keeps only its two
    end anchors, and its outer end is a lone dot. The rule is for a few short strokes on a longer
    shape: where every stroke is short (an E, a W or a Z for 10-12 robots) the fixed goals would
    take more than SHORT_STROKE_SHARE of k (each stroke counts its shared ends again: an E at
    k = 10 fixed 11), the walk left nothing to space and the long stroke kept its ends only; there
    none are fixed and the walk spaces every stroke. Returns [n, 2] points (empty when none)."""
    total = sum(arc[-1] for _, arc in dense)
    out = []
    for pts, arc in dense:
        length = arc[-1]
        if len(pts) < 2 or not length > 0 or _same_point(pts[0], pts[-1]):
            continue
        share = k * length / total
        if share >= SHORT_STROKE_GOALS - 1:
            continue
        n = min(SHORT_STROKE_GOALS, int(math.ceil(share - 1e-9)) + 1,
                int(math.floor(length / floor * (1 - 1e-9))) + 1)
        if n <= 2:
            continue
        t = length * np.arange(n) / (n - 1)
        new = _points_at(pts, arc, t)
        # Only a set that keeps `floor` to itself and to the other strokes' fixed points (a stroke
        # that folds back, two short strokes side by side: those keep their anchors only).
        if min_pairwise_distance(np.concatenate(out + [new])) >= floor:
            out.append(new)
    if not out or sum(len(o) for o in out) > SHORT_STROKE_SHARE * k:
        return np.zeros((0, 2))
    return np.concatenate(out)


def stroke_capacity(strokes, spacing):
    """How many points the walk keeps `spacing` apart along the strokes, their anchors first."""
    stroke_list = _as_stroke_list(strokes)
    return len(_greedy_walk(_densify(stroke_list, math.inf), spacing, shape_anchors(stroke_list)))


def points_along(strokes, spacing, min_spacing):
    """As many points as fit about `spacing` apart along the strokes (the walk's count there),
    spread evenly by resample_to_k, pairwise >= min_spacing: the boxes of a shape's picture."""
    stroke_list = _as_stroke_list(strokes)
    return resample_to_k(stroke_list, stroke_capacity(stroke_list, spacing), min_spacing=min_spacing, max_scale=1.0)


def min_pairwise_distance(points):
    pts = np.asarray(points, dtype=float)
    if len(pts) < 2:
        return math.inf
    from scipy.spatial import cKDTree
    d, _ = cKDTree(pts).query(pts, k=2)
    return float(d[:, 1].min())


def _join_strokes(strokes, tol=1e-9):
    """Open strokes that meet end to end (the two bars of an L or a V) joined into one polyline,
    so that their offset curves go round the corner instead of ending in two notched ends."""
    out = [np.asarray(s, dtype=float) for s in strokes]
    merged = True
    while merged:
        merged = False
        for i in range(len(out)):
            a = out[i]
            if len(a) < 2 or _same_point(a[0], a[-1], atol=tol):
                continue
            for j in range(i + 1, len(out)):
                b = out[j]
                if len(b) < 2 or _same_point(b[0], b[-1], atol=tol):
                    continue
                for x, y in ((a, b), (a, b[::-1]), (a[::-1], b), (a[::-1], b[::-1])):
                    if _same_point(x[-1], y[0], atol=tol):
                        out[i] = np.vstack([x, y[1:]])
                        del out[j]
                        merged = True
                        break
                if merged:
                    break
            if merged:
                break
    return out


def lane_strokes(strokes, lanes, spacing, inward=False):
    """The strokes drawn `lanes` goals thick: closed curves parallel to the shape's outline at
    offsets spacing/2, 3*spacing/2, ... (even lanes) or the strokes themselves plus curves at
    spacing, 2*spacing, ... (odd lanes), so that neighbouring lanes lie exactly `spacing` apart
    across the stroke. They are the outlines of the strokes buffered (flat ends, round corners),
    so where strokes meet or cross the lanes merge instead of overlapping; the straight free ends
    are first carried on by the outermost offset (`_straight_ends_carried_on`), so the flat ends lie
    where a pen that wide would end the stroke. Corners are round:
    every lane stays exactly its offset from the stroke, also around the corner of an L (a mitre
    would put the corner up to twice as far out, a lone goal off the letter).

    inward=True (two lanes only): the strokes themselves plus, for each stroke, the one-sided
    offset curve at `spacing` on the side facing the centre of the shape's bounding box (the
    inside of a C or an O, the inner corner of an L), cut back by `spacing` at every free end
    (one that touches no other stroke). The outline and the openings stay where the thin glyph
    has them; the second lane lies inside, ending short of the ends, so a bold C stays open."""
    from shapely.geometry import LineString, Point
    from shapely.ops import unary_union

    lanes = int(lanes)
    stroke_list = _as_stroke_list(strokes)
    if lanes <= 1:
        return stroke_list
    if inward:
        if lanes != 2:
            raise ValueError(f"inward lanes are drawn 2 lanes thick, got {lanes}")
        return stroke_list + _inward_lanes(stroke_list, spacing)
    half = (lanes - 1) / 2.0
    joined = []
    for s in _join_strokes(stroke_list):
        keep = np.concatenate([[True], np.linalg.norm(np.diff(s, axis=0), axis=1) > 0]) if len(s) > 1 else [True]
        joined.append(s[keep])
    joined = _straight_ends_carried_on(joined, half * spacing)
    centre = unary_union([Point(s[0]) if len(s) == 1 else LineString(s) for s in joined])
    out = []
    for j in range(lanes // 2):
        offset = (half - j) * spacing
        grown = centre.buffer(offset, cap_style="flat" if centre.length > 0 else "square",
                              join_style="round")
        polys = getattr(grown, "geoms", [grown])
        for poly in polys:
            if poly.is_empty:
                continue
            for ring in [poly.exterior, *poly.interiors]:
                out.append(np.asarray(ring.coords, dtype=float))
    if lanes % 2:
        out.extend(joined)
    return out


END_STRAIGHT_DEGREES = 10.0   # a stroke is straight at its end if it turns at most this much there


def _straight_ends_carried_on(joined, length):
    """The strokes with each free end carried on along its last segment by `length` (a bold
    stroke's half-thickness), where the stroke is straight there: it turns at most
    END_STRAIGHT_DEGREES over twice that length. A free end is an end of an open stroke farther
    than OPENING_TOUCH x the shape's larger side from the other strokes and from the rest of its
    own (not the end of a bar on a stem). So every lane, the middle one of odd lanes too, ends on
    one cap line that far out, and a bold foot, bar or tail keeps its length beside the stroke's
    thickness; a curled end (an S's, a C's) is left where it is, since carried on along its
    tangent it would leave the curve and close the opening."""
    from shapely.geometry import LineString, Point
    from shapely.ops import substring

    if not length > 0 or not joined:
        return joined
    tol = OPENING_TOUCH * float(np.ptp(np.concatenate(joined), axis=0).max())
    shapes = [Point(s[0]) if len(s) == 1 else LineString(s) for s in joined]
    out = []
    for i, s in enumerate(joined):
        if len(s) < 2 or _same_point(s[0], s[-1], atol=1e-9):
            out.append(s)
            continue
        line = shapes[i]
        rests = (substring(line, min(2.0 * tol, line.length), line.length),
                 substring(line, 0.0, max(line.length - 2.0 * tol, 0.0)))
        for at_start, rest in zip((True, False), rests):
            seq = s if at_start else s[::-1]
            end = Point(seq[0])
            if (rest.length > 0 and rest.distance(end) <= tol) or not _straight_at_start(seq, 2.0 * length) or any(
                    shapes[j].distance(end) <= tol for j in range(len(shapes)) if j != i):
                continue
            d = seq[0] - seq[1]
            seq = np.vstack([seq[0] + d / np.linalg.norm(d) * length, seq])
            s = seq if at_start else seq[::-1]
        out.append(s)
    return out


def _straight_at_start(seq, length):
    """Whether the polyline turns at most END_STRAIGHT_DEGREES over its first `length` of arc."""
    seg = np.diff(seq, axis=0)
    upto = int(np.searchsorted(np.cumsum(np.linalg.norm(seg, axis=1)), length)) + 1
    ang = np.arctan2(seg[:upto, 1], seg[:upto, 0])
    return float(np.degrees(np.abs(np.angle(np.exp(1j * (ang - ang[0]))))).max()) <= END_STRAIGHT_DEGREES


def _inward_lanes(stroke_list, spacing):
    """The second lane of `lane_strokes(..., 2, inward=True)`."""
    from shapely.geometry import LineString, Point
    from shapely.ops import substring

    allpts = np.concatenate(stroke_list)
    centre = (allpts.min(axis=0) + allpts.max(axis=0)) / 2.0
    joined = []
    for s in _join_strokes(stroke_list):
        keep = np.concatenate([[True], np.linalg.norm(np.diff(s, axis=0), axis=1) > 0]) if len(s) > 1 else [True]
        joined.append(s[keep])
    shapes = [Point(s[0]) if len(s) == 1 else LineString(s) for s in joined]
    out = []
    for i, s in enumerate(joined):
        if len(s) < 2:
            continue
        best = None
        for side in (spacing, -spacing):
            off = shapes[i].offset_curve(side, join_style="round")
            parts = [g for g in getattr(off, "geoms", [off]) if not g.is_empty and g.length > 0]
            if not parts:
                continue
            mean = float(np.linalg.norm(np.concatenate([np.asarray(g.coords) for g in parts]) - centre,
                                        axis=1).mean())
            if best is None or mean < best[0]:
                best = (mean, parts)
        if best is None:
            continue
        closed = len(s) > 2 and _same_point(s[0], s[-1])
        others = [g for j, g in enumerate(shapes) if j != i]
        tol = 1e-9 * max(1.0, shapes[i].length)
        free = [not closed and all(o.distance(Point(e)) > tol for o in others) for e in (s[0], s[-1])]
        for part in best[1]:
            # shapely keeps the direction of the line on both sides: the start is near s[0].
            t0, t1 = (spacing if free[0] else 0.0), (spacing if free[1] else 0.0)
            if part.length > t0 + t1 + 1e-12:
                out.append(np.asarray(substring(part, t0, part.length - t1).coords, dtype=float))
    return out


def _bold_at(stroke_list, lanes, spacing, limit, inward=False, with_scale=False):
    """The lanes of the strokes scaled about the origin (offsets stay `spacing`) as large as fits
    in the square |x|, |y| <= limit (and the scale of the centre line, with_scale=True)."""
    extent = float(np.abs(np.concatenate(stroke_list)).max())
    thick = 0.0 if inward else (lanes - 1) / 2.0 * spacing
    scale = (limit - thick) / extent
    for _ in range(8):
        if not scale > 0:
            return (None, 0.0) if with_scale else None
        lanes_pts = lane_strokes([s * scale for s in stroke_list], lanes, spacing, inward)
        reach = float(np.abs(np.concatenate(lanes_pts)).max())
        if reach <= limit:
            return (lanes_pts, scale) if with_scale else lanes_pts
        # The offsets do not scale with the centre line: shrink it by what still sticks out.
        overshoot = reach - scale * extent
        scale = min(scale * (1.0 - 1e-9), (limit - overshoot) / extent * (1.0 - 1e-9))
    return (None, 0.0) if with_scale else None


def _bold_count(stroke_list, lanes, spacing, limit, inward=False, stop=None):
    """How many points the walk keeps on the lanes at this spacing (counting stops at `stop`),
    and the walk's (dense, anchors)."""
    strokes = _bold_at(stroke_list, lanes, spacing, limit, inward)
    if strokes is None:
        return 0, None
    dense = _densify(strokes, math.inf)
    anchors = shape_anchors(strokes)
    return len(_greedy_walk(dense, spacing, anchors, stop=stop)), (dense, anchors)


def _bold_spacing(stroke_list, k, min_spacing, lanes, limit, inward=False, at_min=None):
    """The largest spacing (along and across the lanes) at which the strokes drawn `lanes` thick
    hold k points, and the walk's (dense, anchors) there; None when even min_spacing holds fewer.
    at_min: _bold_count's answer at min_spacing * (1 + 2e-9), where the caller has it already."""
    lo = min_spacing * (1.0 + 2e-9)
    count, lo_walk = at_min if at_min is not None else _bold_count(stroke_list, lanes, lo, limit, inward, stop=k)
    if count < k:
        return None
    hi = lo * 1.25
    for _ in range(40):
        count, walk = _bold_count(stroke_list, lanes, hi, limit, inward, stop=k)
        if count < k:
            break
        lo, lo_walk = hi, walk
        hi *= 1.25
    return _largest_holding(lambda d: _bold_count(stroke_list, lanes, d, limit, inward, stop=k), k, lo, lo_walk, hi)


def _resample_bold(stroke_list, k, min_spacing, lanes, limit, inward=False):
    """k points on the strokes drawn `lanes` thick, spaced (along and across the lanes) as
    widely as fits; None when even min_spacing leaves fewer than k."""
    found = _bold_spacing(stroke_list, k, min_spacing, lanes, limit, inward)
    if found is None:
        return None
    spacing, (dense, anchors) = found
    return _select(dense, anchors, spacing, k)


OPENING_SPACINGS = 3.0   # centred lanes may narrow an opening to no less than this many spacings


OPENING_TOUCH = 0.05     # an end this close to another stroke (x the shape's larger side) touches it


def shape_opening(strokes, touch=OPENING_TOUCH):
    """The narrowest opening of a shape: the smallest distance between two free ends (ends of
    open strokes farther than `touch` times the shape's larger side from every other stroke:
    font data leaves the ends of an A's bar a little off its legs), of different strokes or of one
    stroke that runs at least twice that distance between them (the two ends of a C; not the two
    ends of a short bar). inf when there is none."""
    from shapely.geometry import LineString, Point
    from shapely.ops import substring

    stroke_list = _as_stroke_list(strokes)
    allpts = np.concatenate(stroke_list)
    tol = touch * float(np.ptp(allpts, axis=0).max())
    joined = [s for s in _join_strokes(stroke_list) if len(s) > 1]
    shapes = [LineString(s) for s in joined]
    ends = []   # (stroke index, point)
    for i, s in enumerate(joined):
        if _same_point(s[0], s[-1], atol=1e-9):
            continue
        length = shapes[i].length
        if not length > 4.0 * tol:
            continue
        # The rest of the stroke itself counts too (a P drawn as one polyline ends on its stem).
        rest = [substring(shapes[i], 2.0 * tol, length), substring(shapes[i], 0.0, length - 2.0 * tol)]
        for e, own in zip((s[0], s[-1]), rest):
            if own.distance(Point(e)) > tol and all(
                    shapes[j].distance(Point(e)) > tol for j in range(len(shapes)) if j != i):
                ends.append((i, e))
    best = math.inf
    for a in range(len(ends)):
        for b in range(a + 1, len(ends)):
            (i, p), (j, q) = ends[a], ends[b]
            d = float(np.linalg.norm(p - q))
            if i != j or shapes[i].length >= 2.0 * d:
                best = min(best, d)
    return best


def _even_floor(spacing, min_spacing):
    return max(EVEN_FRACTION * spacing, min_spacing * (1.0 + 1e-8))


def resample_to_k(strokes, k, min_spacing, max_scale=1.0, max_lanes=1, limit=None):
    """Exactly k points spread evenly along the strokes, pairwise at least min_spacing apart.

    strokes: list of [n, 2] polylines (world units, shape centred on the origin). The points are
    spread as widely as the shape allows; when even that is closer than min_spacing, the shape is
    scaled up about the origin by at most max_scale. When that is still too little stroke, and
    max_lanes > 1, the strokes are drawn thicker: 2, 3, ... max_lanes parallel lanes
    (`lane_strokes`, a bold letter), the fewest that hold k, inside the square |x|, |y| <= limit
    (default: max_scale times the shape's largest |x| or |y|, the arena limit for a centred
    shape), again as widely spaced as fits. Beyond that raises ShapeDoesNotFit with the largest
    k that fits (its `largest_k` attribute).
    """
    k = int(k)
    if k < 1:
        raise SynthesisError(f"the number of robots must be at least 1, got {k}")
    stroke_list = _as_stroke_list(strokes)
    allpts = np.concatenate(stroke_list)
    diag = float(np.linalg.norm(allpts.max(axis=0) - allpts.min(axis=0)))
    length = stroke_length(stroke_list)
    if k == 1:
        return allpts[:1].copy()
    if not diag > 0:
        raise SynthesisError("the shape is a single point; it needs at least two distinct points")
    dense = _densify(stroke_list, math.inf)
    # Where strokes cross, both need the goal there: without it the walk keeps one goal somewhere
    # near the crossing and the arms of an X come out uneven.
    anchors = np.vstack([shape_anchors(stroke_list), stroke_crossings(stroke_list)])
    fixed = _short_stroke_points(dense, k, min_spacing * (1.0 + 1e-8))
    if len(fixed):
        spacing, pts = _largest_spacing_for(dense, anchors, k, diag, fixed)
        if len(pts) >= k and spacing >= min_spacing * (1.0 + 1e-8):
            return _select(dense, anchors, spacing, k, fixed, _even_floor(spacing, min_spacing), min_spacing)
    # One lane holds k (at the closest spacing the largest scale allows) or bolder lanes are
    # needed: asked first, so a shape that needs lanes skips the search for the widest spacing.
    at_limit = _greedy_walk(dense, min_spacing / max_scale * (1.0 + 2e-9), anchors, stop=k)
    if len(at_limit) >= k:
        spacing, pts = _largest_spacing_for(dense, anchors, k, diag)
        # The walk's float tolerance (1e-9) is paid back here, so spacing >= min_spacing holds exactly.
        if len(pts) >= k and spacing >= min_spacing * (1.0 + 1e-8):
            return _select(dense, anchors, spacing, k, floor=_even_floor(spacing, min_spacing),
                           min_spacing=min_spacing)
        needed = max(1.0, min_spacing / max(spacing, 1e-12)) * (1.0 + 2e-9)
        if len(pts) >= k and needed <= max_scale:
            # Walking the shape scaled by s at spacing s*d keeps the same points scaled by s.
            return _select(dense, anchors, spacing, k) * needed
        return _select(dense, anchors, min_spacing / max_scale * (1.0 + 2e-9), k) * max_scale
    largest = len(at_limit)   # the walk stopped short of k: all it keeps
    lanes_tried = 1
    if max_lanes > 1 and min_spacing > 0:
        if limit is None:
            limit = max_scale * float(np.abs(allpts).max())
        opening = shape_opening(stroke_list)
        for lanes in range(2, int(max_lanes) + 1):
            lanes_tried = lanes
            count, walk = _bold_count(stroke_list, lanes, min_spacing * (1.0 + 2e-9), limit)
            if count >= k:
                spacing, (dense, anchors) = _bold_spacing(stroke_list, k, min_spacing, lanes, limit,
                                                          at_min=(count, walk))
                if lanes == 2 and math.isfinite(opening):
                    # Lanes centred on the strokes narrow every opening by a lane spacing (and
                    # shrink the letter); where that leaves less than OPENING_SPACINGS spacings
                    # (the mouth of a C), the second lane goes inside instead, if it holds k.
                    _, scale = _bold_at(stroke_list, lanes, spacing, limit, with_scale=True)
                    if opening * scale - (lanes - 1) * spacing < OPENING_SPACINGS * spacing:
                        inner = _resample_bold(stroke_list, k, min_spacing, 2, limit, inward=True)
                        if inner is not None:
                            return inner
                return _select(dense, anchors, spacing, k)
            largest = max(largest, count)
    thick = f" even drawn {lanes_tried} lanes thick," if lanes_tried > 1 else ""
    raise ShapeDoesNotFit(
        f"{k} robots need about {k * min_spacing:.1f} units of stroke at spacing {min_spacing:.2f};"
        f"{thick} this shape has {length * max_scale:.1f} at the arena limit — use at most {largest} "
        f"robots or a larger arena", largest_k=largest)
