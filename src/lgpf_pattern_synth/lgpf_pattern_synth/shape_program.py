"""The LLM's second output mode (beyond the paper): instead of drawing box coordinates, the model
describes the shape as a small program of strokes and built-in primitives,

    {"target": "The letter R", "strokes": [{"type": "shape", "name": "letter R", "center": [256, 256], "size": 400}]}

which is validated against PROGRAM_SCHEMA (jsonschema), rendered here to polylines in image
coordinates (512x512, y down) with the built-in synthesizer's shapes, and resampled to K goals
like any built-in shape. A weak model that cannot draw an "R" box by box can still name it.

Stroke types: shape (a built-in shape by name: "letter R", "digit 7", "heart", ...), circle,
ellipse, polygon, arc and polyline. Angles are degrees counter-clockwise as seen on the image (0 = right).
"""
import json
import math

import numpy as np

from .builtin_shapes import GEOMETRIC_SHAPES, shape_strokes
from .errors import LLMReplyError, UnknownShape

IMAGE_SIZE = 512
MAX_STROKES = 8
MAX_POLYLINE_POINTS = 16
CURVE_SEGMENTS = 72      # polygon segments of a full circle or ellipse
COORD = {"type": "number", "minimum": -256, "maximum": 768}
LENGTH = {"type": "number", "exclusiveMinimum": 0, "maximum": 1024}
POINT = {"type": "array", "items": COORD, "minItems": 2, "maxItems": 2}
# A ready-made shape: a geometric one by name, or "letter X" / "digit N". Letters are shapes too,
# so a small model only has to copy words from the request ("the letter E" -> "letter E").
SHAPE_NAME_PATTERN = "^(" + "|".join(GEOMETRIC_SHAPES) + "|letter [A-Za-z]|digit [0-9])$"


def _stroke(kind, properties, required):
    return {"type": "object",
            "properties": {"type": {"const": kind}, **properties},
            "required": ["type"] + required,
            "additionalProperties": False}


STROKE_SCHEMAS = [
    _stroke("shape", {"name": {"type": "string", "pattern": SHAPE_NAME_PATTERN}, "center": POINT,
                      "size": LENGTH, "rotation": {"type": "number"}}, ["name"]),
    _stroke("circle", {"center": POINT, "radius": LENGTH}, ["center", "radius"]),
    _stroke("ellipse", {"center": POINT, "rx": LENGTH, "ry": LENGTH, "rotation": {"type": "number"}},
            ["center", "rx", "ry"]),
    _stroke("polygon", {"center": POINT, "radius": LENGTH,
                        "sides": {"type": "integer", "minimum": 3, "maximum": 24},
                        "rotation": {"type": "number"}}, ["center", "radius", "sides"]),
    _stroke("arc", {"center": POINT, "radius": LENGTH, "start": {"type": "number"},
                    "end": {"type": "number"}}, ["center", "radius", "start", "end"]),
    _stroke("polyline", {"points": {"type": "array", "items": POINT, "minItems": 2,
                                    "maxItems": MAX_POLYLINE_POINTS},
                         "closed": {"type": "boolean"}}, ["points"]),
]
PROGRAM_SCHEMA = {
    "type": "object",
    "properties": {"target": {"type": "string", "maxLength": 80},
                   "strokes": {"type": "array", "minItems": 1, "maxItems": MAX_STROKES,
                               "items": {"anyOf": STROKE_SCHEMAS}}},
    "required": ["strokes"],
    "additionalProperties": False,
}

# The same language as a llama.cpp GBNF grammar, compact (no free whitespace: small models pad
# JSON-schema output with it) and with integer coordinates inside the image.
_NAMES = " | ".join(f'"{n}"' for n in GEOMETRIC_SHAPES)
PROGRAM_GRAMMAR = rf'''root ::= "{{\"target\": \"" [^"\\\n]{{1,60}} "\", \"strokes\": [" stroke (", " stroke){{0,{MAX_STROKES - 1}}} "]}}"
stroke ::= shape | circle | ellipse | polygon | arc | polyline
shape ::= "{{\"type\": \"shape\", \"name\": \"" name "\", \"center\": " point ", \"size\": " len "}}"
name ::= {_NAMES} | "letter " [A-Z] | "digit " [0-9]
circle ::= "{{\"type\": \"circle\", \"center\": " point ", \"radius\": " len "}}"
ellipse ::= "{{\"type\": \"ellipse\", \"center\": " point ", \"rx\": " len ", \"ry\": " len "}}"
polygon ::= "{{\"type\": \"polygon\", \"center\": " point ", \"radius\": " len ", \"sides\": " sides "}}"
arc ::= "{{\"type\": \"arc\", \"center\": " point ", \"radius\": " len ", \"start\": " angle ", \"end\": " angle "}}"
polyline ::= "{{\"type\": \"polyline\", \"points\": [" point (", " point){{1,{MAX_POLYLINE_POINTS - 1}}} "], \"closed\": " ("true" | "false") "}}"
point ::= "[" coord ", " coord "]"
coord ::= [0-9] | [1-9] [0-9] | [1-4] [0-9] [0-9] | "50" [0-9] | "51" [0-2]
len ::= [1-9] | [1-9] [0-9] | [1-4] [0-9] [0-9] | "50" [0-9] | "51" [0-2]
sides ::= [3-9] | "1" [0-2]
angle ::= "-"? ([0-9] | [1-9] [0-9] | [1-3] [0-9] [0-9])
'''

SYSTEM_PROMPT = """You describe shapes for a drawing program. I give you a target shape; you answer \
with a JSON program that draws its outline (or its strokes, for letters and words) on an image of \
512 by 512 pixels, origin at the top-left, x to the right, y downwards.

The program is {"target": "...", "strokes": [...]} with one to eight strokes. Each stroke is one of:
{"type": "shape", "name": "heart", "center": [x, y], "size": s}  a ready-made shape s pixels \
large: "letter A" to "letter Z", "digit 0" to "digit 9", or one of """ + ", ".join(GEOMETRIC_SHAPES) + """
{"type": "circle", "center": [x, y], "radius": r}
{"type": "ellipse", "center": [x, y], "rx": a, "ry": b}
{"type": "polygon", "center": [x, y], "radius": r, "sides": n}  a regular polygon, a corner at the top
{"type": "arc", "center": [x, y], "radius": r, "start": a1, "end": a2}  angles in degrees, \
counter-clockwise, 0 = right
{"type": "polyline", "points": [[x1, y1], [x2, y2], ...], "closed": false}

Start with "target": the target shape in your own words. Use a ready-made shape whenever one fits; combine strokes only for other things. Make \
the drawing large and centred. Reply with the JSON program only, no explanation."""

def _shape(name, center=(256, 256), size=400):
    return {"type": "shape", "name": name, "center": list(center), "size": size}


# Few-shot examples; none of them is a shape of the paper's Table II (ellipse, E, K, R, Z).
EXAMPLES = [
    ("A circle", [{"type": "circle", "center": [256, 256], "radius": 200}]),
    ("A house", [{"type": "polyline", "points": [[106, 456], [106, 236], [406, 236], [406, 456]],
                  "closed": True},
                 {"type": "polyline", "points": [[86, 236], [256, 76], [426, 236]], "closed": False}]),
    ("The letter T", [_shape("letter T")]),
    ("A heart", [_shape("heart")]),
    ("The letter H", [_shape("letter H")]),
    ("A triangle", [{"type": "polygon", "center": [256, 276], "radius": 220, "sides": 3}]),
    ("The word HI", [_shape("letter H", (156, 256), 300), _shape("letter I", (356, 256), 300)]),
    ("A smiling face", [{"type": "circle", "center": [256, 256], "radius": 200},
                        {"type": "circle", "center": [186, 196], "radius": 25},
                        {"type": "circle", "center": [326, 196], "radius": 25},
                        {"type": "arc", "center": [256, 276], "radius": 110, "start": 200, "end": 340}]),
    ("The letter A", [_shape("letter A")]),
    ("A star", [_shape("star")]),
    ("The letter O", [_shape("letter O")]),
]


def build_messages(shape):
    """Chat messages asking for the program of `shape`. The examples go into the first user turn,
    so servers whose chat template has no system role (Gemma's) still see everything."""
    shots = "\n\n".join(f"Target shape: {name}\nProgram: {json.dumps({'target': name, 'strokes': strokes})}"
                          for name, strokes in EXAMPLES)
    shape = shape.strip()
    shape = shape[:1].upper() + shape[1:]   # as the examples write it
    return [{"role": "system", "content": SYSTEM_PROMPT},
            {"role": "user", "content": f"Examples:\n\n{shots}\n\nTarget shape: {shape}\nProgram:"}]


# ---------------------------------------------------------------- parsing and validation

def _first_json_object(text):
    """The first balanced {...} in the text (code fences and chatter around it are ignored)."""
    start = text.find("{")
    while start != -1:
        depth, in_str, esc = 0, False, False
        for i in range(start, len(text)):
            ch = text[i]
            if in_str:
                esc = (ch == "\\") and not esc
                if ch == '"' and not esc:
                    in_str = False
                continue
            if ch == '"':
                in_str = True
            elif ch == "{":
                depth += 1
            elif ch == "}":
                depth -= 1
                if depth == 0:
                    try:
                        return json.loads(text[start:i + 1])
                    except ValueError:
                        break
        start = text.find("{", start + 1)
    return None


def _validator(schema=PROGRAM_SCHEMA):
    try:
        import jsonschema
    except ImportError as exc:
        raise LLMReplyError(f"jsonschema is missing ({exc}): install the optional extra, "
                            f"pip install -r requirements-llm.txt") from exc
    return jsonschema.Draft202012Validator(schema)


def validate_program(program):
    """Raises LLMReplyError naming the first problems when the program does not match the schema."""
    validator = _validator()
    errors = sorted(validator.iter_errors(program), key=lambda e: list(e.absolute_path))
    if errors:
        def where(e):
            return "/".join(str(p) for p in e.absolute_path) or "the program"
        # anyOf errors are vague: say which stroke type was meant and what it lacks.
        details = []
        for e in errors[:3]:
            if e.validator == "anyOf" and isinstance(e.instance, dict):
                kind = e.instance.get("type")
                match = next((s for s in STROKE_SCHEMAS if s["properties"]["type"]["const"] == kind), None)
                if match is None:
                    details.append(f"{where(e)}: unknown stroke type {kind!r} (one of "
                                   f"{', '.join(s['properties']['type']['const'] for s in STROKE_SCHEMAS)})")
                    continue
                sub = next(iter(_validator(match).iter_errors(e.instance)), None)
                details.append(f"{where(e)}: {kind} stroke: {sub.message if sub else e.message}")
            else:
                details.append(f"{where(e)}: {e.message}")
        raise LLMReplyError("the shape program does not match the schema: " + "; ".join(details))
    return program


def parse_program(reply):
    """The reply text -> a validated program dict. Raises LLMReplyError."""
    if not isinstance(reply, str):
        raise LLMReplyError(f"the reply is not text but {type(reply).__name__}")
    program = _first_json_object(reply)
    if program is None:
        raise LLMReplyError(f"no JSON object in the reply: {reply[:120]!r}")
    return validate_program(program)


# ---------------------------------------------------------------- rendering

def _fit(strokes, center, size, rotation_deg=0.0):
    """Built-in strokes moved so their bounding box is centred on `center` with its larger side
    `size` pixels, turned by rotation_deg (counter-clockwise as seen)."""
    pts = np.concatenate(strokes)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, extent = (lo + hi) / 2.0, float((hi - lo).max())
    scale = size / extent if extent > 0 else 1.0
    a = math.radians(rotation_deg)
    # Image y points down: a counter-clockwise turn on screen is clockwise in (x, y).
    rot = np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]])
    c = np.asarray(center, dtype=float)
    return [((s - mid) * scale) @ rot.T + c for s in strokes]


def _ellipse(center, rx, ry, rotation_deg=0.0, start=0.0, end=360.0, closed=True):
    sweep = end - start
    n = max(4, int(math.ceil(CURVE_SEGMENTS * abs(sweep) / 360.0)))
    t = np.radians(start + sweep * np.arange(n + 1) / n)
    pts = np.column_stack((rx * np.cos(t), -ry * np.sin(t)))
    a = math.radians(rotation_deg)
    rot = np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]])
    pts = pts @ rot.T + np.asarray(center, dtype=float)
    if closed:
        pts[-1] = pts[0]
    return pts


def render_stroke(stroke):
    """One validated stroke -> list of polylines (image coordinates)."""
    kind = stroke["type"]
    center = stroke.get("center", [IMAGE_SIZE / 2, IMAGE_SIZE / 2])
    if kind == "shape":
        name = stroke["name"]
        if name.startswith(("letter ", "digit ")):
            name = name.split(" ", 1)[1].upper()
        return _fit(shape_strokes(name), center, stroke.get("size", 400.0), stroke.get("rotation", 0.0))
    if kind == "circle":
        return [_ellipse(center, stroke["radius"], stroke["radius"])]
    if kind == "ellipse":
        return [_ellipse(center, stroke["rx"], stroke["ry"], stroke.get("rotation", 0.0))]
    if kind == "polygon":
        n = int(stroke["sides"])
        angles = 90.0 + stroke.get("rotation", 0.0) + 360.0 * np.arange(n + 1) / n
        r = stroke["radius"]
        t = np.radians(angles)
        return [np.column_stack((center[0] + r * np.cos(t), center[1] - r * np.sin(t)))]
    if kind == "arc":
        start, end = float(stroke["start"]), float(stroke["end"])
        if end <= start:
            end += 360.0
        return [_ellipse(center, stroke["radius"], stroke["radius"], start=start, end=end, closed=False)]
    if kind == "polyline":
        pts = np.asarray(stroke["points"], dtype=float)
        if stroke.get("closed"):
            pts = np.vstack([pts, pts[:1]])
        return [pts]
    raise LLMReplyError(f"unknown stroke type {kind!r}")


def render_program(program):
    """A validated program -> polylines in image coordinates (512x512, y down)."""
    strokes = []
    for stroke in program["strokes"]:
        try:
            strokes.extend(render_stroke(stroke))
        except UnknownShape as exc:
            raise LLMReplyError(f"the shape program names an unknown shape: {exc}") from None
    pts = np.concatenate(strokes)
    if not float(np.ptp(pts, axis=0).max()) > 0:
        raise LLMReplyError("the shape program draws a single point")
    return strokes


def request_strokes(shape, client, structured="auto"):
    """Asks the LLM for the program of `shape` and renders it; one re-ask after a bad reply.

    client: anything with complete(messages, grammar=None, json_schema=None) -> str.
    structured: 'auto' (grammar where the server takes one, else the JSON schema), 'grammar',
    'json_schema' or 'none'. Returns (strokes in image coordinates, the program)."""
    from .llm_client import complete_structured
    extra = {"grammar": {"grammar": PROGRAM_GRAMMAR},
             "json_schema": {"json_schema": PROGRAM_SCHEMA}}.get(structured, {})

    def ask(msgs):
        if structured == "auto":
            return complete_structured(client, msgs, grammar=PROGRAM_GRAMMAR, json_schema=PROGRAM_SCHEMA)
        return client.complete(msgs, **extra)

    messages = build_messages(shape)
    reply = ask(messages)
    try:
        program = parse_program(reply)
        return render_program(program), program
    except LLMReplyError as first:
        retry = messages + [{"role": "assistant", "content": reply},
                            {"role": "user", "content": f"That program cannot be used: {first}. Answer "
                             f"again for the target shape \"{shape}\" with only a JSON program "
                             f"{{\"strokes\": [...]}} as described."}]
        second = ask(retry)
        try:
            program = parse_program(second)
            return render_program(program), program
        except LLMReplyError as again:
            raise LLMReplyError(f"the LLM gave no usable shape program for {shape!r} in two tries "
                                f"(first: {first}; then: {again}) — try a stronger model, the "
                                f"coordinates mode, or the builtin backend") from None
