"""The shape language shared by the built-in phrasing parser and the LLM's program mode.

A shape is a tree of three node types:

    Primitive(kind, ...)        polygon (n sides), star (n points), circle, ellipse, rectangle, arc,
                                line, dot, text (a glyph or a word), and the drawn shapes heart,
                                drop, cross, arrow, spiral, zigzag, wave, crescent
    Transform(child, ...)       rotate (degrees counter-clockwise), scale (one factor or x and y),
                                at (place: an offset), mirror ("left-right" or "up-down")
    Group(op, parts, count)     row (side by side, left to right; count > 1: a row of n copies),
                                union (drawn over each other where they are placed), inside (the
                                first part inside the second), around (the first around the second)

`draw(node)` executes a tree into strokes (polylines) in the shape frame: x right, y up, a
primitive spans [-1, 1] in its larger direction. `to_image` maps them into the 512x512 image
(y down), where the synthesizer applies the spacing and resampling rules to the composed strokes
like to any built-in shape.

The same tree is a JSON program, {"target": "...", "shape": NODE, "size": 1.0} with NODE one of

    {"draw": "polygon", "sides": 4, "rotate": 45, "scale": 0.5, "at": [x, y], "mirror": "left-right"}
    {"row": [NODE, ...], "count": 3}   {"union": [NODE, ...]}   {"inside": NODE, "of": NODE}
    {"around": NODE, "of": NODE}

(the transform keys fit any node), checked by PROGRAM_SCHEMA (JSON schema) and PROGRAM_GRAMMAR
(llama.cpp GBNF) and read by `from_json`; `to_json` writes a tree back.
"""
import math
from dataclasses import dataclass, field
from typing import Tuple, Union

import numpy as np

from . import builtin_shapes as shapes

KINDS = ("polygon", "star", "circle", "ellipse", "rectangle", "arc", "line", "dot", "text",
         "heart", "drop", "cross", "arrow", "spiral", "zigzag", "wave", "crescent")
# The one parameter each kind takes besides its transform, its JSON key and its default.
PARAMETERS = {"polygon": ("sides", 4), "star": ("points", 5), "ellipse": ("aspect", 0.6),
              "rectangle": ("aspect", 0.6), "zigzag": ("points", 4), "wave": ("points", 2),
              "text": ("text", None), "arc": ("sweep", (0.0, 180.0)), "crescent": ("aspect", 0.5)}
GROUP_OPS = ("row", "union", "inside", "around")
MIRRORS = ("left-right", "up-down")
MAX_COUNT = 24            # sides, points, copies in a row
MAX_TEXT = 12             # characters of one text primitive
MAX_PARTS = 8             # parts of one group
ROW_GAP = 0.4             # between the parts of a row, in units of a part's half-size
INSIDE_SCALE = 0.5        # an inner part's size relative to the outer one
CURVE_SEGMENTS = 96


@dataclass(frozen=True)
class Primitive:
    kind: str
    value: Union[int, float, str, Tuple[float, float], None] = None
    """sides (polygon), points (star, zigzag: teeth, wave: periods), aspect (ellipse, rectangle,
    crescent: how thick it is), text (text), (start, end) degrees (arc); None: the default."""

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"unknown primitive {self.kind!r}; one of {', '.join(KINDS)}")
        if self.kind not in PARAMETERS:
            if self.value is not None:
                raise ValueError(f"a {self.kind} takes no parameter, got {self.value!r}")
            return
        key, default = PARAMETERS[self.kind]
        value = default if self.value is None else self.value
        if key in ("sides", "points"):
            low = 3 if self.kind in ("polygon", "star") else 1
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= MAX_COUNT:
                raise ValueError(f"a {self.kind} has {low} to {MAX_COUNT} {key}, got {value!r}")
        elif key == "aspect":
            if not (isinstance(value, (int, float)) and 0.05 <= float(value) <= 1.0):
                raise ValueError(f"a {self.kind}'s aspect is between 0.05 and 1, got {value!r}")
            value = float(value)
        elif key == "text":
            if not isinstance(value, str) or not value.strip() or len(value) > MAX_TEXT:
                raise ValueError(f"a text primitive holds 1 to {MAX_TEXT} characters, got {value!r}")
        elif key == "sweep":
            start, end = (float(v) for v in value)
            if not (math.isfinite(start) and math.isfinite(end)) or end == start:
                raise ValueError(f"an arc needs a start and a different end angle, got {value!r}")
            value = (start, end)
        object.__setattr__(self, "value", value)


@dataclass(frozen=True)
class Transform:
    child: "Node"
    rotate: float = 0.0                      # degrees counter-clockwise
    scale: Tuple[float, float] = (1.0, 1.0)  # x, y factors
    at: Tuple[float, float] = (0.0, 0.0)     # offset, shape-frame units
    mirror: str = ""                         # "", "left-right" (x -> -x) or "up-down" (y -> -y)

    def __post_init__(self):
        if self.mirror not in ("",) + MIRRORS:
            raise ValueError(f"mirror is one of {', '.join(MIRRORS)}, got {self.mirror!r}")
        sx, sy = self.scale
        if not (sx > 0 and sy > 0 and math.isfinite(sx) and math.isfinite(sy)):
            raise ValueError(f"scale must be > 0, got {self.scale!r}")
        if not all(math.isfinite(v) for v in (self.rotate, *self.at)):
            raise ValueError("rotate and at must be finite numbers")


@dataclass(frozen=True)
class Group:
    op: str
    parts: Tuple["Node", ...]
    count: int = 1     # row: copies of the parts, side by side

    def __post_init__(self):
        if self.op not in GROUP_OPS:
            raise ValueError(f"unknown composition {self.op!r}; one of {', '.join(GROUP_OPS)}")
        need = 2 if self.op in ("inside", "around") else 1
        if not need <= len(self.parts) <= (2 if need == 2 else MAX_PARTS):
            raise ValueError(f"{self.op} takes {'two parts' if need == 2 else f'1 to {MAX_PARTS} parts'}, "
                             f"got {len(self.parts)}")
        if not (isinstance(self.count, int) and 1 <= self.count <= MAX_COUNT):
            raise ValueError(f"count is 1 to {MAX_COUNT}, got {self.count!r}")
        if self.count > 1 and self.op != "row":
            raise ValueError("only a row has a count")


Node = Union[Primitive, Transform, Group]


@dataclass(frozen=True)
class Program:
    """One shape: the tree, its size (a fraction of the nominal placement, "a small circle": 0.6)
    and what it is meant to be (the LLM's own words, or the prompt)."""
    shape: Node
    size: float = 1.0
    target: str = field(default="", compare=False)


def transformed(node, rotate=0.0, scale=1.0, at=(0.0, 0.0), mirror=""):
    """node with a transform, or node itself when the transform does nothing."""
    sc = (float(scale), float(scale)) if isinstance(scale, (int, float)) else tuple(float(v) for v in scale)
    if not rotate and sc == (1.0, 1.0) and tuple(at) == (0.0, 0.0) and not mirror:
        return node
    return Transform(node, float(rotate), sc, (float(at[0]), float(at[1])), mirror)


def texts(node):
    """Every text primitive's text in the tree, in drawing order."""
    if isinstance(node, Primitive):
        return [node.value] if node.kind == "text" else []
    if isinstance(node, Transform):
        return texts(node.child)
    return [t for p in node.parts for t in texts(p)] * node.count


def primitives(node):
    """Every primitive kind in the tree."""
    if isinstance(node, Primitive):
        return [node.kind]
    if isinstance(node, Transform):
        return primitives(node.child)
    return [k for p in node.parts for k in primitives(p)]


# ---------------------------------------------------------------- execution

def _from_image(strokes):
    """Built-in strokes (512 image, y down, radius NOMINAL_RADIUS) -> shape frame (y up, radius 1)."""
    r, c = shapes.NOMINAL_RADIUS, shapes.IMAGE_CENTRE
    return [np.column_stack(((s[:, 0] - c) / r, (c - s[:, 1]) / r)) for s in strokes]


def _ellipse(rx, ry, start=0.0, end=360.0):
    n = max(4, int(math.ceil(CURVE_SEGMENTS * abs(end - start) / 360.0)))
    t = np.radians(start + (end - start) * np.arange(n + 1) / n)
    pts = np.column_stack((rx * np.cos(t), ry * np.sin(t)))
    if abs(end - start) >= 360.0:
        pts[-1] = pts[0]
    return pts


def _zigzag(teeth):
    x = np.linspace(-1.0, 1.0, 2 * teeth + 1)
    y = np.where(np.arange(len(x)) % 2 == 0, -0.5, 0.5)
    return [np.column_stack((x, y))]


def _wave(periods):
    t = np.linspace(0.0, 1.0, 48 * periods + 1)
    return [np.column_stack((2.0 * t - 1.0, 0.4 * np.sin(2.0 * math.pi * periods * t)))]


def _crescent(thickness):
    # The outer half-circle and an inner, flatter arc back through the horns (a closed outline
    # with two sharp tips, which the resampling keeps as anchors).
    outer = _ellipse(1.0, 1.0, 90.0, 270.0)
    inner = _ellipse(1.0 - thickness, 1.0, 270.0, 90.0)
    return [np.vstack([outer, inner[1:]])]


def _primitive(p):
    kind, v = p.kind, p.value
    if kind == "polygon":
        angles = math.pi / 2 + 2.0 * math.pi * np.arange(v + 1) / v
        return [np.column_stack((np.cos(angles), np.sin(angles)))]
    if kind == "star":
        return _from_image(shapes.shape_strokes("star" if v == 5 else f"star:{v}"))
    if kind == "circle":
        return [_ellipse(1.0, 1.0)]
    if kind == "ellipse":
        return [_ellipse(1.0, v)]
    if kind == "rectangle":
        return [np.array([[-1, v], [1, v], [1, -v], [-1, -v], [-1, v]], dtype=float)]
    if kind == "arc":
        return [_ellipse(1.0, 1.0, *v)]
    if kind == "line":
        return [np.array([[-1.0, 0.0], [1.0, 0.0]])]
    if kind == "dot":
        return [np.zeros((1, 2))]
    if kind == "text":
        return _from_image(shapes.text_strokes(v))
    if kind == "zigzag":
        return _zigzag(v)
    if kind == "wave":
        return _wave(v)
    if kind == "crescent":
        return _crescent(v)
    return _from_image(shapes.shape_strokes(kind))


def _apply(strokes, t):
    out = []
    a = math.radians(t.rotate)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    flip = {"": (1.0, 1.0), "left-right": (-1.0, 1.0), "up-down": (1.0, -1.0)}[t.mirror]
    for s in strokes:
        s = s * np.array(flip) * np.array(t.scale)
        out.append(s @ rot.T + np.array(t.at))
    return out


def bounds(strokes):
    pts = np.concatenate(strokes)
    return pts.min(axis=0), pts.max(axis=0)


def normalized(strokes, half=1.0):
    """The strokes centred on the origin, their larger half-extent `half` (a dot stays a dot)."""
    lo, hi = bounds(strokes)
    centre, extent = (lo + hi) / 2.0, float((hi - lo).max()) / 2.0
    scale = half / extent if extent > 0 else 1.0
    return [(s - centre) * scale for s in strokes]


def _row(parts):
    parts = [normalized(p) for p in parts]
    out, x = [], 0.0
    for p in parts:
        lo, hi = bounds(p)
        out.extend(s + np.array([x - lo[0], 0.0]) for s in p)
        x += float(hi[0] - lo[0]) + ROW_GAP
    return normalized(out, half=float(np.abs(np.concatenate(out)).max()) or 1.0)


def draw(node):
    """Executes a shape tree: its strokes in the shape frame (x right, y up)."""
    if isinstance(node, Primitive):
        return _primitive(node)
    if isinstance(node, Transform):
        return _apply(draw(node.child), node)
    parts = [draw(p) for p in node.parts]
    if node.op == "row":
        return _row(parts * node.count)
    if node.op == "union":
        return [s for p in parts for s in p]
    inner, outer = (parts[0], parts[1]) if node.op == "inside" else (parts[1], parts[0])
    return normalized(outer) + normalized(inner, INSIDE_SCALE)


def to_image(strokes):
    """Shape-frame strokes -> the 512x512 image (y down), fitted like a built-in shape."""
    fitted = normalized(strokes, shapes.NOMINAL_RADIUS)
    return [np.column_stack((shapes.IMAGE_CENTRE + s[:, 0], shapes.IMAGE_CENTRE - s[:, 1])) for s in fitted]


def image_strokes(program):
    """A Program (or a bare node) -> its strokes in the image, ready for the synthesizer."""
    node = program.shape if isinstance(program, Program) else program
    return to_image(draw(node))


# ---------------------------------------------------------------- JSON

_TRANSFORM_KEYS = ("rotate", "scale", "at", "mirror")


def from_json(data):
    """A JSON program ({"shape": NODE, ...}) or a bare NODE -> Program. Raises ValueError naming
    the first problem (call validate first for the schema's own messages)."""
    if not isinstance(data, dict):
        raise ValueError(f"a program is a JSON object, got {type(data).__name__}")
    if "shape" in data:
        size = data.get("size", 1.0)
        if not (isinstance(size, (int, float)) and 0 < size <= 1):
            raise ValueError(f"size is a fraction in (0, 1], got {size!r}")
        return Program(node_from_json(data["shape"]), float(size), str(data.get("target", "")))
    return Program(node_from_json(data))


def node_from_json(data):
    if not isinstance(data, dict):
        raise ValueError(f"a shape node is a JSON object, got {data!r}")
    if "draw" in data:
        kind = data["draw"]
        key = PARAMETERS.get(kind, (None,))[0]
        extra = set(data) - {"draw", key, *_TRANSFORM_KEYS}
        if key == "sweep":
            extra -= {"start", "end"}
            value = (data["start"], data["end"]) if "start" in data and "end" in data else None
        else:
            value = data.get(key) if key else None
        if extra:
            raise ValueError(f"a {kind} takes no {', '.join(sorted(extra))}")
        node = Primitive(kind, value)
    else:
        op = next((o for o in GROUP_OPS if o in data), None)
        if op is None:
            raise ValueError(f"a shape node has 'draw' or one of {', '.join(GROUP_OPS)}: {data!r}")
        if op in ("inside", "around"):
            parts = (node_from_json(data[op]), node_from_json(data.get("of")))
        else:
            if not isinstance(data[op], list):
                raise ValueError(f"{op} is a list of shapes, got {data[op]!r}")
            parts = tuple(node_from_json(p) for p in data[op])
        node = Group(op, parts, data.get("count", 1))
    scale = data.get("scale", 1.0)
    return transformed(node, data.get("rotate", 0.0), scale, tuple(data.get("at", (0.0, 0.0))),
                       data.get("mirror", ""))


def node_to_json(node):
    if isinstance(node, Transform):
        out = node_to_json(node.child)
        if node.rotate:
            out["rotate"] = node.rotate
        if node.scale != (1.0, 1.0):
            out["scale"] = node.scale[0] if node.scale[0] == node.scale[1] else list(node.scale)
        if node.at != (0.0, 0.0):
            out["at"] = list(node.at)
        if node.mirror:
            out["mirror"] = node.mirror
        return out
    if isinstance(node, Primitive):
        out = {"draw": node.kind}
        if node.kind in PARAMETERS:
            key = PARAMETERS[node.kind][0]
            if key == "sweep":
                out["start"], out["end"] = node.value
            else:
                out[key] = node.value
        return out
    if node.op in ("inside", "around"):
        return {node.op: node_to_json(node.parts[0]), "of": node_to_json(node.parts[1])}
    out = {node.op: [node_to_json(p) for p in node.parts]}
    if node.count > 1:
        out["count"] = node.count
    return out


def to_json(program):
    out = {"target": program.target, "shape": node_to_json(program.shape)}
    if program.size != 1.0:
        out["size"] = program.size
    return out


# ---------------------------------------------------------------- schema and grammar

_NUMBER = {"type": "number"}
_TRANSFORM_PROPS = {
    "rotate": {"type": "number", "minimum": -360, "maximum": 360},
    "scale": {"anyOf": [{"type": "number", "exclusiveMinimum": 0, "maximum": 4},
                        {"type": "array", "items": {"type": "number", "exclusiveMinimum": 0, "maximum": 4},
                         "minItems": 2, "maxItems": 2}]},
    "at": {"type": "array", "items": {"type": "number", "minimum": -4, "maximum": 4}, "minItems": 2, "maxItems": 2},
    "mirror": {"enum": list(MIRRORS)},
}
_NODE = {"$ref": "#/$defs/node"}


def _node_schema(props, required):
    return {"type": "object", "properties": {**props, **_TRANSFORM_PROPS}, "required": required,
            "additionalProperties": False}


_COUNT = {"type": "integer", "minimum": 1, "maximum": MAX_COUNT}
PROGRAM_SCHEMA = {
    "type": "object",
    "properties": {"target": {"type": "string", "maxLength": 80}, "shape": _NODE,
                   "size": {"type": "number", "exclusiveMinimum": 0, "maximum": 1}},
    "required": ["shape"],
    "additionalProperties": False,
    "$defs": {"node": {"anyOf": [
        _node_schema({"draw": {"enum": list(KINDS)}, "sides": _COUNT, "points": _COUNT,
                      "aspect": {"type": "number", "minimum": 0.05, "maximum": 1},
                      "text": {"type": "string", "minLength": 1, "maxLength": MAX_TEXT},
                      "start": _NUMBER, "end": _NUMBER}, ["draw"]),
        _node_schema({"row": {"type": "array", "items": _NODE, "minItems": 1, "maxItems": MAX_PARTS},
                      "count": _COUNT}, ["row"]),
        _node_schema({"union": {"type": "array", "items": _NODE, "minItems": 1, "maxItems": MAX_PARTS}},
                     ["union"]),
        _node_schema({"inside": _NODE, "of": _NODE}, ["inside", "of"]),
        _node_schema({"around": _NODE, "of": _NODE}, ["around", "of"]),
    ]}},
}

_PLAIN = " | ".join(f'"\\"{k}\\""' for k in KINDS if k not in PARAMETERS)
# Compact JSON in one key order (small models pad free-whitespace JSON); integers and one-decimal
# numbers only, angles within a turn, places and scales within the frame.
PROGRAM_GRAMMAR = rf'''root ::= "{{\"target\": \"" [^"\\\n]{{1,60}} "\", \"shape\": " node "}}"
node ::= prim | row | union | inside | around
prim ::= "{{\"draw\": " kind xf "}}"
kind ::= {_PLAIN} | "\"polygon\", \"sides\": " corners | "\"star\", \"points\": " corners | "\"zigzag\", \"points\": " count | "\"wave\", \"points\": " count | "\"ellipse\", \"aspect\": " frac | "\"rectangle\", \"aspect\": " frac | "\"crescent\", \"aspect\": " frac | "\"arc\", \"start\": " angle ", \"end\": " angle | "\"text\", \"text\": \"" [A-Za-z0-9]{{1,{MAX_TEXT}}} "\""
row ::= "{{\"row\": [" node (", " node){{0,{MAX_PARTS - 1}}} "]" (", \"count\": " count)? xf "}}"
union ::= "{{\"union\": [" node (", " node){{1,{MAX_PARTS - 1}}} "]" xf "}}"
inside ::= "{{\"inside\": " node ", \"of\": " node xf "}}"
around ::= "{{\"around\": " node ", \"of\": " node xf "}}"
xf ::= (", \"rotate\": " angle)? (", \"scale\": " (scale | "[" scale ", " scale "]"))? (", \"at\": [" pos ", " pos "]")? (", \"mirror\": " ("\"left-right\"" | "\"up-down\""))?
count ::= [1-9] | "1" [0-9] | "2" [0-4]
corners ::= [3-9] | "1" [0-9] | "2" [0-4]
frac ::= "0." [1-9] | "1"
scale ::= "0." [1-9] | [1-3] ("." [0-9])?
pos ::= "-"? [0-3] ("." [0-9])?
angle ::= "-"? ([0-9] | [1-9] [0-9] | [1-3] [0-9] [0-9])
'''
