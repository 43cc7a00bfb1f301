"""Turns an LLM's reply into box centres and checks them: coordinates in prose, code fences,
trailing commas, floats, nested lists, {"x": .., "y": ..} objects and {"boxes": [...]} wrappers."""
import re

import numpy as np

from .errors import LLMReplyError
from .image_frame import IMAGE_SIZE
from .json_text import json_values

TOLERANCE_PX = 12.0     # a box centre a little outside the image is the LLM's rounding, not a bad reply
MIN_POINTS = 3

_FENCE = re.compile(r"```[a-zA-Z0-9_+-]*\s*\n?(.*?)```", re.DOTALL)
_NUM = r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?|[-+]?(?:nan|inf(?:inity)?)"
_PAIR = re.compile(r"[\[(]\s*(" + _NUM + r")\s*[,;]?\s*(" + _NUM + r")\s*[\])]", re.IGNORECASE)
_XY = re.compile(r"\bx\s*[=:]\s*(" + _NUM + r")\s*[,;]?\s*\"?y\"?\s*[=:]\s*(" + _NUM + r")", re.IGNORECASE)
_QUOTED_X = re.compile(r"\"x\"\s*:\s*(" + _NUM + r")\s*,\s*\"y\"\s*:\s*(" + _NUM + r")", re.IGNORECASE)


def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _pairs_from_json(value, out):
    """Collects [x, y] pairs from any nesting of lists and dicts."""
    if isinstance(value, dict):
        keys = {k.lower(): v for k, v in value.items() if isinstance(k, str)}
        if _is_number(keys.get("x")) and _is_number(keys.get("y")):
            out.append((float(keys["x"]), float(keys["y"])))
            return
        for v in value.values():
            _pairs_from_json(v, out)
    elif isinstance(value, list):
        if len(value) == 2 and all(_is_number(v) for v in value):
            out.append((float(value[0]), float(value[1])))
        elif len(value) >= 6 and len(value) % 2 == 0 and all(_is_number(v) for v in value):
            # A flat [x1, y1, x2, y2, ...] list.
            out.extend((float(value[i]), float(value[i + 1])) for i in range(0, len(value), 2))
        else:
            for v in value:
                _pairs_from_json(v, out)


def parse_coordinates(reply):
    """All (x, y) pairs in the reply, in order, as a float array [N, 2] (N may be 0)."""
    if not isinstance(reply, str):
        raise LLMReplyError(f"the reply is not text but {type(reply).__name__}")
    fenced = _FENCE.findall(reply)
    body = "\n".join(fenced) if fenced else reply
    json_pairs = []
    for value in json_values(body):
        _pairs_from_json(value, json_pairs)
        if json_pairs:
            break
    # Pairs picked out of prose: "[12, 34]", "(12, 34)", "x=12, y=34".
    found = []
    for pattern in (_PAIR, _QUOTED_X, _XY):
        for m in pattern.finditer(body):
            found.append((m.start(), float(m.group(1)), float(m.group(2))))
    found.sort()
    prose_pairs = [(x, y) for _, x, y in found]
    # JSON knows flat lists and objects; prose matching survives text around several lists.
    best = json_pairs if len(json_pairs) >= len(prose_pairs) else prose_pairs
    return np.array(best, dtype=float).reshape(-1, 2)


def validate_points(points, size=IMAGE_SIZE, tolerance=TOLERANCE_PX, min_points=MIN_POINTS):
    """Checks finite pairs inside the image (within tolerance) and at least min_points distinct
    ones; returns them clipped into the image. Raises LLMReplyError saying what is wrong."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    bad = ~np.isfinite(pts).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise LLMReplyError(f"box {i + 1} is not a pair of finite numbers: {pts[i].tolist()}")
    outside = ((pts < -tolerance) | (pts > size + tolerance)).any(axis=1)
    if outside.any():
        i = int(np.flatnonzero(outside)[0])
        raise LLMReplyError(f"box {i + 1} at ({pts[i, 0]:g}, {pts[i, 1]:g}) lies outside the "
                            f"{size}x{size} image ({int(outside.sum())} boxes do)")
    pts = np.clip(pts, 0.0, float(size))
    distinct = len(np.unique(np.round(pts, 6), axis=0))
    if distinct < min_points:
        raise LLMReplyError(f"the reply has {distinct} distinct box(es); at least {min_points} are needed")
    return pts


def parse_reply(reply):
    """parse_coordinates + validate_points: the box centres of a usable reply."""
    pts = parse_coordinates(reply)
    if len(pts) == 0:
        snippet = reply.strip().replace("\n", " ")[:120]
        raise LLMReplyError(f"the reply contains no [x, y] coordinates: {snippet!r}")
    return validate_points(pts)

