"""The shape language shared by the built-in phrasing parser and the LLM's program mode.

A shape is a tree of four node types:

    Primitive(kind, ...)        polygon (n sides), star (n points), circle, ellipse, rectangle, arc,
                                line, dot, text (a glyph or a word), and the drawn shapes heart,
                                drop, cross, arrow, spiral, zigzag, wave, crescent
    Transform(child, ...)       rotate (degrees counter-clockwise), scale (one factor or x and y),
                                at (place: an offset), mirror ("left-right" or "up-down")
    Group(op, parts, ...)       row (side by side, left to right), column (top to bottom), grid
                                (rows x columns, filled row by row from the top left), ring (evenly
                                spaced on a circle, from the top, clockwise), union (drawn over each
                                other where they are placed), inside (the first part inside the
                                second), around (the first around the second). A row, column, grid
                                or ring of count > 1 repeats its parts that many times; each of its
                                parts keeps its own size (its scale: "a small circle above a big
                                square"), and gap is the space between neighbours (0: they touch).
    Named(name, shape)          an everyday object of the object library (objects.py): its
                                definition, itself a tree of the language

`draw(node)` executes a tree into strokes (polylines) in the shape frame: x right, y up, a
primitive spans [-1, 1] in its larger direction; `draw_parts` also says which primitive (leaf)
drew each stroke, for the goals to be counted per part; builtin_shapes.draw_primitive draws each
primitive. `to_image` maps them into the image frame (image_frame.py, y down), where the
synthesizer applies the spacing and resampling rules to the composed strokes like to any built-in
shape (the goals spread along all strokes, so each part gets goals by its stroke length).

The same tree is a JSON program, {"target": "...", "shape": NODE, "size": 1.0} with NODE one of

    {"draw": "polygon", "sides": 4, "rotate": 45, "scale": 0.5, "at": [x, y], "mirror": "left-right"}
    {"row": [NODE, ...], "count": 3, "gap": 0.4}   {"column": [NODE, ...], "count": 2, "gap": 0}
    {"grid": [NODE, ...], "rows": 2, "columns": 3}  {"ring": [NODE, ...], "count": 6, "turn": true}
    {"union": [NODE, ...]}   {"inside": NODE, "of": NODE}   {"around": NODE, "of": NODE}
    {"object": "house"}

(the transform keys fit any node), checked by PROGRAM_SCHEMA (JSON schema) and PROGRAM_GRAMMAR
(llama.cpp GBNF), both generated from the tables below, and read by `from_json`; `to_json` writes
a tree back.
"""
import functools
import math
from dataclasses import dataclass, field
from typing import Optional, Tuple, Union

import numpy as np

from .objects import files as object_files, library_of, names as object_names
from .builtin_shapes import PRIMITIVE_KINDS, draw_primitive
from .image_frame import IMAGE_CENTRE, NOMINAL_RADIUS, bounds, normalized

KINDS = PRIMITIVE_KINDS     # polygon, star, circle, ellipse, rectangle, arc, line, dot, text, heart, drop,
                           # cross, arrow, spiral, zigzag, wave, crescent: what builtin_shapes draws
# The one parameter each kind takes besides its transform, its JSON key and its default.
PARAMETERS = {"polygon": ("sides", 4), "star": ("points", 5), "ellipse": ("aspect", 0.6),
              "rectangle": ("aspect", 0.6), "zigzag": ("points", 4), "wave": ("points", 2),
              "text": ("text", None), "arc": ("sweep", (0.0, 180.0)), "crescent": ("aspect", 0.5)}
GROUP_OPS = ("row", "column", "grid", "ring", "union", "inside", "around")
ARRANGEMENTS = ("row", "column", "grid", "ring")   # the ops that take a count and a gap
MIRRORS = ("left-right", "up-down")
MAX_COUNT = 24            # sides, points
MAX_COPIES = 60           # copies in an arrangement ("thirty dots in a ring")
MAX_TEXT = 12             # characters of one text primitive
MAX_PARTS = 8             # parts of one group
MAX_GAP = 4.0
ROW_GAP = 0.6             # between the parts of an arrangement, in units of a part's half-size
GAP_SPACINGS = 1.2        # the default gap: at least this many goal spacings (draw_parts)
INSIDE_SCALE = 0.5        # an inner part's size relative to the outer one
MARKS_AROUND_SCALE = 0.75  # ... where the outer one is dots ("eight dots around a heart")
# The fewest goals a part needs to read as itself (a star its tips and the notches between them);
# a composition whose parts get fewer at K is refused, naming the numbers.
MIN_GOALS = {"dot": 1, "line": 2, "arc": 3, "wave": 4, "spiral": 5, "rectangle": 4, "heart": 4, "cross": 4}
MIN_GOALS_DEFAULT = 3     # the fewest that enclose anything (a circle, a drop, a crescent)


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
    count: int = 1                 # arrangements: how many times the parts are repeated
    gap: Optional[float] = None    # arrangements: space between neighbours (None: ROW_GAP)
    rows: int = 0                  # grid: its rows and columns (0: as square as count allows)
    columns: int = 0
    turn: bool = False             # ring: each copy turned to face outwards (a sun's rays)

    def __post_init__(self):
        if self.op not in GROUP_OPS:
            raise ValueError(f"unknown composition {self.op!r}; one of {', '.join(GROUP_OPS)}")
        need = 2 if self.op in ("inside", "around") else 1
        if not need <= len(self.parts) <= (2 if need == 2 else MAX_PARTS):
            raise ValueError(f"{self.op} takes {'two parts' if need == 2 else f'1 to {MAX_PARTS} parts'}, "
                             f"got {len(self.parts)}")
        for name in ("count", "rows", "columns"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not (0 if name != "count" else 1) <= v <= MAX_COPIES:
                raise ValueError(f"{name} is {'1' if name == 'count' else '0'} to {MAX_COPIES}, got {v!r}")
        arranged = self.op in ARRANGEMENTS
        if not arranged and (self.count > 1 or self.gap is not None):
            raise ValueError(f"only a {', '.join(ARRANGEMENTS[:-1])} or {ARRANGEMENTS[-1]} has a count or a gap")
        if self.gap is not None and not (isinstance(self.gap, (int, float)) and 0 <= self.gap <= MAX_GAP):
            raise ValueError(f"gap is 0 to {MAX_GAP}, got {self.gap!r}")
        if (self.rows or self.columns) and self.op != "grid":
            raise ValueError("only a grid has rows and columns")
        if self.turn and self.op != "ring":
            raise ValueError("only a ring turns its copies")
        if self.op == "grid" and self.rows and self.columns and self.copies > self.rows * self.columns:
            raise ValueError(f"{self.copies} parts do not fit a grid of {self.rows} x {self.columns}")

    @property
    def copies(self):
        """The parts an arrangement places: its parts repeated count times (a grid of rows x
        columns and no count: one per cell)."""
        if self.op == "grid" and self.count == 1 and self.rows and self.columns:
            return self.rows * self.columns
        return len(self.parts) * self.count

    def grid_shape(self):
        """(rows, columns) of a grid: as given, or as square as its copies allow."""
        n = self.copies
        if self.rows and self.columns:
            return self.rows, self.columns
        if self.rows:
            return self.rows, -(-n // self.rows)
        if self.columns:
            return -(-n // self.columns), self.columns
        cols = int(math.ceil(math.sqrt(n)))
        return -(-n // cols), cols


@dataclass(frozen=True)
class Named:
    """An everyday object: its name and its definition (a tree of the language)."""
    name: str
    shape: "Node"


Node = Union[Primitive, Transform, Group, Named]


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
    if isinstance(node, (Transform, Named)):
        return texts(_child(node))
    return [t for p in copies(node) for t in texts(p)]


def primitives(node):
    """Every primitive kind in the tree."""
    if isinstance(node, Primitive):
        return [node.kind]
    if isinstance(node, (Transform, Named)):
        return primitives(_child(node))
    return [k for p in node.parts for k in primitives(p)]


def _child(node):
    return node.child if isinstance(node, Transform) else node.shape


def copies(group):
    """The parts a group draws, in order: an arrangement's parts repeated for every copy."""
    if group.op not in ARRANGEMENTS:
        return list(group.parts)
    return [group.parts[i % len(group.parts)] for i in range(group.copies)]


# ---------------------------------------------------------------- execution

def _apply(strokes, t):
    out = []
    a = math.radians(t.rotate)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    flip = {"": (1.0, 1.0), "left-right": (-1.0, 1.0), "up-down": (1.0, -1.0)}[t.mirror]
    for s in strokes:
        s = s * np.array(flip) * np.array(t.scale)
        out.append(s @ rot.T + np.array(t.at))
    return out


def part_size(node):
    """A part's size relative to its neighbours in an arrangement: its own scale (a "small"
    circle: 0.6), the larger factor where x and y differ (a diamond keeps full height)."""
    return max(node.scale) if isinstance(node, Transform) else 1.0


class _Drawing:
    """Strokes with the leaf (primitive occurrence) that drew each one."""

    def __init__(self, strokes, labels):
        self.strokes, self.labels = strokes, labels

    def mapped(self, strokes):
        return _Drawing(strokes, self.labels)

    @staticmethod
    def joined(drawings):
        return _Drawing([s for d in drawings for s in d.strokes], [l for d in drawings for l in d.labels])


def _placed(drawing, half, offset):
    """The drawing normalized to `half` and moved to `offset` (its centre)."""
    strokes = normalized(drawing.strokes, half)
    return drawing.mapped([s + np.asarray(offset, dtype=float) for s in strokes])


def _line_up(parts, sizes, axis, gap):
    """Parts side by side along axis 0 (x, left to right) or 1 (y, top to bottom), each fitted to
    its size, centred across, gap apart."""
    out, pos = [], 0.0
    for d, h in zip(parts, sizes):
        fitted = normalized(d.strokes, h)
        lo, hi = bounds(fitted)
        shift = np.zeros(2)
        shift[axis] = (pos - lo[0]) if axis == 0 else (-pos - hi[1])
        out.append(d.mapped([s + shift for s in fitted]))
        pos += float(hi[axis] - lo[axis]) + gap
    return _Drawing.joined(out)


def _rotated(strokes, radians):
    rot = np.array([[math.cos(radians), -math.sin(radians)], [math.sin(radians), math.cos(radians)]])
    return [s @ rot.T for s in strokes]


def _grid(parts, sizes, group, gap):
    rows, cols = group.grid_shape()
    cell = 2.0 * max(sizes) + gap
    out = []
    for i, (d, h) in enumerate(zip(parts, sizes)):
        r, c = divmod(i, cols)
        in_row = min(cols, len(parts) - r * cols)       # a short last row is centred
        x = (c - (in_row - 1) / 2.0) * cell
        y = ((rows - 1) / 2.0 - r) * cell
        out.append(_placed(d, h, (x, y)))
    return _Drawing.joined(out)


def _ring(parts, sizes, group, gap):
    n = len(parts)
    # Neighbours 2 r sin(pi / n) apart leave gap between parts of the larger size.
    radius = (2.0 * max(sizes) + gap) / (2.0 * math.sin(math.pi / n)) if n > 1 else 0.0
    out = []
    for i, (d, h) in enumerate(zip(parts, sizes)):
        angle = math.pi / 2.0 - 2.0 * math.pi * i / n
        fitted = _placed(d, h, (0.0, 0.0))
        if group.turn:
            fitted = fitted.mapped(_rotated(fitted.strokes, angle - math.pi / 2.0))
        out.append(fitted.mapped([s + radius * np.array([math.cos(angle), math.sin(angle)])
                                  for s in fitted.strokes]))
    return _Drawing.joined(out)


def _draw(node, leaves, gap=ROW_GAP):
    """node -> _Drawing; appends every primitive occurrence it draws to leaves; gap: an
    arrangement's gap where its own is not set."""
    if isinstance(node, Primitive):
        strokes = draw_primitive(node.kind, node.value)
        leaves.append(node)
        return _Drawing(strokes, [len(leaves) - 1] * len(strokes))
    if isinstance(node, Named):
        return _draw(node.shape, leaves, gap)
    if isinstance(node, Transform):
        d = _draw(node.child, leaves, gap)
        return d.mapped(_apply(d.strokes, node))
    parts = [_draw(p, leaves, gap) for p in copies(node)]
    if node.op in ARRANGEMENTS:
        sizes = [part_size(p) for p in copies(node)]
        gap = gap if node.gap is None else float(node.gap)
        if node.op == "row":
            drawn = _line_up(parts, sizes, 0, gap)
        elif node.op == "column":
            drawn = _line_up(parts, sizes, 1, gap)
        elif node.op == "grid":
            drawn = _grid(parts, sizes, node, gap)
        else:
            drawn = _ring(parts, sizes, node, gap)
        lo, hi = bounds(drawn.strokes)
        return drawn.mapped([s - (lo + hi) / 2.0 for s in drawn.strokes])
    if node.op == "union":
        return _Drawing.joined(parts)
    inner, outer = (parts[0], parts[1]) if node.op == "inside" else (parts[1], parts[0])
    outer_node = node.parts[1] if node.op == "inside" else node.parts[0]
    # Marks have no size to keep clear of: the shape they go around fills more of their ring.
    marks = set(primitives(outer_node)) == {"dot"}
    return _Drawing.joined([_placed(outer, 1.0, (0.0, 0.0)),
                            _placed(inner, MARKS_AROUND_SCALE if marks else INSIDE_SCALE, (0.0, 0.0))])


def draw_parts(node, goals=None):
    """(strokes, labels, leaves): the strokes in the shape frame, the index into leaves of the
    primitive occurrence that drew each stroke, and those primitives in drawing order.

    goals: how many goals will be spread along the strokes. The parts of an arrangement whose gap
    is not set are then kept at least about one goal spacing (stroke length / goals) apart, so the
    goals of neighbours do not crowd each other out where they meet (four squares in a grid at
    K = 20 need wider gaps than at K = 100)."""
    node = node.shape if isinstance(node, Program) else node
    leaves = []
    d = _draw(node, leaves)
    if goals:
        length = sum(float(np.linalg.norm(np.diff(s, axis=0), axis=1).sum()) for s in d.strokes)
        wanted = GAP_SPACINGS * length / goals
        if wanted > ROW_GAP:
            leaves = []
            d = _draw(node, leaves, min(wanted, MAX_GAP))
    return d.strokes, d.labels, leaves


def draw(node):
    """Executes a shape tree: its strokes in the shape frame (x right, y up)."""
    return draw_parts(node)[0]


def min_goals(primitive):
    """The fewest goals the primitive needs to read as itself (None: a text, judged on its own)."""
    if primitive.kind == "text":
        return None
    if primitive.kind == "polygon":
        return primitive.value
    if primitive.kind == "star":
        return primitive.value + 3     # its tips and most notches
    if primitive.kind == "zigzag":
        return primitive.value + 1
    return MIN_GOALS.get(primitive.kind, MIN_GOALS_DEFAULT)


def to_image(strokes):
    """Shape-frame strokes -> the image frame (image_frame: y down), fitted like a built-in shape."""
    fitted = normalized(strokes, NOMINAL_RADIUS)
    return [np.column_stack((IMAGE_CENTRE + s[:, 0], IMAGE_CENTRE - s[:, 1])) for s in fitted]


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


@functools.lru_cache(maxsize=256)
def _named(name, files, within=()):
    entries = library_of(files)
    if name not in entries:
        raise ValueError(f"unknown object {name!r}; the library has {', '.join(entries)}")
    if name in within:
        raise ValueError(f"object {name!r} is defined by itself ({' -> '.join(within + (name,))})")
    _reading.append(within + (name,))
    try:
        return Named(name, node_from_json(entries[name]["shape"]))
    except ValueError as exc:
        raise ValueError(f"object {name!r}: {exc}") from None
    finally:
        _reading.pop()


_reading = []   # the objects being read, to find one that uses itself


def named(name):
    """The object `name` of the object library (objects.py) as a Named node, its definition read
    as a tree. Raises ValueError for an unknown name or an object defined by itself."""
    if not isinstance(name, str):
        raise ValueError(f"an object is named by a string, got {name!r}")
    return _named(name, object_files(), _reading[-1] if _reading else ())


_GROUP_KEYS = {"row": ("count", "gap"), "column": ("count", "gap"), "ring": ("count", "gap", "turn"),
               "grid": ("count", "gap", "rows", "columns"), "union": (), "inside": ("of",), "around": ("of",)}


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
    elif "object" in data:
        extra = set(data) - {"object", *_TRANSFORM_KEYS}
        if extra:
            raise ValueError(f"an object takes no {', '.join(sorted(extra))}")
        node = named(data["object"])
    else:
        op = next((o for o in GROUP_OPS if o in data), None)
        if op is None:
            raise ValueError(f"a shape node has 'draw', 'object' or one of {', '.join(GROUP_OPS)}: {data!r}")
        extra = set(data) - {op, *_GROUP_KEYS[op], *_TRANSFORM_KEYS}
        if extra:
            raise ValueError(f"a {op} takes no {', '.join(sorted(extra))}")
        if op in ("inside", "around"):
            parts = (node_from_json(data[op]), node_from_json(data.get("of")))
        else:
            if not isinstance(data[op], list):
                raise ValueError(f"{op} is a list of shapes, got {data[op]!r}")
            parts = tuple(node_from_json(p) for p in data[op])
        gap = data.get("gap")
        node = Group(op, parts, data.get("count", 1), None if gap is None else gap,
                     data.get("rows", 0), data.get("columns", 0), data.get("turn", False))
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
    if isinstance(node, Named):
        return {"object": node.name}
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
    for key, default in (("count", 1), ("gap", None), ("rows", 0), ("columns", 0), ("turn", False)):
        if getattr(node, key) != default:
            out[key] = getattr(node, key)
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
_COPIES = {"type": "integer", "minimum": 1, "maximum": MAX_COPIES}
_PARTS = {"type": "array", "items": _NODE, "minItems": 1, "maxItems": MAX_PARTS}
# Each group op's keys besides its parts (the same table node_from_json reads).
_GROUP_PROPS = {"count": _COPIES, "gap": {"type": "number", "minimum": 0, "maximum": MAX_GAP},
                "rows": _COPIES, "columns": _COPIES, "turn": {"type": "boolean"}, "of": _NODE}


def _schema():
    choices = [
        _node_schema({"draw": {"enum": list(KINDS)}, "sides": _COUNT, "points": _COUNT,
                      "aspect": {"type": "number", "minimum": 0.05, "maximum": 1},
                      "text": {"type": "string", "minLength": 1, "maxLength": MAX_TEXT},
                      "start": _NUMBER, "end": _NUMBER}, ["draw"]),
        _node_schema({"object": {"enum": list(object_names())}}, ["object"]),
    ]
    for op in GROUP_OPS:
        keys = _GROUP_KEYS[op]
        choices.append(_node_schema({op: _NODE if "of" in keys else _PARTS,
                                     **{k: _GROUP_PROPS[k] for k in keys}}, [op] + (["of"] if "of" in keys else [])))
    return {"type": "object",
            "properties": {"target": {"type": "string", "maxLength": 80}, "shape": _NODE,
                           "size": {"type": "number", "exclusiveMinimum": 0, "maximum": 1}},
            "required": ["shape"], "additionalProperties": False,
            "$defs": {"node": {"anyOf": choices}}}


def _quoted(word):
    return '"\\"' + word + '\\""'


def _grammar():
    """The GBNF of the language: compact JSON in one key order (small models pad free-whitespace
    JSON); integers and one-decimal numbers only, angles within a turn, places and scales within
    the frame; every primitive, group op and object name of the tables above."""
    plain = " | ".join(_quoted(k) for k in KINDS if k not in PARAMETERS)
    objects = " | ".join(_quoted(n) for n in object_names())
    lists = [op for op in GROUP_OPS if "of" not in _GROUP_KEYS[op]]
    rules = [
        rf'root ::= "{{\"target\": \"" [^"\\\n]{{1,60}} "\", \"shape\": " node "}}"',
        "node ::= prim | object | " + " | ".join(GROUP_OPS),
        rf'prim ::= "{{\"draw\": " kind xf "}}"',
        rf'object ::= "{{\"object\": " ({objects}) xf "}}"',
        rf'kind ::= {plain} | "\"polygon\", \"sides\": " corners | "\"star\", \"points\": " corners | '
        rf'"\"zigzag\", \"points\": " count | "\"wave\", \"points\": " count | '
        rf'"\"ellipse\", \"aspect\": " frac | "\"rectangle\", \"aspect\": " frac | '
        rf'"\"crescent\", \"aspect\": " frac | "\"arc\", \"start\": " angle ", \"end\": " angle | '
        rf'"\"text\", \"text\": \"" [A-Za-z0-9]{{1,{MAX_TEXT}}} "\""',
    ]
    optional = {"count": rf'(", \"count\": " copies)?', "gap": rf'(", \"gap\": " gap)?',
                "rows": rf'(", \"rows\": " copies)?', "columns": rf'(", \"columns\": " copies)?',
                "turn": rf'(", \"turn\": true")?'}
    for op in lists:
        least = 1 if op == "union" else 0
        tail = " ".join(optional[k] for k in _GROUP_KEYS[op])
        rules.append(rf'{op} ::= "{{\"{op}\": [" node (", " node){{{least},{MAX_PARTS - 1}}} "]" {tail} xf "}}"'
                     .replace("  ", " "))
    for op in GROUP_OPS:
        if op not in lists:
            rules.append(rf'{op} ::= "{{\"{op}\": " node ", \"of\": " node xf "}}"')
    rules += [
        rf'xf ::= (", \"rotate\": " angle)? (", \"scale\": " (scale | "[" scale ", " scale "]"))? '
        rf'(", \"at\": [" pos ", " pos "]")? (", \"mirror\": " ("\"left-right\"" | "\"up-down\""))?',
        'count ::= [1-9] | "1" [0-9] | "2" [0-4]',
        'copies ::= [1-9] | [1-5] [0-9] | "60"',
        'corners ::= [3-9] | "1" [0-9] | "2" [0-4]',
        'frac ::= "0." [1-9] | "1"',
        'gap ::= [0-3] ("." [0-9])?',
        'scale ::= "0." [1-9] | [1-3] ("." [0-9])?',
        'pos ::= "-"? [0-3] ("." [0-9])?',
        'angle ::= "-"? ([0-9] | [1-9] [0-9] | [1-3] [0-9] [0-9])',
    ]
    return "\n".join(rules) + "\n"


PROGRAM_SCHEMA = _schema()
PROGRAM_GRAMMAR = _grammar()
