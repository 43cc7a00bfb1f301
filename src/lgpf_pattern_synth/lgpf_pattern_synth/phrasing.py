"""The built-in synthesizer's phrasing: one shape description -> a Program of the shape language.

"the letter R", "a small circle", "a six-pointed star", "a square rotated 45 degrees", "two
circles", "a circle inside a square", "three triangles in a row", "a smiley face", "an arrow
pointing left"; where the parts go ("a big triangle on top of a small circle", "a star between two
circles", "a heart with a star above it"), arrangements and counts ("six hearts in two rows", "a
circle of five stars", "eight dots around a heart", "three squares stacked vertically"), and the
everyday objects of the object library ("a sailboat", "a tree next to a house"). Sizes go with
their part ("a small star to the right of a big moon"); a whole shape's size is the program's. Every word must be understood: a word it cannot honour (a colour, "root" in
"a square root sign"), a negation ("not a circle") or a character the font lacks ("ÉCOLE")
raises UnknownShape naming it, instead of drawing something else.
"""
import functools
import re

from .builtin_shapes import GEOMETRIC_SHAPES, LLM_HINT, missing_glyphs
from .objects import names as object_names, words as object_words
from .errors import UnknownShape
from .shape_language import MAX_COPIES, Group, Primitive, Program, named, transformed

NUMBER_WORDS = {"zero": 0, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6,
                "seven": 7, "eight": 8, "nine": 9, "ten": 10, "eleven": 11, "twelve": 12, "thirteen": 13,
                "fourteen": 14, "fifteen": 15, "sixteen": 16, "eighteen": 18, "twenty": 20,
                "twenty-four": 24, "twenty-five": 25, "thirty": 30, "forty": 40, "fifty": 50, "sixty": 60}
SIZE_WORDS = {"tiny": 0.4, "small": 0.6, "little": 0.6, "medium": 0.8, "mid-sized": 0.8,
              "big": 1.0, "large": 1.0, "huge": 1.0, "giant": 1.0, "full-size": 1.0}
_POLYGON_WORDS = {"triangle": 3, "pentagon": 5, "hexagon": 6, "heptagon": 7, "octagon": 8,
                  "nonagon": 9, "decagon": 10}
_DIAMOND = transformed(Primitive("polygon", 4), scale=(0.7, 1.0))
_SMILEY = Group("union", (Primitive("circle"),
                          transformed(Primitive("dot"), at=(-0.35, 0.3)),
                          transformed(Primitive("dot"), at=(0.35, 0.3)),
                          transformed(Primitive("arc", (200.0, 340.0)), scale=0.55, at=(0.0, -0.05))))
KEYWORDS = {  # word -> the node it draws
    "circle": Primitive("circle"), "ring": Primitive("circle"), "round": Primitive("circle"),
    "ellipse": Primitive("ellipse"), "oval": Primitive("ellipse"),
    "square": Primitive("rectangle", 1.0), "box": Primitive("rectangle", 1.0),
    "rectangle": Primitive("rectangle"), "oblong": Primitive("rectangle"),
    **{w: Primitive("polygon", n) for w, n in _POLYGON_WORDS.items()},
    "star": Primitive("star"), "heart": Primitive("heart"),
    "drop": Primitive("drop"), "teardrop": Primitive("drop"), "raindrop": Primitive("drop"),
    "droplet": Primitive("drop"), "tear": Primitive("drop"),
    "cross": Primitive("cross"), "plus": Primitive("cross"),
    "arrow": Primitive("arrow"), "line": Primitive("line"), "spiral": Primitive("spiral"),
    "swirl": Primitive("spiral"),
    "diamond": _DIAMOND, "rhombus": _DIAMOND, "lozenge": _DIAMOND,
    "crescent": Primitive("crescent"), "moon": Primitive("crescent"),
    "zigzag": Primitive("zigzag"), "wave": Primitive("wave"), "sine": Primitive("wave"),
    "wavy": Primitive("wave"), "semicircle": Primitive("arc", (0.0, 180.0)),
    "arc": Primitive("arc", (0.0, 180.0)), "smiley": _SMILEY,
    "dot": Primitive("dot"), "spot": Primitive("dot"),
}
_PHRASES = [  # several words for one shape, read before the single words
    (re.compile(r"\b(?:smiley|smiling|happy)(?:\s+face)?\b|\bsmile\b"), "smiley"),
    (re.compile(r"\bzig[- ]?zag\b"), "zigzag"),
    (re.compile(r"\bhalf[- ]circle\b"), "semicircle"),
    (re.compile(r"\bcrescent\s+moon\b"), "crescent"),
]
# Words that say nothing about the geometry and may stand around a shape word.
FILLER = {"a", "an", "the", "of", "shape", "shaped", "sign", "symbol", "outline", "formation",
          "pattern", "figure", "one", "single", "regular", "simple", "plain", "face", "line", "form",
          "please", "moon", "sided", "pointed", "like", "some"}
_ORIENTATION = [  # (pattern, rotation in degrees counter-clockwise)
    (re.compile(r"\bupside[- ]down\b|\binverted\b|\bpointing\s+down(?:wards?)?\b", re.I), 180.0),
    (re.compile(r"\bpointing\s+up(?:wards?)?\b", re.I), 90.0),
    (re.compile(r"\bpointing\s+left(?:wards?)?\b", re.I), 180.0),
    (re.compile(r"\bpointing\s+right(?:wards?)?\b", re.I), 0.0),
    (re.compile(r"\bvertical\b", re.I), 90.0),
    (re.compile(r"\bdiagonal\b", re.I), 45.0),
]
_ROTATED = re.compile(r"\b(?:rotated|turned|tilted)(?:\s+by)?\s+(-?\d+(?:\.\d+)?)\s*(?:degrees?|deg|°)"
                      r"(?:\s+(counter[- ]?clockwise|anti[- ]?clockwise|clockwise))?", re.I)
_MIRRORED = re.compile(r"\b(?:mirrored|flipped|reflected|mirror[- ]image(?:\s+of)?)"
                       r"(?:\s+(horizontally|left[- ]to[- ]right|left[- ]right|vertically|up[- ]down))?", re.I)
_NEGATION = re.compile(r"\b(?:not|no|without|except|but\s+not|never|non)\b", re.I)
_ARTICLE = r"(?:(?:the|a|an)\s+)?"
_NUM = r"(\d+|" + "|".join(sorted(NUMBER_WORDS, key=len, reverse=True)) + r")"
_WORD_RE = re.compile(r"^(?:(?:the|a)\s+)?(?:word|text|name|string)\s+(.+)$|^(?:write|spell)(?:\s+out)?\s+(.+)$",
                      re.IGNORECASE)
_QUOTED = re.compile(r"[\"“'‘](.+)[\"”'’]")
_LETTER_RE = re.compile(_ARTICLE + r"(?:(capital|upper[- ]?case|lower[- ]?case)\s+)?(?:letter\s+)?"
                        r"[\"'“‘]?([a-z])[\"'”’]?", re.IGNORECASE)
_DIGIT_RE = re.compile(_ARTICLE + r"(?:(?:digit|number|numeral|figure)\s+)?[\"'“‘]?(\d+)[\"'”’]?", re.IGNORECASE)
_DIGIT_WORD_RE = re.compile(_ARTICLE + r"(?:digit|number|numeral)\s+(" + "|".join(list(NUMBER_WORDS)[:10]) + r")",
                            re.IGNORECASE)
_STAR_RE = re.compile(_NUM + r"[- ]?(?:pointed|point|pointy|armed|arm)\s+stars?|stars?\s+with\s+" + _NUM +
                      r"\s+(?:points|arms|tips)", re.IGNORECASE)
_POLY_RE = re.compile(_NUM + r"[- ]?(?:sided\s+polygon|gon)s?\b|polygons?\s+with\s+" + _NUM +
                      r"\s+(?:sides|corners)", re.IGNORECASE)
_COUNT_RE = re.compile(r"^(?:a\s+row\s+of\s+)?" + _NUM + r"\s+(?!(?:pointed|point|pointy|armed|arm|sided)\b)(.+?)"
                       r"(?:\s+(?:in\s+a\s+row|side\s+by\s+side|next\s+to\s+each\s+other))?$", re.IGNORECASE)
_INSIDE_RE = re.compile(r"^(.+?)\s+(?:inside|within|in|inscribed\s+in|in\s+the\s+middle\s+of)\s+(.+)$", re.I)
_AROUND_RE = re.compile(r"^(.+?)\s+(?:around|surrounding|enclosing)\s+(.+)$", re.I)
_BESIDE_RE = re.compile(r"\s+(?:and|next\s+to|beside|alongside)\s+|\s*,\s+", re.I)
_SIDE_BY_SIDE = re.compile(r"\s+(?:side\s+by\s+side|in\s+a\s+row|next\s+to\s+each\s+other)$", re.I)

# Requests around the description: "please form the letter R", "make a heart shape",
# "arrange into the shape of a star", "a square formation".
_REQUEST_PREFIX = re.compile(r"^(?:(?:please|now|robots?|swarm|can you|could you)[,\s]+)*"
                             r"(?:(?:form|make|draw|create|show|build|arrange|move|go|get)"
                             r"(?:\s+(?:me|yourselves|themselves|up))?(?:\s+(?:in|into|as|to))?\s+)?"
                             r"(?:(?:in\s+)?(?:the\s+|a\s+)?(?:shape|form|outline)\s+of\s+)?", re.IGNORECASE)
_REQUEST_SUFFIX = re.compile(r"(?:[,\s]+(?:shape|formation|pattern|outline|please))+$", re.IGNORECASE)


def _number(token):
    token = token.lower()
    return int(token) if token.isdigit() else NUMBER_WORDS[token]


def _refuse(prompt, what):
    raise UnknownShape(f"the built-in synthesizer cannot honour {what} in {prompt!r}; {LLM_HINT}")


def parse_shape_prompt(prompt):
    """One shape description -> Program. Raises UnknownShape saying which part it cannot draw."""
    text = _request_removed(prompt)
    word = _word(_request_removed(prompt, suffix=False), prompt) or _word(text, prompt)
    if word is not None:
        return Program(word, 1.0, prompt)
    negation = _NEGATION.search(text)
    if negation:
        _refuse(prompt, f"the negation {negation.group(0)!r} (it draws what is named; say what to draw)")
    node, size = _part(text, prompt, whole=True)
    return Program(node, size, prompt)


def _request_removed(prompt, suffix=True):
    text = prompt.strip().strip(".!?").strip()
    text = _REQUEST_PREFIX.sub("", text, count=1).strip() or text
    rest = _REQUEST_SUFFIX.sub("", text).strip() if suffix else text
    # "a formation" is no letter A: an article alone keeps the words it stood before.
    return text if re.fullmatch(r"(?:the|a|an)?", rest, re.I) else rest


def _text(text, prompt):
    missing = missing_glyphs(text)
    if missing:
        _refuse(prompt, f"the character(s) {' '.join(repr(c) for c in missing)} (the font has none; it "
                        f"draws A-Z, a-z, 0-9 and punctuation)")
    return Primitive("text", text)


def _word(text, prompt):
    """The word/quoted/letter/digit readings, which take the text as it is typed."""
    m = _WORD_RE.match(text)
    if m:
        word = (m.group(1) or m.group(2)).strip().strip("\"'“”‘’")
        if not word:
            raise UnknownShape("the word to write is empty; say e.g. 'the word ROS'")
        return _text(word, prompt)
    quoted = _QUOTED.fullmatch(text)
    if quoted:
        return _text(quoted.group(1), prompt)
    return None


def _size_removed(text):
    size, kept = 1.0, []
    for w in text.split():
        low = w.lower().strip(",")
        if low in SIZE_WORDS:
            size = SIZE_WORDS[low]
        else:
            kept.append(w)
    return " ".join(kept), size


def _transform_removed(text):
    """(text without its transform phrases, (rotate, explicit, mirror, says "pointing down"))."""
    rotate, explicit, mirror = 0.0, False, ""
    down = bool(re.search(r"\bpointing\s+down", text, re.I))
    m = _ROTATED.search(text)
    if m:
        rotate = float(m.group(1)) * (-1.0 if (m.group(2) or "").lower() == "clockwise" else 1.0)
        explicit, text = True, (text[:m.start()] + text[m.end():]).strip()
    m = _MIRRORED.search(text)
    if m:
        mirror = "up-down" if (m.group(1) or "").lower().startswith(("vert", "up")) else "left-right"
        text = (text[:m.start()] + text[m.end():]).strip()
    if not explicit:
        for pattern, degrees in _ORIENTATION:
            found = pattern.search(text)
            if found:
                rotate = degrees
                text = (text[:found.start()] + text[found.end():]).strip()
                break
    return " ".join(text.split()), (rotate, explicit, mirror, down)


def _oriented(node, transform):
    rotate, explicit, mirror, down = transform
    if not explicit and isinstance(node, Primitive):
        # A "vertical" circle is still a circle, a square or a cross turns only diagonally,
        # and an arrow pointing down turns clockwise.
        if node.kind == "circle" or (node in (KEYWORDS["square"], KEYWORDS["cross"]) and rotate != 45.0):
            rotate = 0.0
        if node.kind == "arrow" and down:
            rotate = -90.0
    return transformed(node, rotate=rotate, mirror=mirror)


def _part(text, prompt, plural=False, whole=False):
    """One part of the description -> (node, size). Its size and orientation words go with it
    ("a small star" in "a small star above a big moon"); for the whole prompt (whole=True) the size
    is the program's, else the part's scale."""
    composed = _composition(text, prompt)
    if composed is not None:
        return composed, 1.0
    text, size = _size_removed(text)
    text, transform = _transform_removed(text)
    node = _composition(text, prompt)
    if node is None:
        node = _counted(text, prompt, plural)
    node = _oriented(node, transform)
    if whole:
        return node, size
    return transformed(node, scale=size), 1.0


def _sub(text, prompt, plural=False):
    return _part(text, prompt, plural)[0]


_N = _NUM
_BY = r"\s*(?:x|by|×)\s*"
_ARRANGEMENTS = [  # (pattern, what it makes); the groups are named
    (r"(?:a\s+)?(?:grid|array)\s+of\s+(?P<r>\d+|\w+)" + _BY + r"(?P<c>\d+|\w+)\s+(?P<x>.+)", "grid"),
    (r"(?:a\s+)?(?P<r>\d+|\w+)" + _BY + r"(?P<c>\d+|\w+)\s+(?:grid|array)\s+of\s+(?P<x>.+)", "grid"),
    (r"(?P<n>\d+|\w+)\s+(?P<x>.+?)\s+in\s+(?:a\s+)?(?P<r>\d+|\w+)" + _BY + r"(?P<c>\d+|\w+)\s+(?:grid|array)", "grid"),
    (r"(?P<n>\d+|\w+)\s+(?P<x>.+?)\s+in\s+(?P<r>\d+|\w+)\s+rows", "rows"),
    (r"(?P<n>\d+|\w+)\s+(?P<x>.+?)\s+in\s+(?P<c>\d+|\w+)\s+columns", "columns"),
    (r"(?P<r>\d+|\w+)\s+rows\s+of\s+(?P<c>\d+|\w+)\s+(?P<x>.+)", "grid"),
    (r"(?P<n>\d+|\w+)\s+(?P<x>.+?)\s+(?:arranged\s+)?in\s+a\s+(?:grid|array)", "grid"),
    (r"(?:a\s+)?(?:circle|ring|wreath)\s+of\s+(?P<n>\d+|\w+)\s+(?P<x>.+)", "ring"),
    (r"(?P<n>\d+|\w+)\s+(?P<x>.+?)\s+(?:arranged\s+|placed\s+|standing\s+)?(?:in|on|forming|as)\s+a\s+"
     r"(?:circle|ring)", "ring"),
    (r"(?P<n>\d+|\w+)\s+(?P<x>.+?)\s+(?:arranged\s+|placed\s+)?(?:in|forming|as)\s+a\s+triangle", "triangle"),
    (r"(?P<n>\d+|\w+)\s+(?P<x>.+?)\s+(?:arranged\s+|placed\s+)?(?:in|forming|as)\s+a\s+square", "square"),
    (r"(?:a\s+)?(?:column|stack|tower)\s+of\s+(?P<n>\d+|\w+)\s+(?P<x>.+)", "column"),
    (r"(?P<n>\d+|\w+)\s+(?P<x>.+?)\s+(?:stacked(?:\s+(?:vertically|up|on\s+top\s+of\s+each\s+other))?"
     r"|in\s+a\s+(?:column|vertical\s+line|stack)|one\s+(?:above|on\s+top\s+of)\s+the\s+other"
     r"|on\s+top\s+of\s+each\s+other|(?:placed\s+|arranged\s+)?vertically)", "column"),
    (r"(?P<n>\d+|\w+)\s+(?P<x>.+?)\s+(?:evenly\s+spaced\s+|spaced\s+evenly\s+|arranged\s+|placed\s+|spread\s+)?"
     r"(?:all\s+)?(?:around|surrounding|encircling|circling)\s+(?P<y>.+)", "around"),
]
_ARRANGEMENTS = [(re.compile(p, re.I), what) for p, what in _ARRANGEMENTS]
# Two parts and where the first goes: (pattern with groups a and b, op, order, gap).
_RELATIONS = [
    (r"(?P<a>.+?)\s+on\s+the\s+left\s*,?\s+and\s+(?P<b>.+?)\s+on\s+the\s+right", "row", "ab", None),
    (r"(?P<a>.+?)\s+on\s+the\s+right\s*,?\s+and\s+(?P<b>.+?)\s+on\s+the\s+left", "row", "ba", None),
    (r"(?P<a>.+?)\s+(?:at|on)\s+the\s+top\s*,?\s+and\s+(?P<b>.+?)\s+(?:at|on)\s+the\s+bottom", "column", "ab", None),
    (r"(?P<a>.+?)\s+(?:at|on)\s+the\s+bottom\s*,?\s+and\s+(?P<b>.+?)\s+(?:at|on)\s+the\s+top", "column", "ba", None),
    (r"(?P<a>.+?)\s+with\s+(?P<b>.+?)\s+(?:above|over)(?:\s+it)?", "column", "ba", None),
    (r"(?P<a>.+?)\s+with\s+(?P<b>.+?)\s+on\s+top(?:\s+of\s+it)?", "column", "ba", 0.0),
    (r"(?P<a>.+?)\s+with\s+(?P<b>.+?)\s+(?:below|under|beneath|underneath)(?:\s+it)?", "column", "ab", None),
    (r"(?P<a>.+?)\s+with\s+(?P<b>.+?)\s+(?:beside|next\s+to)\s+it", "row", "ab", None),
    (r"(?P<a>.+?)\s+with\s+(?P<b>.+?)\s+(?:inside|in|within)(?:\s+it)?", "inside", "ba", None),
    (r"(?P<a>.+?)\s+with\s+(?P<b>.+?)\s+(?:around|surrounding)(?:\s+it)?", "around", "ba", None),
    (r"(?P<a>.+?)\s+(?:in\s+)?between\s+(?P<b>.+?)\s+and\s+(?P<c>.+)", "between", "bac", None),
    (r"(?P<a>.+?)\s+(?:in\s+)?between\s+two\s+(?P<b>.+)", "between", "bab", None),
    (r"(?P<a>.+?)\s+(?:sitting\s+|resting\s+|standing\s+)?on\s+top\s+of\s+(?P<b>.+)", "column", "ab", 0.0),
    (r"(?P<a>.+?)\s+(?:above|over)\s+(?P<b>.+)", "column", "ab", None),
    (r"(?P<a>.+?)\s+(?:below|under|beneath|underneath)\s+(?P<b>.+)", "column", "ba", None),
    (r"(?P<a>.+?)\s+(?:to\s+the\s+|on\s+the\s+)?left\s+of\s+(?P<b>.+)", "row", "ab", None),
    (r"(?P<a>.+?)\s+(?:to\s+the\s+|on\s+the\s+)?right\s+of\s+(?P<b>.+)", "row", "ba", None),
]
_RELATIONS = [(re.compile(p, re.I), op, order, gap) for p, op, order, gap in _RELATIONS]


def _count(token, prompt, low=1):
    token = token.lower()
    if not (token.isdigit() or token in NUMBER_WORDS):
        return None
    n = _number(token)
    if not low <= n <= MAX_COPIES:
        _refuse(prompt, f"{n} copies (an arrangement holds {low} to {MAX_COPIES})")
    return n


def _arrangement(text, prompt):
    """grid / rows / ring / column / N around a shape, else None."""
    for pattern, what in _ARRANGEMENTS:
        m = pattern.fullmatch(text)
        if not m:
            continue
        g = m.groupdict()
        n = _count(g["n"], prompt) if g.get("n") else None
        r = _count(g["r"], prompt) if g.get("r") else None
        c = _count(g["c"], prompt) if g.get("c") else None
        if (g.get("n") and n is None) or (g.get("r") and r is None) or (g.get("c") and c is None):
            continue     # "a circle of ..." with no number: not this arrangement
        part = _sub(g["x"], prompt, plural=True)
        if what == "grid":
            if n is not None and r is not None and n != r * c:
                _refuse(prompt, f"{n} parts in a {r} x {c} grid (it has {r * c} cells)")
            return Group("grid", (part,), 1 if r else n, rows=r or 0, columns=c or 0)
        if what in ("rows", "columns"):
            lines = r if what == "rows" else c
            if n % lines:
                _refuse(prompt, f"{n} parts in {lines} {what} ({n} is no multiple of {lines})")
            return Group("grid", (part,), n, rows=lines if what == "rows" else 0,
                         columns=lines if what == "columns" else 0)
        if what == "triangle":
            if n != 3:
                _refuse(prompt, f"{n} parts in a triangle (three are: one at each corner)")
            return Group("ring", (part,), 3)
        if what == "square":
            side = int(round(n ** 0.5))
            if side * side != n or n < 4:
                _refuse(prompt, f"{n} parts in a square (4, 9, 16, ... fill one)")
            return Group("grid", (part,), 1, rows=side, columns=side)
        if what == "around":
            return Group("around", (Group("ring", (part,), n), _sub(g["y"], prompt)))
        return Group(what, (part,), n)
    return None


def _composition(text, prompt):
    """An arrangement, inside / around, a relation, side by side, else None (one part)."""
    text = _SIDE_BY_SIDE.sub("", text) if _SIDE_BY_SIDE.search(text) else text
    arranged = _arrangement(text, prompt)
    if arranged is not None:
        return arranged
    for pattern, op, order, gap in _RELATIONS:
        m = pattern.fullmatch(text)
        if m:
            parts = {k: v for k, v in m.groupdict().items() if v}
            # "between two circles": the one part named in the plural
            nodes = [_sub(parts[k], prompt, plural=order == "bab" and k == "b") for k in order]
            if op == "between":
                return Group("row", tuple(nodes))
            if op in ("inside", "around"):
                return Group(op, tuple(nodes))
            return Group(op, tuple(nodes), gap=gap)
    for pattern, op in ((_INSIDE_RE, "inside"), (_AROUND_RE, "around")):
        m = pattern.match(text)
        if m and not re.fullmatch(r"a\s+row", m.group(2), re.I):
            return Group(op, (_sub(m.group(1), prompt), _sub(m.group(2), prompt)))
    parts = [p for p in _BESIDE_RE.split(text) if p.strip()]
    if len(parts) > 1:
        return Group("row", tuple(_sub(p, prompt) for p in parts))
    return None


def _counted(text, prompt, plural=False):
    """'three hearts' (a row of three), else one primitive phrase."""
    m = _COUNT_RE.match(text)
    if m and not _STAR_RE.fullmatch(_strip_article(text)) and not _POLY_RE.fullmatch(_strip_article(text)):
        count = _number(m.group(1))
        if not 1 <= count <= MAX_COPIES:
            _refuse(prompt, f"{count} copies (a row holds 1 to {MAX_COPIES})")
        node = _sub(m.group(2), prompt, plural=True)
        return node if count == 1 else Group("row", (node,), count)
    return _primitive_phrase(text, prompt, plural)


def _strip_article(text):
    return re.sub(r"^(?:the|a|an)\s+", "", text.strip(), flags=re.I)


def _primitive_phrase(text, prompt, plural=False):
    text = text.strip()
    m = _LETTER_RE.fullmatch(text)
    if m:
        letter = m.group(2)
        lower = m.group(1) is not None and m.group(1).lower().startswith("lower")
        return Primitive("text", letter.lower() if lower else letter.upper())
    m = _DIGIT_RE.fullmatch(text) or _DIGIT_WORD_RE.fullmatch(text)
    if m:
        digits = m.group(1)
        return Primitive("text", digits if digits.isdigit() else str(NUMBER_WORDS[digits.lower()]))
    m = _STAR_RE.search(text)
    if m:
        return _checked_rest(Primitive("star", _number(m.group(1) or m.group(2))), text, m, prompt)
    m = _POLY_RE.search(text)
    if m:
        return _checked_rest(Primitive("polygon", _number(m.group(1) or m.group(2))), text, m, prompt)
    return _keyword_phrase(text, prompt, plural)


def _checked_rest(node, text, match, prompt):
    _leftover((text[:match.start()] + " " + text[match.end():]).lower().split(), prompt)
    return node


def _singular(token):
    for cut in ("es", "s"):
        if token.endswith(cut) and token[:-len(cut)] in KEYWORDS:
            return token[:-len(cut)]
    return token


def _object_phrases():
    """[(pattern, name)] of the object library's phrases, longest first, plurals too."""
    return _phrase_patterns(tuple(object_words()))


def _plurals(word):
    """The word and its plural forms (snowman: snowmen, daisy: daisies, box: boxes)."""
    forms = {word, word + "s", word + "es"}
    if word.endswith("y"):
        forms.add(word[:-1] + "ies")
    if word.endswith("man"):
        forms.add(word[:-3] + "men")
    if word.endswith("f"):
        forms.add(word[:-1] + "ves")
    return sorted(forms, key=len, reverse=True)


@functools.lru_cache(maxsize=4)
def _phrase_patterns(words):
    out = []
    for phrase, name in words:
        *head, last = phrase.split()
        body = r"\s+".join([re.escape(w) for w in head] + ["(?:" + "|".join(map(re.escape, _plurals(last))) + ")"])
        out.append((re.compile(r"\b" + body + r"\b"), name))
    return out


def _keyword_phrase(text, prompt, plural):
    lowered = text.lower().replace("’", "'")
    found, nodes = [], dict(KEYWORDS)
    for pattern, name in _object_phrases():
        if pattern.search(lowered):
            key = f"the object {name}"
            nodes[key] = named(name)
            found.append(key)
            lowered = pattern.sub(" ", lowered)
    for pattern, name in _PHRASES:
        if pattern.search(lowered):
            found.append(name)
            lowered = pattern.sub(" ", lowered)
    tokens = [_singular(t) if plural else t for t in re.findall(r"[a-z]+(?:-[a-z]+)?", lowered)]
    found += [t for t in tokens if t in KEYWORDS and t not in FILLER]
    if not found:   # "a line", "a moon": words that are filler beside another shape word
        found = [t for t in tokens if t in KEYWORDS]
    names, drawn = [], []
    for t in found:   # "sine wave": two words, one shape
        if nodes[t] not in drawn:
            drawn.append(nodes[t])
            names.append(t)
    if len(names) > 1:
        raise UnknownShape(f"{prompt!r} names several shapes ({', '.join(names)}) without saying how they go "
                           f"together; say 'a circle inside a square', 'a circle above a square', 'a circle "
                           f"and a square' or chain them with 'then', or {LLM_HINT}")
    if not names:
        raise UnknownShape(f"no built-in shape matches {prompt!r}; built-in shapes are "
                           f"{', '.join(GEOMETRIC_SHAPES)}, diamond, crescent, zigzag, wave, smiley face, "
                           f"capital letters, digits and words ('the word ROS'), the objects "
                           f"{', '.join(object_names())}, composed ('two circles', 'a circle inside a "
                           f"square', 'a star above a house', 'six hearts in two rows') — {LLM_HINT}")
    _leftover([t for t in tokens if t not in KEYWORDS], prompt)
    return nodes[names[0]]


def _leftover(tokens, prompt):
    unknown = [t for t in tokens if t and t not in FILLER and t not in KEYWORDS]
    if unknown:
        _refuse(prompt, f"{' '.join(repr(t) for t in unknown)} (it knows shape names, sizes, "
                        f"'rotated N degrees', 'mirrored', 'pointing left', 'inside', 'above', 'left of', 'and', "
                        f"'in a row', 'in a circle', 'in two rows')")
