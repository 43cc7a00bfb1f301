"""The offline synthesizer: geometric shapes, capital letters, digits and short words as strokes
(polylines in 512x512 image coordinates, y down), and the phrasing that names them.

Letters, digits and words come from the Hershey single-stroke fonts (`hershey-fonts` package):
centre-line glyphs read far better as a row of robots than the outline of a filled font.
"""
import functools
import math
import re
from dataclasses import dataclass

import numpy as np

from .errors import UnknownShape

IMAGE_CENTRE = 256.0
NOMINAL_RADIUS = 200.0     # geometric shapes span about 56..456 px
FONT = "futural"           # Hershey "Futura light": one clean stroke per line of the glyph

GEOMETRIC_SHAPES = ("circle", "ellipse", "square", "rectangle", "triangle", "pentagon", "hexagon",
                    "star", "heart", "drop", "cross", "arrow", "line", "spiral")
LETTERS = tuple(chr(c) for c in range(ord("A"), ord("Z") + 1))
DIGITS = tuple(str(d) for d in range(10))

LLM_HINT = "use the LLM backend (--backend openai, or backend: openai in config/synth.yaml) for free-form shapes"


@dataclass(frozen=True)
class ShapeSpec:
    """A prompt understood by the built-in synthesizer."""
    name: str               # what shape_strokes() accepts: "circle", "R", "star:6", "word:ROS"
    size: float = 1.0       # fraction of the nominal placement (DESIGN.md): "a small circle" -> 0.6
    rotation_deg: float = 0.0   # counter-clockwise, as seen in the world frame


def builtin_shape_names():
    """Every named built-in shape (words are any text, as "word:<TEXT>", so not listed)."""
    return list(GEOMETRIC_SHAPES) + list(LETTERS) + list(DIGITS)


# ---------------------------------------------------------------- geometric shapes (image frame)

def _closed(points):
    pts = np.asarray(points, dtype=float)
    return np.vstack([pts, pts[:1]])


def _polar(radii, angles):
    # Image y points down, so a negative angle is up on screen.
    return np.column_stack((IMAGE_CENTRE + radii * np.cos(angles), IMAGE_CENTRE + radii * np.sin(angles)))


def _circle(aspect=1.0):
    t = np.linspace(0.0, 2.0 * math.pi, 96, endpoint=False)
    return [_closed(np.column_stack((IMAGE_CENTRE + NOMINAL_RADIUS * np.cos(t),
                                     IMAGE_CENTRE + NOMINAL_RADIUS * aspect * np.sin(t))))]


def _polygon(sides):
    angles = -math.pi / 2 + 2.0 * math.pi * np.arange(sides) / sides
    return [_closed(_polar(np.full(sides, NOMINAL_RADIUS), angles))]


def _rectangle(aspect):
    hx, hy = NOMINAL_RADIUS, NOMINAL_RADIUS * aspect
    c = IMAGE_CENTRE
    return [_closed([[c - hx, c - hy], [c + hx, c - hy], [c + hx, c + hy], [c - hx, c + hy]])]


def _star(points):
    # A regular pentagram's inner radius is 0.382 of the outer one; more points look better fatter.
    inner = 0.382 if points == 5 else 0.5
    n = 2 * points
    angles = -math.pi / 2 + 2.0 * math.pi * np.arange(n) / n
    radii = np.where(np.arange(n) % 2 == 0, NOMINAL_RADIUS, NOMINAL_RADIUS * inner)
    return [_closed(_polar(radii, angles))]


def _heart():
    t = np.linspace(0.0, 2.0 * math.pi, 120, endpoint=False)
    x = 16 * np.sin(t) ** 3
    y = 13 * np.cos(t) - 5 * np.cos(2 * t) - 2 * np.cos(3 * t) - np.cos(4 * t)
    scale = NOMINAL_RADIUS / 16.0
    return [_closed(np.column_stack((IMAGE_CENTRE + scale * x, IMAGE_CENTRE - scale * (y + 2.5))))]


def _drop():
    # Teardrop curve (x, y) = (cos t, sin t sin(t/2)), turned so that the cusp points up.
    t = np.linspace(0.0, 2.0 * math.pi, 120, endpoint=False)
    along, across = np.cos(t), np.sin(t) * np.sin(t / 2.0)
    return [_closed(np.column_stack((IMAGE_CENTRE + NOMINAL_RADIUS * 0.75 * across,
                                     IMAGE_CENTRE - NOMINAL_RADIUS * along)))]


def _cross():
    c, r = IMAGE_CENTRE, NOMINAL_RADIUS
    return [np.array([[c - r, c], [c + r, c]]), np.array([[c, c - r], [c, c + r]])]


def _arrow():
    c, r = IMAGE_CENTRE, NOMINAL_RADIUS
    head = 0.45 * r
    return [np.array([[c - r, c], [c + r, c]]),
            np.array([[c + r - head, c - head], [c + r, c], [c + r - head, c + head]])]


def _line():
    c, r = IMAGE_CENTRE, NOMINAL_RADIUS
    return [np.array([[c - r, c], [c + r, c]])]


def _spiral(turns=2.0, inner=0.15):
    # Two turns that start off the centre: a tighter coil reads as scattered dots at K = 20.
    theta = np.linspace(0.0, 2.0 * math.pi * turns, int(90 * turns))
    radii = NOMINAL_RADIUS * (inner + (1.0 - inner) * theta / theta[-1])
    return [_polar(radii, theta - math.pi / 2)]


_GEOMETRIC = {
    "circle": _circle,
    "ellipse": lambda: _circle(aspect=0.6),
    "square": lambda: _rectangle(1.0),
    "rectangle": lambda: _rectangle(0.6),
    "triangle": lambda: _polygon(3),
    "pentagon": lambda: _polygon(5),
    "hexagon": lambda: _polygon(6),
    "star": lambda: _star(5),
    "heart": _heart,
    "drop": _drop,
    "cross": _cross,
    "arrow": _arrow,
    "line": _line,
    "spiral": _spiral,
}


# ---------------------------------------------------------------- font glyphs

@functools.lru_cache(maxsize=1)
def _font():
    from HersheyFonts import HersheyFonts
    font = HersheyFonts()
    font.load_default_font(FONT)
    return font


@functools.lru_cache(maxsize=256)
def _text_strokes_font_units(text):
    return tuple(np.array(s, dtype=float) for s in _font().strokes_for_text(text) if len(s) >= 1)


def _fit_to_image(strokes, extent=2 * NOMINAL_RADIUS):
    allpts = np.concatenate(strokes)
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    scale = extent / float((hi - lo).max())
    centre = (lo + hi) / 2.0
    return [(s - centre) * scale + IMAGE_CENTRE for s in strokes]


def text_strokes(text):
    """Single-stroke font rendering of text (letters, digits, words), fitted into the image."""
    if not text or not text.strip():
        raise UnknownShape("the word to write is empty; say e.g. 'the word ROS'")
    strokes = [s for s in _text_strokes_font_units(text) if len(s) >= 2]
    if not strokes:
        raise UnknownShape(f"the font has no strokes for {text!r}; {LLM_HINT}")
    return _fit_to_image(strokes)


# ---------------------------------------------------------------- public lookup

def shape_strokes(name):
    """Polylines of a built-in shape in image coordinates (512x512, y down).

    name: a geometric shape ("circle", ...), one letter or digit ("E", "7"), "star:<points>",
    "polygon:<sides>", or "word:<TEXT>".
    """
    key = name.strip()
    if key.lower() in _GEOMETRIC:
        return _GEOMETRIC[key.lower()]()
    if len(key) == 1 and key.isalnum() and key.isascii():
        return text_strokes(key)
    kind, _, arg = key.partition(":")
    kind = kind.lower()
    if kind == "word" and arg:
        return text_strokes(arg)
    if kind in ("star", "polygon") and arg.isdigit():
        count = int(arg)
        if kind == "star" and 3 <= count <= 24:
            return _star(count)
        if kind == "polygon" and 3 <= count <= 24:
            return _polygon(count)
        raise UnknownShape(f"{name!r}: a built-in star or polygon has 3 to 24 corners")
    raise UnknownShape(f"no built-in shape is called {name!r}; built-in names are "
                       f"{', '.join(GEOMETRIC_SHAPES)}, A-Z, 0-9, word:<TEXT>, star:<n>, polygon:<n>")


def strokes_for(spec):
    """The strokes of a ShapeSpec, rotated as it asks (size is applied by the world mapping)."""
    strokes = shape_strokes(spec.name)
    if spec.rotation_deg:
        # Counter-clockwise in the world is clockwise in the y-down image.
        a = -math.radians(spec.rotation_deg)
        rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
        strokes = [(s - IMAGE_CENTRE) @ rot.T + IMAGE_CENTRE for s in strokes]
    return strokes


# ---------------------------------------------------------------- phrasing

_NUMBER_WORDS = {"zero": 0, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6,
                 "seven": 7, "eight": 8, "nine": 9, "ten": 10, "eleven": 11, "twelve": 12}
_SIZE_WORDS = {"tiny": 0.4, "small": 0.6, "little": 0.6, "medium": 0.8, "mid-sized": 0.8,
               "big": 1.0, "large": 1.0, "huge": 1.0, "giant": 1.0, "full-size": 1.0}
_POLYGON_WORDS = {"heptagon": 7, "octagon": 8, "nonagon": 9, "decagon": 10}
_KEYWORDS = {  # synonym -> canonical geometric shape
    "circle": "circle", "ring": "circle", "round": "circle",
    "ellipse": "ellipse", "oval": "ellipse",
    "square": "square", "box": "square",
    "rectangle": "rectangle", "oblong": "rectangle",
    "triangle": "triangle", "pentagon": "pentagon", "hexagon": "hexagon",
    "star": "star", "heart": "heart",
    "drop": "drop", "teardrop": "drop", "raindrop": "drop", "droplet": "drop", "tear": "drop",
    "cross": "cross", "plus": "cross",
    "arrow": "arrow", "line": "line", "spiral": "spiral", "swirl": "spiral",
}
_ARTICLE = r"(?:(?:the|a|an)\s+)?"
_NUM = r"(\d+|" + "|".join(_NUMBER_WORDS) + r")"
_WORD_RE = re.compile(r"^(?:(?:the|a)\s+)?(?:word|text|name|string)\s+(.+)$|^(?:write|spell)(?:\s+out)?\s+(.+)$",
                      re.IGNORECASE)
_LETTER_RE = re.compile(_ARTICLE + r"(?:(capital|upper[- ]?case|lower[- ]?case)\s+)?(?:letter\s+)?"
                        r"[\"'“‘]?([a-z])[\"'”’]?$", re.IGNORECASE)
_DIGIT_RE = re.compile(_ARTICLE + r"(?:(?:digit|number|numeral|figure)\s+)?[\"'“‘]?(\d+)[\"'”’]?$",
                       re.IGNORECASE)
_DIGIT_WORD_RE = re.compile(_ARTICLE + r"(?:digit|number|numeral)\s+(" + "|".join(
    list(_NUMBER_WORDS)[:10]) + r")$", re.IGNORECASE)
_STAR_RE = re.compile(_NUM + r"[- ]?(?:pointed|point|pointy|armed|arm)\s+star|star\s+with\s+" + _NUM +
                      r"\s+(?:points|arms|tips)", re.IGNORECASE)
_POLY_RE = re.compile(_NUM + r"[- ]?(?:sided\s+polygon|gon)\b|polygon\s+with\s+" + _NUM + r"\s+(?:sides|corners)",
                      re.IGNORECASE)
_ORIENTATION = [  # (pattern, rotation in degrees counter-clockwise)
    (re.compile(r"\bupside[- ]down\b|\binverted\b|\bpointing\s+down(wards?)?\b", re.I), 180.0),
    (re.compile(r"\bpointing\s+up(wards?)?\b", re.I), 90.0),
    (re.compile(r"\bpointing\s+left(wards?)?\b", re.I), 180.0),
    (re.compile(r"\bvertical\b", re.I), 90.0),
    (re.compile(r"\bdiagonal\b", re.I), 45.0),
]


def _number(token):
    token = token.lower()
    return int(token) if token.isdigit() else _NUMBER_WORDS[token]


# Requests around the description: "please form the letter R", "make a heart shape",
# "arrange into the shape of a star", "a square formation".
_REQUEST_PREFIX = re.compile(r"^(?:(?:please|now|robots?|swarm|can you|could you)[,\s]+)*"
                             r"(?:(?:form|make|draw|create|show|build|arrange|move|go|get)"
                             r"(?:\s+(?:me|yourselves|themselves|up))?(?:\s+(?:in|into|as|to))?\s+)?"
                             r"(?:(?:in\s+)?(?:the\s+|a\s+)?(?:shape|form|outline)\s+of\s+)?", re.IGNORECASE)
_REQUEST_SUFFIX = re.compile(r"(?:[,\s]+(?:shape|formation|pattern|outline|please))+$", re.IGNORECASE)


def parse_shape_prompt(prompt):
    """Understands one shape description ("the letter R", "a big circle", "a six-pointed star").

    Raises UnknownShape, suggesting the LLM backend, for anything it does not know.
    """
    text = prompt.strip().strip(".!?").strip()
    text = _REQUEST_PREFIX.sub("", text, count=1).strip() or text
    if not _WORD_RE.match(text):   # "the word shape" keeps its word
        bare = _REQUEST_SUFFIX.sub("", text).strip()
        # "a formation" is no shape, not the letter A.
        text = bare if bare.lower() not in ("", "a", "an", "the") else text
    if not text:
        raise UnknownShape("the prompt is empty; describe a shape, e.g. 'the letter R' or 'a circle'")
    size = 1.0
    words = text.split()
    kept = []
    for w in words:
        low = w.lower().strip(",")
        if low in _SIZE_WORDS and len(words) > 1:
            size = _SIZE_WORDS[low]
        else:
            kept.append(w)
    text = " ".join(kept)

    m = _WORD_RE.match(text)
    if m:
        word = (m.group(1) or m.group(2)).strip().strip("\"'“”‘’")
        if not word:
            raise UnknownShape("the word to write is empty; say e.g. 'the word ROS'")
        return ShapeSpec(f"word:{word}", size)
    quoted = re.fullmatch(r"[\"“'‘](.+)[\"”'’]", text)
    if quoted:
        return ShapeSpec(f"word:{quoted.group(1)}", size)
    m = _LETTER_RE.fullmatch(text)
    if m:
        letter = m.group(2)
        lower = m.group(1) is not None and m.group(1).lower().startswith("lower")
        return ShapeSpec(letter.lower() if lower else letter.upper(), size)
    m = _DIGIT_RE.fullmatch(text)
    if m:
        digits = m.group(1)
        return ShapeSpec(digits if len(digits) == 1 else f"word:{digits}", size)
    m = _DIGIT_WORD_RE.fullmatch(text)
    if m:
        return ShapeSpec(str(_NUMBER_WORDS[m.group(1).lower()]), size)

    rotation = 0.0
    for pattern, degrees in _ORIENTATION:
        if pattern.search(text):
            rotation = degrees
            break
    m = _STAR_RE.search(text)
    if m:
        points = _number(m.group(1) or m.group(2))
        return ShapeSpec("star" if points == 5 else f"star:{points}", size, rotation)
    m = _POLY_RE.search(text)
    if m:
        return ShapeSpec(f"polygon:{_number(m.group(1) or m.group(2))}", size, rotation)
    lowered = text.lower()
    found = []
    for token in re.findall(r"[a-z]+", lowered):
        if token in _POLYGON_WORDS:
            found.append(f"polygon:{_POLYGON_WORDS[token]}")
        elif token in _KEYWORDS:
            found.append(_KEYWORDS[token])
    found = list(dict.fromkeys(found))
    if len(found) == 1:
        name = found[0]
        # A "vertical"/"diagonal" circle is still a circle; an arrow points right unless told.
        if name == "circle" or (name in ("square", "cross") and rotation != 45.0):
            rotation = 0.0
        if name == "arrow" and re.search(r"\bpointing\s+down", text, re.I):
            rotation = -90.0
        return ShapeSpec(name, size, rotation)
    if len(found) > 1:
        raise UnknownShape(f"{prompt!r} combines several shapes ({', '.join(found)}); the built-in "
                           f"synthesizer draws one at a time — chain them with 'then', or {LLM_HINT}")
    raise UnknownShape(f"no built-in shape matches {prompt!r}; built-in shapes are "
                       f"{', '.join(GEOMETRIC_SHAPES)}, capital letters, digits and words "
                       f"('the word ROS') — {LLM_HINT}")
