"""Text -> goal sets: one shape, or a chain of shapes ("a circle, then the letter E")."""
import re
from dataclasses import dataclass
from typing import List, Optional

import numpy as np

from .config import SynthConfig
from .errors import ShapeDoesNotFit, SynthesisError, shorten
from .geometry import image_to_world, min_pairwise_distance, order_into_strokes, points_along, resample_to_k
from .image_frame import BOX_PX
from .llm_backend import request_points
from .phrasing import parse_shape_prompt
from .silhouette import beyond_outline
from .shape_language import draw_parts, min_goals, texts, to_image
from .shape_program import request_program

BOX_SPACING_PX = 24.0   # picture of a built-in shape: BOX_PX boxes with a small gap

_CHAIN_SPLIT = re.compile(r"\s*(?:,\s*(?:and\s+)?then\b|\band\s+then\b|\bthen\b|\bfollowed\s+by\b|\bafter\s+that\b"
                          r"|;|->|→)\s*", re.IGNORECASE)


@dataclass
class SynthResult:
    prompt: str
    backend: str
    goals: np.ndarray            # [K, 2] world units
    boxes: Optional[np.ndarray]  # [N, 2] box centres in the image (the LLM's); None: from the strokes
    strokes_image: list          # polylines the goals were resampled from, image coordinates
    scale: float                 # > 1 when the shape had to be enlarged for the spacing
    program: Optional[object] = None   # the shape-language Program drawn (builtin, program mode)

    @property
    def image_points(self):
        """The pattern as box centres in the image frame (computed when first asked:
        synthesize() callers in training loops never need it)."""
        if self.boxes is None:
            self.boxes = _boxes_along(self.strokes_image)
        return self.boxes


def split_chain(prompt):
    """'a circle, then a square; then the letter E' -> ['a circle', 'a square', 'the letter E'].
    A chain with a step left empty ('the letter R, then', 'then a circle', 'a circle; ; a star') is
    refused, saying where: a shape left out must not pass silently as a shorter chain."""
    parts = [p.strip(" ,.") for p in _CHAIN_SPLIT.split(prompt)]
    if not any(parts):
        raise SynthesisError("the prompt is empty; describe a shape, e.g. 'the letter R'")
    if not all(parts):
        where = ("after its last 'then'" if not parts[-1] else "before its first 'then'" if not parts[0]
                 else "between two of its steps")
        raise SynthesisError(f"the prompt {shorten(prompt)!r} chains shapes (with then, ';' or '->') but names no "
                             f"shape {where}: give every step a shape, e.g. 'the letter R, then a circle', or "
                             f"drop the dangling 'then'")
    return parts


WORD_LANES = 1   # a word drawn in bold lanes is a blur of robots nobody reads: refuse instead


def _goals_from_strokes(prompt, strokes_image, cfg, size=1.0, word=False, thin=None, beyond=None):
    """Goals [K, 2] on the strokes (image coordinates); word=True (two or more characters) keeps
    them one lane thick, so a word that needs more stroke fails naming the K or arena that fit
    (thin=True does that for any shape). Where even that fails, beyond=True fills a closed
    outline and beyond=False (text) draws more lanes while they stay legible
    (silhouette.beyond_outline); None refuses."""
    thin = word if thin is None else thin
    strokes_world = image_to_world(strokes_image, cfg.half_width, cfg.margin, size=size)
    nominal_half = (cfg.half_width - cfg.margin) * size
    max_scale = max(1.0, cfg.arena_limit / nominal_half)
    max_lanes = min(cfg.max_lanes, WORD_LANES) if thin else cfg.max_lanes
    try:
        goals = resample_to_k(strokes_world, cfg.robots, cfg.min_spacing, max_scale=max_scale,
                              max_lanes=max_lanes, limit=cfg.arena_limit)
    except ShapeDoesNotFit as refusal:
        exc = refusal   # the outline's refusal, said below where nothing beyond it holds K either
        goals, beyond_why = (None, "") if beyond is None else beyond_outline(strokes_world, cfg, beyond, max_lanes)
    if goals is None:
        largest = max(exc.largest_k or 0, 1)
        # Stroke length grows with the arena, so the robots that fit grow about linearly with it.
        needed = cfg.radius + (cfg.arena_limit) * cfg.robots / largest * 1.05
        why = " (a word is drawn one robot thick unless bolder lanes keep it readable)" if word else ""
        raise ShapeDoesNotFit(
            f"{shorten(prompt)!r} for {cfg.robots} robots: {exc}{beyond_why} (half_width >= {needed:.1f} for "
            f"{cfg.robots} robots at spacing {cfg.min_spacing:.2f}){why}", largest_k=exc.largest_k) from None
    half_extent = float(np.abs(goals).max()) if len(goals) else 0.0
    scale = max(1.0, half_extent / nominal_half) if nominal_half > 0 else 1.0
    return goals, strokes_world, scale


def _boxes_along(strokes_image):
    """The shape as the paper draws it: as many BOX_PX boxes as fit about BOX_SPACING_PX apart,
    spread evenly along the strokes (the same resampling as the goals, in image pixels)."""
    return points_along(strokes_image, BOX_SPACING_PX, min_spacing=float(BOX_PX))


def llm_client(cfg, listener=None, deadline=None):
    """The OpenAIChatClient the openai backend uses for cfg (listener, deadline: see the client).
    httpx is imported here, so the built-in backend runs without it."""
    from .llm_client import OpenAIChatClient, support_cache_path
    return OpenAIChatClient(cfg.base_url, cfg.model, api_key_env=cfg.api_key_env,
                            temperature=cfg.temperature, timeout=cfg.timeout,
                            retries=cfg.retries, backoff=cfg.backoff, max_tokens=cfg.max_tokens,
                            deadline=deadline, listener=listener, support_cache=support_cache_path())


def _check_length(prompt, cfg):
    if len(prompt) > cfg.max_prompt_chars:
        raise SynthesisError(f"the prompt is {len(prompt)} characters long; at most {cfg.max_prompt_chars} are "
                             f"accepted (max_prompt_chars) — describe the shape in fewer words")


def synthesize_detailed(prompt, cfg: Optional[SynthConfig] = None, client=None) -> SynthResult:
    """One shape description -> SynthResult (goals plus what a picture of it needs)."""
    cfg = cfg or SynthConfig()
    _check_length(prompt, cfg)
    prompt = prompt.strip()
    if cfg.backend == "builtin":
        return program_result(prompt, parse_shape_prompt(prompt), cfg, "builtin")
    if client is None:
        with llm_client(cfg) as own:
            return _synthesize_llm(prompt, cfg, own)
    return _synthesize_llm(prompt, cfg, client)


def program_result(prompt, program, cfg, backend):
    """A shape-language Program -> SynthResult: the one executor both the phrasing parser's and
    the LLM's programs go through, then the spacing and resampling rules. The goals spread along
    all strokes, so each part of a composition gets goals by its stroke length; a composition
    whose parts would get fewer than they need to be seen (shape_language.min_goals) is refused
    with the numbers. Dots are one robot each; where K equals the number of parts, each part is one
    robot at its centre (N marks for N robots: "a circle of five stars" at K = 5)."""
    k = cfg.robots
    shape_strokes, labels, leaves = draw_parts(program, goals=k)
    marks = _marks(prompt, shape_strokes, labels, leaves, k)
    strokes_image = to_image(marks if marks is not None else shape_strokes)
    word = sum(len(t.replace(" ", "")) for t in texts(program.shape)) >= 2
    # A dot drawn in bold lanes is a cluster, no longer one robot: with dots, one lane.
    thin = word or (marks is None and any(leaf.kind == "dot" for leaf in leaves))
    # Beyond what the outline holds: a closed outline filled, text (a filled O is a disc) in more lanes.
    beyond = None if thin and not word else not texts(program.shape)
    goals, strokes_world, scale = _goals_from_strokes(prompt, strokes_image, cfg, size=program.size, word=word,
                                                      thin=thin, beyond=beyond)
    if marks is None and len(leaves) > 1 and _short_parts(goals, strokes_world, labels, leaves):
        allotted = _allotted_goals(strokes_world, labels, leaves, cfg, scale)
        if allotted is None:
            _refuse_short_parts(prompt, goals, strokes_world, labels, leaves, k)
        goals = allotted
    return SynthResult(prompt, backend, goals, None, to_image(shape_strokes) if marks is not None else strokes_image,
                       scale, program)


def _marks(prompt, strokes, labels, leaves, k):
    """The parts' centres when each is one robot (K = the number of parts, or only dots), else
    None. Raises ShapeDoesNotFit where dots and K do not match."""
    n = len(leaves)
    dots = sum(leaf.kind == "dot" for leaf in leaves)
    if n > 1 and dots == n and k != n:
        raise ShapeDoesNotFit(f"{shorten(prompt)!r} is {n} dots, one robot each, but there are {k} robots: "
                              f"ask for {k} dots, or use {n} robots", largest_k=n)
    if dots and dots < n and dots >= k:
        raise ShapeDoesNotFit(f"{shorten(prompt)!r} has {dots} dots, one robot each, and {n - dots} other parts: "
                              f"{k} robots leave none for those", largest_k=None)
    if n < 2 or k != n or any(leaf.kind == "text" for leaf in leaves):
        return None
    centres = []
    for i in range(n):
        pts = np.concatenate([s for s, l in zip(strokes, labels) if l == i])
        centres.append((pts.min(axis=0) + pts.max(axis=0)) / 2.0)
    centres = np.array(centres)
    gaps = np.linalg.norm(centres[:, None] - centres[None], axis=-1) + np.eye(n)
    return [c[None, :] for c in centres] if gaps.min() > 1e-6 else None


def _goals_per_part(points, strokes, labels, parts, tol):
    """How many of the points lie on each part: on the strokes they lie closest to, a point where
    parts meet (a boat's deck on the ends of its hull) counting for each of them."""
    dist = np.full((len(points), parts), np.inf)
    for s, label in zip(strokes, labels):
        if len(s) == 1:
            d = np.linalg.norm(points - s[0], axis=1)
        else:
            a, b = s[:-1], s[1:]
            ab = b - a
            t = np.einsum("pj,sj->ps", points, ab) - np.einsum("sj,sj->s", a, ab)[None]
            t = np.clip(t / np.maximum(np.einsum("sj,sj->s", ab, ab), 1e-18)[None], 0.0, 1.0)
            near = a[None] + t[..., None] * ab[None]
            d = np.linalg.norm(points[:, None] - near, axis=-1).min(axis=1)
        dist[:, label] = np.minimum(dist[:, label], d)
    return (dist <= dist.min(axis=1, keepdims=True) + tol).sum(axis=0)


def _part_lengths(strokes_world, labels, parts):
    lengths = np.zeros(parts)
    for st, label in zip(strokes_world, labels):
        lengths[label] += float(np.linalg.norm(np.diff(st, axis=0), axis=1).sum())
    return lengths


def _part_counts(goals, strokes_world, labels, parts):
    """How many of the goals lie on each part, the goals brought back to the strokes' scale."""
    pts = np.concatenate(strokes_world)
    extent = float(np.ptp(pts, axis=0).max())
    s = float(np.ptp(goals, axis=0).max()) / extent if extent > 0 else 1.0
    return _goals_per_part(goals / s, strokes_world, labels, parts, 1e-3 * extent)


def _short_parts(goals, strokes_world, labels, leaves):
    """(part index, the goals it needs) of each part that got fewer goals than it needs to be seen."""
    counts = _part_counts(goals, strokes_world, labels, len(leaves))
    return [(i, min_goals(leaf)) for i, leaf in enumerate(leaves)
            if min_goals(leaf) is not None and counts[i] < min_goals(leaf)]


ROUND_KINDS = ("circle", "ellipse")   # parts without corners: their fewest goals enclose, not draw, them
ROUND_SHARE = 0.5   # drawn part by part, a round part keeps at least this much of its share by length


def _floors(leaves, shares=None):
    """The goals each part needs to be seen (a text, judged on its own: 2, its two ends). With
    shares (each part's goals by stroke length), a round part also keeps ROUND_SHARE of its share:
    a polygon's corners draw it, but three goals on the face of a smiley at K = 8 are a triangle."""
    floors = np.array([min_goals(leaf) or 2 for leaf in leaves])
    if shares is not None:
        round_part = np.array([leaf.kind in ROUND_KINDS for leaf in leaves])
        floors = np.where(round_part, np.maximum(floors, np.ceil(ROUND_SHARE * np.asarray(shares) - 1e-9)), floors)
    return floors.astype(int)


def allot(lengths, floors, k):
    """k goals allotted to parts by stroke length, each at least its floor: the parts whose share
    falls below their floor get the floor, the rest share what is left by length (largest
    remainder). None where the floors alone exceed k."""
    lengths, floors = np.asarray(lengths, dtype=float), np.asarray(floors, dtype=int)
    if floors.sum() > k:
        return None
    at_floor = np.zeros(len(lengths), dtype=bool)
    while True:
        free = ~at_floor & (lengths > 0)
        rest = k - floors[~free].sum()
        share = np.zeros(len(lengths))
        if free.any():
            share[free] = rest * lengths[free] / lengths[free].sum()
        low = free & (share < floors)
        if not low.any():
            break
        at_floor |= low
    counts = np.where(free, np.floor(share), floors).astype(int)
    left = k - counts.sum()
    order = np.argsort(-(share - np.floor(share)) * free, kind="stable")
    counts[order[:left]] += 1
    return counts


def _allotted_goals(strokes_world, labels, leaves, cfg, scale):
    """The goals of a composition drawn part by part: each part its allotment (`allot`: by stroke
    length, at least the goals it needs to be seen), resampled along its own strokes, the whole
    at the scale the shared walk used or up to the arena limit. None where the allotment or the
    spacing between the parts' goals does not hold."""
    lengths = _part_lengths(strokes_world, labels, len(leaves))
    counts = allot(lengths, _floors(leaves, cfg.robots * lengths / lengths.sum()), cfg.robots)
    if counts is None:
        return None
    nominal = float(np.abs(np.concatenate(strokes_world)).max())
    limit = cfg.arena_limit / nominal if nominal > 0 else 1.0
    for s in sorted({max(1.0, scale), max(1.0, limit)}):
        parts = []
        try:
            for i, n in enumerate(counts):
                part = [st * s for st, label in zip(strokes_world, labels) if label == i]
                parts.append(resample_to_k(part, int(n), cfg.min_spacing, max_scale=1.0))
        except SynthesisError:
            continue
        goals = np.concatenate(parts)
        if min_pairwise_distance(goals) >= cfg.min_spacing and np.abs(goals).max() <= cfg.arena_limit + 1e-9:
            return goals
    return None


def _refuse_short_parts(prompt, goals, strokes_world, labels, leaves, k):
    """Raises ShapeDoesNotFit naming the part that gets fewer goals than it needs to be seen."""
    counts = _part_counts(goals, strokes_world, labels, len(leaves))
    lengths = _part_lengths(strokes_world, labels, len(leaves))
    short = [(i, min_goals(leaf)) for i, leaf in enumerate(leaves)
             if min_goals(leaf) is not None and counts[i] < min_goals(leaf)]
    if not short:
        return
    dots = sum(leaf.kind == "dot" for leaf in leaves)
    total = lengths.sum()
    # Goals go by stroke length: a part of share f of it needs K >= need / f (rounded to 1e-9 first:
    # n equal parts have f = 1 / n, whatever the last bits of their lengths).
    needed = max(int(np.ceil(round(need * total / lengths[i], 9))) if lengths[i] > 0 else k + 1
                 for i, need in short) + dots
    needed = max(needed, k + 1)   # where the shares would do, the goals fell unevenly: more it is
    # Drawn part by part (`allot`), fewer may do: the fewest whose allotment gives every part its floor.
    needed = next((n for n in range(k + 1, needed) if allot(lengths, _floors(leaves, n * lengths / total), n)
                   is not None), needed)
    i, need = short[0]
    kind = leaves[i].kind
    alike = sum(leaf == leaves[i] for leaf in leaves)
    each = f"its {alike} {kind}s get {', '.join(str(c) for c in sorted({int(counts[j]) for j, l in enumerate(leaves) if l == leaves[i]}))} each" \
        if alike > 1 else f"its {kind} gets {int(counts[i])}"
    article = "an" if kind[0] in "aeiou" else "a"
    raise ShapeDoesNotFit(f"{shorten(prompt)!r} for {k} robots: {each}, and {article} {kind} needs at least "
                          f"{need} robot{'s' if need != 1 else ''} to be seen — use at least {needed} robots, or "
                          f"{len(leaves)} for one robot per part", largest_k=None)


def _synthesize_llm(prompt, cfg, client):
    if cfg.llm_mode == "program":
        program = request_program(prompt, client, structured=cfg.structured, max_tokens=cfg.max_tokens)
        return program_result(prompt, program, cfg, cfg.backend)
    points = request_points(prompt, client, boxes=cfg.boxes or cfg.robots, structured=cfg.structured,
                            template_path=cfg.template, max_tokens=cfg.max_tokens)
    strokes_image = order_into_strokes(points)
    goals, _, scale = _goals_from_strokes(prompt, strokes_image, cfg)
    return SynthResult(prompt, cfg.backend, goals, points, strokes_image, scale)


def synthesize(prompt, cfg: Optional[SynthConfig] = None, client=None) -> np.ndarray:
    """One shape description -> goals [K, 2] in the world frame, pairwise >= spacing_radii * R."""
    return synthesize_detailed(prompt, cfg, client).goals


def synthesize_chain_detailed(prompt, cfg: Optional[SynthConfig] = None, client=None) -> List[SynthResult]:
    cfg = cfg or SynthConfig()
    _check_length(prompt, cfg)
    parts = split_chain(prompt)
    if cfg.backend != "builtin" and client is None:
        with llm_client(cfg) as own:   # one client (one connection pool) for the whole chain
            return [synthesize_detailed(part, cfg, own) for part in parts]
    return [synthesize_detailed(part, cfg, client) for part in parts]


def synthesize_chain(prompt, cfg: Optional[SynthConfig] = None, client=None) -> List[np.ndarray]:
    """'a circle, then a square, then the letter E' -> one goal array [K, 2] per shape, in order."""
    return [r.goals for r in synthesize_chain_detailed(prompt, cfg, client)]
