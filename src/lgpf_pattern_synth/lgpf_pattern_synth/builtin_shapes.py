"""The drawings of the shape language's primitives and the built-in shapes named after them.

`draw_primitive(kind, value)` is the one drawer of every primitive (polygon, star, circle, ellipse,
rectangle, arc, line, dot, text, heart, drop, cross, arrow, spiral, zigzag, wave, crescent): strokes
(polylines) in the shape frame (image_frame: x right, y up, larger half-size 1). The shape language
(shape_language.py) composes them; `shape_strokes(name)` draws a built-in shape ("circle", "E",
"star:7") into the image frame (y down); phrasing.py reads the prompts that name them.

Letters, digits and words come from the Hershey single-stroke fonts (`hershey-fonts` package):
centre-line glyphs read far better as a row of robots than the outline of a filled font. Seventeen
symbols standing alone are redrawn for robots (_ROBOT_GLYPHS). Glyphs are fitted into the
image frame, where the font's and the redrawn ones are defined.
"""
import functools
import math

import numpy as np

from .errors import UnknownShape
from .image_frame import IMAGE_CENTRE, NOMINAL_RADIUS, image_to_shape, normalized, shape_to_image

FONT = "futural"           # Hershey "Futura light": one clean stroke per line of the glyph
CURVE_SEGMENTS = 96        # segments of a full circle or ellipse

GEOMETRIC_SHAPES = ("circle", "ellipse", "square", "rectangle", "triangle", "pentagon", "hexagon",
                    "star", "heart", "drop", "cross", "arrow", "line", "spiral")
LETTERS = tuple(chr(c) for c in range(ord("A"), ord("Z") + 1))
DIGITS = tuple(str(d) for d in range(10))

LLM_HINT = "use the LLM backend (--backend openai, or backend: openai in config/synth.yaml) for free-form shapes"


def builtin_shape_names():
    """Every named built-in shape (words are any text, as "word:<TEXT>", so not listed)."""
    return list(GEOMETRIC_SHAPES) + list(LETTERS) + list(DIGITS)


# ---------------------------------------------------------------- primitives (shape frame, y up)

def _polar(radii, angles):
    return np.column_stack((radii * np.cos(angles), radii * np.sin(angles)))


def _ellipse(rx, ry, start=0.0, end=360.0):
    n = max(4, int(math.ceil(CURVE_SEGMENTS * abs(end - start) / 360.0)))
    t = np.radians(start + (end - start) * np.arange(n + 1) / n)
    pts = np.column_stack((rx * np.cos(t), ry * np.sin(t)))
    if abs(end - start) >= 360.0:
        pts[-1] = pts[0]
    return pts


def _polygon(sides):
    angles = math.pi / 2 + 2.0 * math.pi * np.arange(sides + 1) / sides
    return [np.column_stack((np.cos(angles), np.sin(angles)))]


def _rectangle(aspect):
    return [np.array([[-1, aspect], [1, aspect], [1, -aspect], [-1, -aspect], [-1, aspect]], dtype=float)]


def _star(points):
    # A regular pentagram's inner radius is 0.382 of the outer one; more points look better fatter.
    # From the top tip, clockwise.
    inner = 0.382 if points == 5 else 0.5
    n = 2 * points
    angles = math.pi / 2 - 2.0 * math.pi * np.arange(n) / n
    radii = np.where(np.arange(n) % 2 == 0, 1.0, inner)
    pts = _polar(radii, angles)
    return [np.vstack([pts, pts[:1]])]


def _heart():
    t = np.linspace(0.0, 2.0 * math.pi, 120, endpoint=False)
    x = 16 * np.sin(t) ** 3
    y = 13 * np.cos(t) - 5 * np.cos(2 * t) - 2 * np.cos(3 * t) - np.cos(4 * t)
    pts = np.column_stack((x / 16.0, (y + 2.5) / 16.0))
    return [np.vstack([pts, pts[:1]])]


def _drop():
    # Teardrop curve (x, y) = (cos t, sin t sin(t/2)), turned so that the cusp points up.
    t = np.linspace(0.0, 2.0 * math.pi, 120, endpoint=False)
    pts = np.column_stack((0.75 * np.sin(t) * np.sin(t / 2.0), np.cos(t)))
    return [np.vstack([pts, pts[:1]])]


def _arrow():
    head = 0.45
    return [np.array([[-1.0, 0.0], [1.0, 0.0]]), np.array([[1.0 - head, head], [1.0, 0.0], [1.0 - head, -head]])]


def _spiral(turns=2.0, inner=0.15):
    # Two turns that start off the centre, from the top, clockwise: a tighter coil reads as
    # scattered dots at K = 20.
    theta = np.linspace(0.0, 2.0 * math.pi * turns, int(90 * turns))
    return [_polar(inner + (1.0 - inner) * theta / theta[-1], math.pi / 2 - theta)]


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


# kind -> drawer of its one parameter (None for the kinds that take none).
_PRIMITIVES = {
    "polygon": _polygon,
    "star": _star,
    "circle": lambda _: [_ellipse(1.0, 1.0)],
    "ellipse": lambda aspect: [_ellipse(1.0, aspect)],
    "rectangle": _rectangle,
    "arc": lambda sweep: [_ellipse(1.0, 1.0, *sweep)],
    "line": lambda _: [np.array([[-1.0, 0.0], [1.0, 0.0]])],
    "dot": lambda _: [np.zeros((1, 2))],
    "text": lambda text: image_to_shape(text_strokes(text)),
    "heart": lambda _: _heart(),
    "drop": lambda _: _drop(),
    "cross": lambda _: [np.array([[-1.0, 0.0], [1.0, 0.0]]), np.array([[0.0, 1.0], [0.0, -1.0]])],
    "arrow": lambda _: _arrow(),
    "spiral": lambda _: _spiral(),
    "zigzag": _zigzag,
    "wave": _wave,
    "crescent": _crescent,
}
PRIMITIVE_KINDS = tuple(_PRIMITIVES)


def draw_primitive(kind, value=None):
    """The strokes of one primitive in the shape frame (x right, y up, larger half-size 1 where it
    is not a dot). value: its parameter (sides, points, aspect, (start, end) degrees, text), already
    validated (shape_language.Primitive)."""
    if kind not in _PRIMITIVES:
        raise UnknownShape(f"no primitive is called {kind!r}; one of {', '.join(PRIMITIVE_KINDS)}")
    return _PRIMITIVES[kind](value)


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


def _fit_to_image(strokes):
    """Glyph strokes centred in the image, their larger side 2 NOMINAL_RADIUS."""
    return [s + IMAGE_CENTRE for s in normalized(strokes, NOMINAL_RADIUS)]


def missing_glyphs(text):
    """The characters of text (spaces aside) the font cannot draw, in order, each once."""
    return list(dict.fromkeys(c for c in text if not c.isspace() and not _text_strokes_font_units(c)))


def _line_glyph(*strokes):
    return tuple(np.array(s, dtype=float) for s in strokes)


# Seventeen capitals and digits redrawn for a row of robots: in the font's own design they read as
# another symbol once 10-16 dots stand for them (an M as an H, a C as a G, a 6 as an 8), or drawn
# bold (an F as a P), or read as themselves with low confidence (below 0.95). Each is a
# common letterform, in the image frame (image_frame.py) the font's glyphs are fitted into:
# - M: the vertex at 47 % of the height, not on the baseline, so its V keeps dots of its own, and
#   its stems 354 px apart (the font's 304): a wider V;
# - C and G: the arc ends 20 px sooner, a wider mouth; C 80 % of that width; G's upper end 35 px
#   sooner still; K: the leg springs lower on the arm;
# - L: a foot 35 px shorter; 6 and 9: a straight stem in place of the hook that curls in (the 6's
#   leaning, its top well left of its bowl);
# - F: the middle bar 84 % of the top bar's length (the font's 62 %): drawn in two lanes (K = 30)
#   the font's short bar is a block of 2 x 2 goals beside the stem, read as the closing of a P's bowl;
# - H: the bar at half the height (the font's 10 px higher): the stems' halves above and below it alike;
# - N: the diagonal the first of its strokes, so the walk (stroke by stroke) spaces it before the stems,
#   meeting the right stem 35 px above the baseline (a stub of stem below it), the stems 240 px apart
#   (the font's 266): at 10 goals the diagonal gets three inner goals and the right stem one above the
#   junction (the stub's end too close to keep one), where the vertex on the baseline gave every stroke
#   two, the diagonal's level with the stems' (an H's broken bar);
# - O: 89 % of the font's width; D 80 %; B 85 %; 8 110 %; U 106 %; 3: the top bar starts 39 px later;
# - Q: the tail flatter (31 degrees below the horizontal, the font's 45) and reaching further out.
# They stand alone only (a letter, a digit, a glyph of the shape language); words keep the font's
# glyphs, since a word needs many robots anyway. Measured: benchmarks/results/synth_robot_glyphs.txt.
_ROBOT_GLYPHS = {
    "M": _line_glyph([[79, 56], [79, 456]], [[79, 56], [256, 245]], [[433, 56], [256, 245]],
                     [[433, 56], [433, 456]]),
    "C": _line_glyph([[340, 94], [325, 75], [294, 56], [233, 56], [202, 75], [172, 113], [157, 151], [142, 208],
                      [142, 304], [157, 361], [172, 399], [202, 437], [233, 456], [294, 456], [325, 437],
                      [340, 418]]),
    "G": _line_glyph([[355, 88], [342, 75], [304, 56], [227, 56], [189, 75], [151, 113], [132, 151], [113, 208],
                      [113, 304], [132, 361], [151, 399], [189, 437], [227, 456], [304, 456], [342, 437],
                      [380, 399], [399, 361], [399, 304]], [[304, 304], [399, 304]]),
    "K": _line_glyph([[123, 56], [123, 456]], [[389, 56], [123, 323]], [[200, 245], [389, 456]]),
    "L": _line_glyph([[142, 56], [142, 456]], [[142, 456], [335, 456]]),
    "F": _line_glyph([[132, 56], [132, 456]], [[132, 56], [380, 56]], [[132, 246], [342, 246]]),
    "6": _line_glyph([[290, 56], [180, 200], [132, 323], [151, 399], [189, 437], [246, 456], [266, 456],
                      [323, 437], [361, 399], [380, 342], [380, 323], [361, 266], [323, 227], [266, 208],
                      [246, 208], [189, 227], [151, 266], [132, 323]]),
    "9": _line_glyph([[380, 189], [361, 246], [323, 285], [266, 304], [246, 304], [189, 285], [151, 246],
                      [132, 189], [132, 170], [151, 113], [189, 75], [246, 56], [266, 56], [323, 75],
                      [361, 113], [380, 189], [380, 285], [361, 380], [323, 437], [266, 456], [227, 456]]),
    "H": _line_glyph([[123, 56], [123, 456]], [[389, 56], [389, 456]], [[123, 256], [389, 256]]),
    "N": _line_glyph([[136, 56], [376, 421]], [[136, 56], [136, 456]], [[376, 56], [376, 456]]),
    "O": _line_glyph([[222, 56], [188, 75], [155, 113], [138, 151], [121, 208], [121, 304], [138, 361], [155, 399],
                      [188, 437], [222, 456], [290, 456], [324, 437], [357, 399], [374, 361], [391, 304], [391, 208],
                      [374, 151], [357, 113], [324, 75], [290, 56], [222, 56]]),
    "Q": _line_glyph([[221, 56], [186, 73], [152, 108], [134, 143], [117, 195], [117, 282], [134, 334], [152, 369],
                      [186, 404], [221, 421], [291, 421], [326, 404], [360, 369], [378, 334], [395, 282], [395, 195],
                      [378, 143], [360, 108], [326, 73], [291, 56], [221, 56]], [[262, 388], [400, 470]]),
    "3": _line_glyph([[200, 56], [370, 56], [256, 208], [313, 208], [351, 227], [370, 246], [389, 304], [389, 342],
                      [370, 399], [332, 437], [275, 456], [218, 456], [161, 437], [142, 418], [123, 380]]),
    "8": _line_glyph([[214, 56], [152, 75], [131, 113], [131, 151], [152, 189], [193, 208], [277, 227], [340, 246],
                      [381, 285], [402, 323], [402, 380], [381, 418], [360, 437], [298, 456], [214, 456], [152, 437],
                      [131, 418], [110, 380], [110, 323], [131, 285], [172, 246], [235, 227], [319, 208], [360, 189],
                      [381, 151], [381, 113], [360, 75], [298, 56], [214, 56]]),
    "D": _line_glyph([[149, 56], [149, 456]], [[149, 56], [256, 56], [302, 75], [332, 113], [347, 151], [363, 208],
                                               [363, 304], [347, 361], [332, 399], [302, 437], [256, 456], [149, 456]]),
    "B": _line_glyph([[143, 56], [143, 456]],
                     [[143, 56], [288, 56], [337, 75], [353, 94], [369, 132], [369, 170], [353, 208], [337, 227],
                      [288, 246]],
                     [[143, 246], [288, 246], [337, 266], [353, 285], [369, 323], [369, 380], [353, 418], [337, 437],
                      [288, 456], [143, 456]]),
    "U": _line_glyph([[115, 56], [115, 342], [135, 399], [175, 437], [236, 456], [276, 456], [337, 437], [377, 399],
                      [397, 342], [397, 56]]),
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


# ---------------------------------------------------------------- the built-in shapes by name (image frame)

# name -> (primitive kind, its parameter)
_GEOMETRIC = {
    "circle": ("circle", None),
    "ellipse": ("ellipse", 0.6),
    "square": ("rectangle", 1.0),
    "rectangle": ("rectangle", 0.6),
    "triangle": ("polygon", 3),
    "pentagon": ("polygon", 5),
    "hexagon": ("polygon", 6),
    "star": ("star", 5),
    "heart": ("heart", None),
    "drop": ("drop", None),
    "cross": ("cross", None),
    "arrow": ("arrow", None),
    "line": ("line", None),
    "spiral": ("spiral", None),
}


def shape_strokes(name):
    """Polylines of a built-in shape in the image frame (image_frame: y down).

    name: a geometric shape ("circle", ...), one letter or digit ("E", "7"), "star:<points>",
    "polygon:<sides>", or "word:<TEXT>".
    """
    key = name.strip()
    if key.lower() in _GEOMETRIC:
        return shape_to_image(draw_primitive(*_GEOMETRIC[key.lower()]))
    if len(key) == 1 and key.isalnum() and key.isascii():
        return text_strokes(key)
    kind, _, arg = key.partition(":")
    kind = kind.lower()
    if kind == "word" and arg:
        return text_strokes(arg)
    if kind in ("star", "polygon") and arg.isdigit():
        count = int(arg)
        if 3 <= count <= 24:
            return shape_to_image(draw_primitive(kind, count))
        raise UnknownShape(f"{name!r}: a built-in star or polygon has 3 to 24 corners")
    raise UnknownShape(f"no built-in shape is called {name!r}; built-in names are "
                       f"{', '.join(GEOMETRIC_SHAPES)}, A-Z, 0-9, word:<TEXT>, star:<n>, polygon:<n>")
