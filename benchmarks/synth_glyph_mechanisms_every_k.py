"""Resampler variants tried against "every letter and digit >= 0.95 at K = 10-40" (issue 34, item 5).

For each variant, the number of (symbol, K) cases whose goals read >= 0.95 (quality/letters.py, the
glyphs the synthesizer draws now, the K of benchmarks/synth_robot_glyphs.py), and the cases it
gains and loses against the shipped resampler. The variants are experiments here, not the
synthesizer's resampler; each is swapped in for the run of its row only:

- constants: one of geometry's tuning constants set to another value;
- walk order: the greedy walk visits the strokes longest first, or in reverse order;
- evening by the longest gap: geometry._even_runs moves a goal where that shortens the longest
  gap between runs (instead of the longest / shortest ratio), with goals down to 0.8 x spacing;
- mirror halves: a glyph symmetric about its vertical axis is resampled on its left half and
  mirrored (where the parity of K allows, and the goals stay >= 0.8 x the shipped spacing);
- paired lanes: a glyph drawn 2 (or 3) lanes bold gets its goals in rows across the stroke (the
  centre line walked at the spacing, each point offset along the normal, mitred at corners)
  instead of walking each lane's outline on its own;
- curvature-weighted runs: every run (not only a hairpin, geometry._round_hairpins) is spread
  evenly in arc length plus w spacings per radian of turn (the turn at corners, which are anchors
  already, not counted), its goals down to 0.55 of the walk's spacing;
- runs re-spaced at the even floor: geometry._rebalance run again with the floor of
  geometry._even_runs (EVEN_FRACTION x the walk's spacing), where at the walk's spacing it left a
  run uneven (acute junctions: an N, an M);
- bold lanes: the lanes of geometry.lane_strokes (the outlines of the strokes buffered, shipped
  with flat ends and round corners) with square ends (each lane carried on past the stroke's end by
  its offset, so a bold foot or bar keeps its length) and / or mitred corners (limit 2: a right
  angle stays square, an acute one is bevelled); on top of the shipped straight free ends carried
  on (geometry._straight_ends_carried_on); "ends not carried on" is the lanes before that.

    python benchmarks/synth_glyph_mechanisms_every_k.py [--only TEXT] [K ...]
        (default: the K of synth_robot_glyphs; --only: the variants whose name contains TEXT)
"""
import contextlib
import math
import string

import numpy as np
from scipy.spatial import cKDTree

from lgpf_pattern_synth import builtin_shapes, geometry, synthesis
from lgpf_pattern_synth.config import SynthConfig
from lgpf_pattern_synth.errors import ShapeDoesNotFit
from lgpf_pattern_synth.quality.letters import LetterRecognizer
from lgpf_pattern_synth.synth_eval import shape_prompt

GLYPHS = string.ascii_uppercase + string.digits
TARGET = 0.95
KS = list(range(10, 21)) + [22, 25, 30, 35, 40]
SHIPPED = geometry.resample_to_k


@contextlib.contextmanager
def patched(module, **values):
    old = {name: getattr(module, name) for name in values}
    for name, value in values.items():
        setattr(module, name, value)
    try:
        yield
    finally:
        for name, value in old.items():
            setattr(module, name, value)


def scores(recognizer, ks):
    """{(symbol, K): score} with whatever resampler synthesis uses now."""
    out = {}
    for k in ks:
        cfg = SynthConfig(robots=k)
        for g in GLYPHS:
            try:
                goals, _, _ = synthesis._goals_from_strokes(shape_prompt(g), builtin_shapes.text_strokes(g), cfg)
            except ShapeDoesNotFit:
                continue
            out[(g, k)] = recognizer.score(goals, g)
    return out


# --- walk order and evening -------------------------------------------------------------------

def densify_ordered(order):
    plain = geometry._densify

    def dense(strokes, step):
        d = plain(strokes, step)
        return d[::-1] if order == "reversed" else sorted(d, key=lambda run: -run[1][-1])
    return dense


def even_by_longest_gap():
    """geometry._even_runs with its acceptance test on the longest gap alone."""
    import inspect
    src = inspect.getsource(geometry._even_runs)
    old = "if max(trial) / min(trial) > (1.0 - EVEN_GAIN) * max(gaps) / min(gaps):"
    if old not in src:
        raise RuntimeError("geometry._even_runs changed: update this variant")
    namespace = {}
    exec(src.replace(old, "if max(trial) > (1.0 - EVEN_GAIN) * max(gaps):"), vars(geometry), namespace)
    return namespace["_even_runs"]


# --- mirror halves ------------------------------------------------------------------------------

def left_half(stroke_list, tol):
    """The strokes clipped to x <= 0, or None where the glyph is not mirror symmetric or has a stroke
    on its axis."""
    from shapely import clip_by_rect
    from shapely.geometry import LineString
    dense = np.concatenate([p for p, _ in geometry._densify(stroke_list, tol)])
    if cKDTree(dense).query(dense * [-1, 1])[0].max() > 2 * tol:
        return None
    lo = np.concatenate(stroke_list).min(axis=0) - 1.0
    hi = np.concatenate(stroke_list).max(axis=0) + 1.0
    out = []
    for s in stroke_list:
        if len(s) < 2 or np.abs(s[:, 0]).max() <= tol:
            return None
        clipped = clip_by_rect(LineString(s), lo[0], lo[1], 0.0, hi[1])
        out += [np.asarray(p.coords) for p in getattr(clipped, "geoms", [clipped])
                if p.geom_type == "LineString" and p.length > tol]
    return out or None


def mirrored(strokes, k, min_spacing, **kw):
    shipped = SHIPPED(strokes, k, min_spacing, **kw)
    stroke_list = geometry._as_stroke_list(strokes)
    tol = 1e-3 * float(np.ptp(np.concatenate(stroke_list), axis=0).max())
    half = left_half(stroke_list, tol)
    if half is None:
        return shipped
    axis = []
    for p in (q for s in half for q in (s[0], s[-1]) if abs(q[0]) <= tol):
        if all(np.linalg.norm(p - q) > tol for q in axis):
            axis.append(p)
    if (k + len(axis)) % 2:
        return shipped
    try:
        g = SHIPPED(half, (k + len(axis)) // 2, min_spacing / 2, **kw)
    except ShapeDoesNotFit:
        return shipped
    on = np.abs(g[:, 0]) <= tol
    g[on, 0] = 0.0
    full = np.concatenate([g, g[~on] * [-1, 1]])
    if on.sum() != len(axis) or len(full) != k or geometry.min_pairwise_distance(full) < max(
            min_spacing * (1 + 1e-8), 0.8 * geometry.min_pairwise_distance(shipped)):
        return shipped
    return full


# --- paired lanes -------------------------------------------------------------------------------

def normals(dense, points):
    """The centre line's unit normal at each point, mitred (1 / cos of half the turn, at most 2)
    where it lies on two segments (a corner, a junction)."""
    segs = [(q[:-1], np.diff(q, axis=0)) for q, _ in dense if len(q) > 1]
    out = np.zeros_like(points)
    for i, p in enumerate(points):
        near = []
        for a, v in segs:
            t = np.clip(((p - a) * v).sum(1) / np.maximum((v * v).sum(1), 1e-300), 0.0, 1.0)
            near += list(zip(np.linalg.norm(a + t[:, None] * v - p, axis=1), v))
        dmin = min(d for d, _ in near)
        units = [v / np.linalg.norm(v) for d, v in near if d <= dmin + 1e-6 and np.linalg.norm(v) > 0]
        total = sum((u if u @ units[0] >= 0 else -u) for u in units)
        norm = float(np.linalg.norm(total))
        u = total / norm if norm > 0 else units[0]
        cos_half = min(1.0, norm / len(units)) if len(units) > 1 else 1.0
        out[i] = np.array((-u[1], u[0])) / max(cos_half, 0.5)
    return out


def paired_points(stroke_list, lanes, d, limit):
    found, scale = geometry._bold_at(stroke_list, lanes, d, limit, with_scale=True)
    if found is None:
        return np.zeros((0, 2))
    centre = [s * scale for s in stroke_list]
    dense = geometry._densify(centre, math.inf)
    c = geometry._greedy_walk(dense, d, geometry.shape_anchors(centre))
    n = normals(dense, c)
    rows = np.stack([c + (j - (lanes - 1) / 2.0) * d * n for j in range(lanes)], axis=1).reshape(-1, 2)
    kept = []
    for p in rows:
        if all(((p - q) ** 2).sum() >= d * d * (1 - 1e-9) for q in kept):
            kept.append(p)
    kept = np.array(kept).reshape(-1, 2)
    return kept if not len(kept) or np.abs(kept).max() <= limit * (1 + 1e-9) else np.zeros((0, 2))


def paired(lanes_to_pair):
    bold_calls = []
    plain_bold = geometry._bold_spacing

    def recording(stroke_list, k, min_spacing, lanes, limit, inward=False):
        bold_calls.append((lanes, inward, limit))
        return plain_bold(stroke_list, k, min_spacing, lanes, limit, inward)

    def resample(strokes, k, min_spacing, **kw):
        bold_calls.clear()
        with patched(geometry, _bold_spacing=recording):
            shipped = SHIPPED(strokes, k, min_spacing, **kw)
        if not bold_calls or any(c[1] for c in bold_calls) or bold_calls[-1][0] not in lanes_to_pair:
            return shipped
        lanes, _, limit = bold_calls[-1]
        stroke_list = geometry._as_stroke_list(strokes)
        count = lambda d: (len(p := paired_points(stroke_list, lanes, d, limit)), p)   # noqa: E731
        lo = min_spacing * (1 + 2e-9)
        n, pts = count(lo)
        if n < k:
            return shipped
        hi = lo * 1.25
        while count(hi)[0] >= k:
            lo, hi = hi, hi * 1.25
        _, pts = geometry._largest_holding(count, k, lo, count(lo)[1], hi)
        return pts[geometry._thin_indices(pts, k, np.zeros(len(pts), bool))]
    return resample


# --- curvature-weighted runs, re-spacing at the even floor, bold lanes' ends and corners ------------

def curvature_weighted(weight, fraction=0.55):
    """geometry._round_hairpins for every run: arc length plus `weight` spacings per radian of
    turn, the turn at anchor corners left out; goals down to `fraction` of the walk's spacing."""
    def spread(dense, points, origins, spacing, floor):
        points = points.copy()
        low = max(fraction * spacing, floor)
        sq = low * low * (1.0 - 1e-9)
        for s, b0, b1, run, loop in geometry._runs(dense, points, origins):
            pts, arc = dense[s]
            if not len(run) or len(pts) < 3:
                continue
            turn = np.abs(geometry._turn_at_vertices(pts))
            if np.allclose(pts[0], pts[-1]):
                v0, v1 = pts[1] - pts[0], pts[-1] - pts[-2]
                turn[0] = turn[-1] = abs((math.atan2(v0[1], v0[0]) - math.atan2(v1[1], v1[0]) + math.pi)
                                         % (2 * math.pi) - math.pi) / 2
            turn = np.where(turn > math.radians(geometry.CORNER_DEGREES), 0.0, turn)
            warped = arc + weight * spacing * (np.cumsum(turn) - 0.5 * turn)
            length, total = arc[-1], warped[-1]

            def warp(b):
                return np.interp(b, arc, warped) if b <= length else total + np.interp(b - length, arc, warped)
            w0, w1 = warp(b0), warp(b1)
            steps = np.arange(len(run)) / len(run) if loop else np.arange(1, len(run) + 1) / (len(run) + 1)
            ws = (w0 + (w1 - w0) * steps) % total if loop else w0 + (w1 - w0) * steps
            targets = np.where(ws <= total, np.interp(ws, warped, arc), length + np.interp(ws - total, warped, arc))
            new = geometry._points_at(pts, arc, targets % length if b1 > length or loop else targets)
            if geometry._fits(points, run, new, sq):
                points[run] = new
        return points
    return spread


def rebalanced_at_even_floor():
    """geometry._select with the runs re-spaced once more at the even floor before the goals move
    between runs."""
    import inspect
    src = inspect.getsource(geometry._select)
    old = "        points, origins = _even_runs(dense, points, origins, floor)\n"
    if old not in src:
        raise RuntimeError("geometry._select changed: update this variant")
    namespace = {}
    exec(src.replace(old, "        points, origins = _rebalance(dense, points, origins, floor)\n" + old),
         vars(geometry), namespace)
    return namespace["_select"]


def lanes_drawn(cap, join, mitre_limit=2.0):
    """geometry.lane_strokes with the lanes' ends and corners drawn another way: cap "square"
    carries every lane on past the stroke's end by its offset (the foot of a bold L keeps its
    length), join "mitre" keeps a right-angled corner square (bevelled beyond mitre_limit)."""
    import inspect
    src = inspect.getsource(geometry.lane_strokes)
    old = """cap_style="flat" if centre.length > 0 else "square",
                              join_style="round")"""
    if old not in src:
        raise RuntimeError("geometry.lane_strokes changed: update this variant")
    namespace = {}
    exec(src.replace(old, f"""cap_style={cap!r} if centre.length > 0 else "square",
                              join_style={join!r}, mitre_limit={mitre_limit!r})"""), vars(geometry), namespace)
    return namespace["lane_strokes"]


def variants():
    """(name, context manager) for every variant."""
    rows = [("shipped", contextlib.nullcontext())]
    for name, value in (("EVEN_FRACTION", 0.8), ("EVEN_FRACTION", 0.7), ("EVEN_GAIN", 0.0),
                        ("CORNER_DEGREES", 45.0), ("CORNER_DEGREES", 65.0), ("HAIRPIN_WEIGHT", 0.5),
                        ("HAIRPIN_WEIGHT", 1.5), ("HAIRPIN_FRACTION", 0.45), ("HAIRPIN_FRACTION", 0.7),
                        ("SHORT_STROKE_GOALS", 3), ("SHORT_STROKE_GOALS", 5), ("OPENING_SPACINGS", 2.0),
                        ("OPENING_SPACINGS", 4.0)):
        rows.append((f"{name} = {value} (shipped {getattr(geometry, name)})", patched(geometry, **{name: value})))
    for order in ("longest first", "reversed"):
        rows.append((f"walk order: {order}", patched(geometry, _densify=densify_ordered(order))))
    rows.append(("evening by the longest gap, floor 0.8", patched(geometry, _even_runs=even_by_longest_gap(),
                                                                  EVEN_FRACTION=0.8)))
    rows.append(("mirror halves", patched(synthesis, resample_to_k=mirrored)))
    for lanes in ((2,), (3,)):
        rows.append((f"paired lanes ({lanes[0]} lanes)", patched(synthesis, resample_to_k=paired(lanes))))
    for weight in (0.5, 1.0, 2.0):
        rows.append((f"curvature-weighted runs, {weight} spacings per radian",
                     patched(geometry, _round_hairpins=curvature_weighted(weight))))
    for fraction in (0.9, 0.8):
        rows.append((f"runs re-spaced at the even floor, EVEN_FRACTION = {fraction}",
                     patched(geometry, _select=rebalanced_at_even_floor(), EVEN_FRACTION=fraction)))
    for cap, join in (("square", "mitre"), ("square", "round"), ("flat", "mitre")):
        rows.append((f"bold lanes: {cap} ends, {join} corners",
                     patched(geometry, lane_strokes=lanes_drawn(cap, join))))
    rows.append(("bold lanes: ends not carried on",
                 patched(geometry, _straight_ends_carried_on=lambda joined, length: joined)))
    return rows


def main(ks, only=""):
    recognizer = LetterRecognizer()
    base = scores(recognizer, ks)
    print(f"shipped: {sum(s >= TARGET for s in base.values())} of {len(base)} >= {TARGET}", flush=True)
    for name, context in variants():
        if only not in name or name == "shipped":
            continue
        with context:
            now = scores(recognizer, ks)
        hit = sum(s >= TARGET for s in now.values())
        gained = [f"{g}{k} {now[(g, k)]:.2f}" for (g, k) in now if now[(g, k)] >= TARGET > base.get((g, k), 0)]
        lost = [f"{g}{k} {now[(g, k)]:.2f}" for (g, k) in now if base.get((g, k), 0) >= TARGET > now[(g, k)]]
        print(f"{name}: {hit} of {len(now)} >= {TARGET}; gains {', '.join(gained) or '-'}; "
              f"loses {', '.join(lost) or '-'}", flush=True)


if __name__ == "__main__":
    import argparse
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("ks", nargs="*", type=int, help="the K to score (default: those of synth_robot_glyphs)")
    parser.add_argument("--only", default="", help="run only the variants whose name contains this text")
    args = parser.parse_args()
    main(args.ks or KS, args.only)
