"""The offline synthesizer's drawings: geometric shapes, capital letters, digits and short words
as strokes (polylines in 512x512 image coordinates, y down). The shape language
(shape_language.py) composes them; phrasing.py reads the prompts that name them.

Letters, digits and words come from the Hershey single-stroke fonts (`hershey-fonts` package):
centre-line glyphs read far better as a row of robots than the outline of a filled font. Seven
symbols standing alone are redrawn for few robots (_ROBOT_GLYPHS).
"""
import functools
import math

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


def missing_glyphs(text):
    """The characters of text (spaces aside) the font cannot draw, in order, each once."""
    return list(dict.fromkeys(c for c in text if not c.isspace() and not _text_strokes_font_units(c)))


def _line_glyph(*strokes):
    return tuple(np.array(s, dtype=float) for s in strokes)


# Seven capitals and digits redrawn for a row of few robots: in the font's own design they read as
# another symbol once 10-16 dots stand for them (an M as an H, a C as a G, a 6 as an 8). Each is a
# common letterform, in the 512 x 512 frame the font's glyphs are fitted into:
# - M: the vertex at 54 % of the height, not on the baseline, so its V keeps dots of its own;
# - C and G: the arc ends 20 px sooner, a wider mouth; K: the leg springs lower on the arm;
# - L: a foot 20 px shorter; 6 and 9: a straight stem in place of the hook that curls in.
# They stand alone only (a letter, a digit, a glyph of the shape language); words keep the font's
# glyphs, since a word needs many robots anyway. Measured: benchmarks/results/synth_robot_glyphs.txt.
_ROBOT_GLYPHS = {
    "M": _line_glyph([[104, 56], [104, 456]], [[104, 56], [256, 270]], [[408, 56], [256, 270]],
                     [[408, 56], [408, 456]]),
    "C": _line_glyph([[361, 94], [342, 75], [304, 56], [227, 56], [189, 75], [151, 113], [132, 151], [113, 208],
                      [113, 304], [132, 361], [151, 399], [189, 437], [227, 456], [304, 456], [342, 437],
                      [361, 418]]),
    "G": _line_glyph([[380, 113], [342, 75], [304, 56], [227, 56], [189, 75], [151, 113], [132, 151], [113, 208],
                      [113, 304], [132, 361], [151, 399], [189, 437], [227, 456], [304, 456], [342, 437],
                      [380, 399], [399, 361], [399, 304]], [[304, 304], [399, 304]]),
    "K": _line_glyph([[123, 56], [123, 456]], [[389, 56], [123, 323]], [[200, 245], [389, 456]]),
    "L": _line_glyph([[142, 56], [142, 456]], [[142, 456], [350, 456]]),
    "6": _line_glyph([[323, 56], [180, 200], [132, 323], [151, 399], [189, 437], [246, 456], [266, 456],
                      [323, 437], [361, 399], [380, 342], [380, 323], [361, 266], [323, 227], [266, 208],
                      [246, 208], [189, 227], [151, 266], [132, 323]]),
    "9": _line_glyph([[380, 189], [361, 246], [323, 285], [266, 304], [246, 304], [189, 285], [151, 246],
                      [132, 189], [132, 170], [151, 113], [189, 75], [246, 56], [266, 56], [323, 75],
                      [361, 113], [380, 189], [380, 285], [361, 380], [323, 437], [266, 456], [227, 456]]),
}


def text_strokes(text):
    """Single-stroke font rendering of text (letters, digits, words), fitted into the image; a
    symbol alone that _ROBOT_GLYPHS redraws for few robots is drawn that way."""
    if not text or not text.strip():
        raise UnknownShape("the word to write is empty; say e.g. 'the word ROS'")
    if text.strip() in _ROBOT_GLYPHS:
        return _fit_to_image(list(_ROBOT_GLYPHS[text.strip()]))
    missing = missing_glyphs(text)
    if missing:
        raise UnknownShape(f"the font has no glyph for {' '.join(repr(c) for c in missing)} in {text!r}; "
                           f"it draws A-Z, a-z, 0-9 and punctuation")
    strokes = font_strokes(text)
    if not strokes:
        raise UnknownShape(f"the font has no strokes for {text!r}; {LLM_HINT}")
    return strokes


def font_strokes(text):
    """The font's own drawing of text (never a _ROBOT_GLYPHS one), fitted into the image; [] if none."""
    strokes = [s for s in _text_strokes_font_units(text) if len(s) >= 2]
    return _fit_to_image(strokes) if strokes else []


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
