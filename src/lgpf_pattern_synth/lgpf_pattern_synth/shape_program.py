"""The LLM's second output mode (beyond the paper): instead of drawing box coordinates, the model
writes the shape as a program of the shape language (shape_language.py), the same one the
built-in phrasing parser produces,

    {"target": "Two circles", "shape": {"row": [{"draw": "circle"}], "count": 2}}

validated against its JSON schema (and constrained by its llama.cpp grammar where the server takes
one), executed by the same code as a built-in shape and resampled to K goals like one. A weak
model that cannot draw an "R" box by box can still name it. A program that ignores the prompt
where that can be seen (it writes a letter the prompt does not contain, or draws something else
than the built-in parser's reading of the prompt) is an error, not a drawing.
"""
import json
import re
from collections import Counter

import numpy as np

from .builtin_shapes import missing_glyphs
from .errors import LLMReplyError, SynthesisError, shorten
from .json_text import json_values
from .llm_ask import ask_twice
from .objects import names as object_names
from .phrasing import NUMBER_WORDS, parse_shape_prompt
from .quality.fidelity import outline_distance
from .shape_language import (KINDS, PROGRAM_GRAMMAR, PROGRAM_SCHEMA, Named, Primitive, Transform, copies,
                             draw_parts, from_json, image_strokes, node_to_json, primitives, texts)

# A program is a few hundred characters: this bounds the reply even where no grammar does.
PROGRAM_MAX_TOKENS = 400

def _system_prompt():
    return """You describe shapes for a drawing program. I give you a target shape; you answer \
with a JSON program {"target": "...", "shape": NODE} that draws it. A NODE is one of:
{"draw": KIND}  a primitive; KIND is one of """ + ", ".join(KINDS) + """; \
"polygon" takes "sides", "star", "zigzag" and "wave" take "points", "ellipse" and "rectangle" take "aspect" \
(height / width, 0.1 to 1), "arc" takes "start" and "end" (degrees, counter-clockwise, 0 = right), \
"text" takes "text" (a letter, digit or word, e.g. "R")
{"object": NAME}  an everyday object; NAME is one of """ + ", ".join(object_names()) + """
{"row": [NODE, ...]}  parts side by side, left to right; {"column": [NODE, ...]}  parts from top to bottom; \
add "count": n for n copies, "gap": 0 for parts that touch ("on top of")
{"grid": [NODE], "rows": r, "columns": c}  a grid; {"ring": [NODE], "count": n}  n copies on a circle
{"inside": NODE, "of": NODE}  the first inside the second
{"around": NODE, "of": NODE}  the first around the second
{"union": [NODE, ...]}  parts drawn over each other, placed with "at"
Any NODE may add "rotate": degrees counter-clockwise, "scale": factor (a part's size beside the \
others: "small" 0.6), "at": [x, y] (the frame runs from -1 to 1, y up), "mirror": "left-right" or "up-down".

Start with "target": the target shape in your own words. Use "text" only for letters, digits or \
words that the target names. Reply with the JSON program only, no explanation."""


SYSTEM_PROMPT = _system_prompt()

# Few-shot examples; none of them is a shape of the paper's Table II (ellipse, E, K, R, Z) or a
# prompt of the held-out sets (data/eval_prompts*.yaml).
EXAMPLES = [
    ("A circle", {"draw": "circle"}),
    ("The letter T", {"draw": "text", "text": "T"}),
    ("A heart", {"draw": "heart"}),
    ("Two squares", {"row": [{"draw": "rectangle", "aspect": 1}], "count": 2}),
    ("The digit 3", {"draw": "text", "text": "3"}),
    ("A star inside a circle", {"inside": {"draw": "star", "points": 5}, "of": {"draw": "circle"}}),
    ("A cottage", {"object": "house"}),
    ("A heart above a circle", {"column": [{"draw": "heart"}, {"draw": "circle"}]}),
    ("A big square to the left of a small heart", {"row": [{"draw": "rectangle", "aspect": 1},
                                                           {"draw": "heart", "scale": 0.6}]}),
    ("Eight circles in two rows", {"grid": [{"draw": "circle"}], "rows": 2, "columns": 4}),
    ("A ring of ten dots", {"ring": [{"draw": "dot"}], "count": 10}),
    ("A rocket above a cloud", {"column": [{"object": "rocket"}, {"object": "cloud"}]}),
    ("The word HI", {"draw": "text", "text": "HI"}),
    ("A smiling face", {"union": [{"draw": "circle"}, {"draw": "dot", "at": [-0.4, 0.3]},
                                  {"draw": "dot", "at": [0.4, 0.3]},
                                  {"draw": "arc", "start": 200, "end": 340, "scale": 0.6}]}),
    ("A triangle", {"draw": "polygon", "sides": 3}),
    ("An arrow pointing up", {"draw": "arrow", "rotate": 90}),
    ("A diamond", {"draw": "polygon", "sides": 4, "scale": [0.7, 1]}),
    ("The capital letter A", {"draw": "text", "text": "A"}),
]


def build_messages(shape):
    """Chat messages asking for the program of `shape`. The examples go into the first user turn,
    so servers whose chat template has no system role (Gemma's) still see everything."""
    shots = "\n\n".join(f"Target shape: {name}\nProgram: {json.dumps({'target': name, 'shape': node})}"
                          for name, node in EXAMPLES)
    shape = shape.strip()
    shape = shape[:1].upper() + shape[1:]   # as the examples write it
    return [{"role": "system", "content": SYSTEM_PROMPT},
            {"role": "user", "content": f"Examples:\n\n{shots}\n\nTarget shape: {shape}\nProgram:"}]


# ---------------------------------------------------------------- parsing and validation

def _validator(schema=PROGRAM_SCHEMA):
    try:
        import jsonschema
    except ImportError as exc:
        raise LLMReplyError(f"jsonschema is missing ({exc}): install the optional extra, "
                            f"pip install -r requirements-llm.txt") from exc
    return jsonschema.Draft202012Validator(schema)


def validate_program(program):
    """Raises LLMReplyError naming the first problems when the program does not match the schema
    or the language (a parameter its primitive does not take); returns the Program."""
    validator = _validator()
    errors = sorted(validator.iter_errors(program), key=lambda e: list(e.absolute_path))
    if errors:
        details = [_explain(e) for e in errors[:3]]
        raise LLMReplyError("the shape program does not match the schema: " + "; ".join(details))
    try:
        parsed = from_json(program)
    except ValueError as exc:
        raise LLMReplyError(f"the shape program does not match the schema: {exc}") from None
    for text in texts(parsed.shape):
        missing = missing_glyphs(text)
        if missing:
            raise LLMReplyError(f"the shape program writes {text!r}: the font has no glyph for "
                                f"{' '.join(repr(c) for c in missing)}")
    return parsed


def _explain(error):
    where = "/".join(str(p) for p in error.absolute_path) or "the program"
    if error.validator == "anyOf" and isinstance(error.instance, dict):
        # anyOf errors are vague: name the closest kind of node and what it lacks.
        if "draw" in error.instance and error.instance["draw"] not in KINDS:
            return f"{where}: unknown primitive {error.instance['draw']!r} (one of {', '.join(KINDS)})"
        best = min((list(sub.iter_errors(error.instance)) if hasattr(sub, "iter_errors") else []
                    for sub in _node_validators()), key=len)
        if best:
            return f"{where}: {best[0].message}"
    return f"{where}: {error.message}"


def _node_validators():
    return [_validator({**choice, "$defs": PROGRAM_SCHEMA["$defs"]})
            for choice in PROGRAM_SCHEMA["$defs"]["node"]["anyOf"]]


def parse_program(reply):
    """The reply text -> a validated Program. Raises LLMReplyError."""
    if not isinstance(reply, str):
        raise LLMReplyError(f"the reply is not text but {type(reply).__name__}")
    program = next(json_values(reply, "{"), None)
    if program is None:
        raise LLMReplyError(f"no JSON object in the reply: {reply[:120]!r}")
    return validate_program(program)


# ---------------------------------------------------------------- does it answer the prompt?

_NAMED_TEXT = re.compile(r"\b(?:letter|capital|uppercase|lowercase|digit|number|numeral|word|text|write|spell)\s+"
                         r"[\"'“‘]?([A-Za-z0-9]+)", re.I)
_QUOTED = re.compile(r"[\"“‘']([^\"”’']+)[\"”’']")
_CAPITALS = re.compile(r"\b[A-Z0-9]+\b")


def prompt_characters(prompt):
    """The characters (upper case) a text in a program for `prompt` may write: those the
    built-in parser reads from it, else the letters, digits and words it names ('the letter Q',
    'the word HI', quoted text, capitals; a leading article 'A' is no letter)."""
    try:
        return set("".join(texts(parse_shape_prompt(prompt).shape)).upper()) - {" "}
    except SynthesisError:
        pass
    found = [m.group(1) for m in _NAMED_TEXT.finditer(prompt)] + _QUOTED.findall(prompt)
    body = re.sub(r"^\s*(?:A|An|The|I)\b(?=\s+[a-z])", "", prompt.strip())
    found += _CAPITALS.findall(body)
    found += [str(NUMBER_WORDS[w.lower()]) for w in re.findall(r"[A-Za-z]+", prompt) if w.lower() in NUMBER_WORDS]
    return set("".join(found).upper())


# Where the built-in parser reads the prompt, a program whose drawing lies farther than this from
# the built-in's drawing (quality.fidelity.outline_distance: normalised Chamfer, a fraction of the
# shape's size) is refused: above what the prompt leaves open, below the wrong programs (the
# distances that set it: the package README, program mode, and benchmarks/results/program_check_rejudge.txt).
DRAWING_TOLERANCE = 0.04


COUNTED = {"polygon": "sides", "star": "points"}   # the numbers a prompt's words pin ("a heptagon")


def _parts(node):
    """Every primitive of the tree but text (the character check judges texts, and their layout is
    free), a row's copies each once."""
    if isinstance(node, Primitive):
        return [] if node.kind == "text" else [node]
    if isinstance(node, Transform):
        return _parts(node.child)
    if isinstance(node, Named):
        return _parts(node.shape)
    return [q for p in copies(node) for q in _parts(p)]


def _miscounted(expected, program):
    """What the program draws a different number of, where it draws the same kinds of primitive
    as the built-in reading ('3 circles' for 4, 'a polygon with 6 sides' for 7), else None."""
    want, drawn = _parts(expected), _parts(program)
    want_kinds, drawn_kinds = Counter(p.kind for p in want), Counter(p.kind for p in drawn)
    if set(want_kinds) != set(drawn_kinds):
        return None          # other kinds of part: the drawing comparison judges them
    if want_kinds != drawn_kinds:
        kinds = sorted(k for k in want_kinds if want_kinds[k] != drawn_kinds[k])
        return (", ".join(f"{drawn_kinds[k]} {k}(s)" for k in kinds),
                ", ".join(f"{want_kinds[k]} {k}(s)" for k in kinds))
    for kind, key in COUNTED.items():
        a = sorted(p.value for p in want if p.kind == kind)
        b = sorted(p.value for p in drawn if p.kind == kind)
        if a != b:
            return (f"{kind} {key} {', '.join(map(str, b))}", f"{kind} {key} {', '.join(map(str, a))}")
    return None


def _identity(leaf):
    return (leaf.kind, leaf.value) if leaf.kind == "text" else leaf.kind


def _centres(program):
    """Each primitive occurrence's identity and its centre, in the drawing's own frame (centred,
    its larger half-extent 1)."""
    strokes, labels, leaves = draw_parts(program)
    pts = np.concatenate(strokes)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    half = max(float((hi - lo).max()) / 2.0, 1e-12)
    out = []
    for i, leaf in enumerate(leaves):
        mine = np.concatenate([st for st, l in zip(strokes, labels) if l == i])
        out.append((_identity(leaf), ((mine.min(axis=0) + mine.max(axis=0)) / 2.0 - (lo + hi) / 2.0) / half))
    return out


PLACE_TOLERANCE = 0.1    # of the drawing's half-size: centres this close are one place


def _misplaced(expected, program):
    """Where both draw the same parts (by kind) but a part of the expected reading has a part of
    another kind nearest to its place in the program's drawing (a square left of a circle for 'a
    square to the right of a circle'): (that part, what lies there), else None."""
    want, drawn = _centres(expected), _centres(program)
    if len(want) < 2 or Counter(w for w, _ in want) != Counter(d for d, _ in drawn):
        return None
    for ident, centre in want:
        dist = [float(np.linalg.norm(c - centre)) for _, c in drawn]
        # Parts about as near (an inner and an outer one share a centre) are all candidates.
        near = [d for d, x in zip(drawn, dist) if x <= min(dist) + PLACE_TOLERANCE]
        if all(d[0] != ident for d in near):
            return ident, near[0][0]
    return None


def check_answers_prompt(prompt, program):
    """Raises LLMReplyError when the program writes a character the prompt does not name (the
    model copied an example, e.g. 'letter A' for 'a dog'), or, where the built-in parser reads the
    prompt, when the program shares no primitive with that reading (a circle for 'two stars'),
    draws the same kinds of part but a different number of them, or polygons or stars with other
    numbers of sides or points (3 circles for 'four circles in a row', a hexagon for 'a heptagon';
    a number the reading takes by default counts too: a star has 5 points), or draws something
    else than that reading (its drawing lies more than DRAWING_TOLERANCE from the built-in's: an
    upright heart for 'an upside-down heart'). A prompt the built-in cannot read is not compared."""
    allowed = prompt_characters(prompt)
    for text in texts(program.shape):
        extra = sorted(set(text.upper()) - allowed - {" "})
        if extra:
            raise LLMReplyError(f"the shape program writes {text!r}, but {prompt!r} names no "
                                f"{' '.join(extra)}: it does not answer the prompt")
    try:
        expected = parse_shape_prompt(prompt)
    except SynthesisError:
        return program      # nothing to compare with: the built-in cannot read the prompt
    want, drawn = set(primitives(expected.shape)), set(primitives(program.shape))
    if not want & drawn:
        # The built-in reading of the prompt shares no primitive with the program (a circle
        # for "the word GO"): the small model copied an example.
        raise LLMReplyError(f"the shape program draws {', '.join(sorted(drawn))}, but {prompt!r} asks for "
                            f"{', '.join(sorted(want))} (e.g. {json.dumps(node_to_json(expected.shape))}): "
                            f"it does not answer the prompt")
    miscounted = _miscounted(expected.shape, program.shape)
    if miscounted:
        raise LLMReplyError(f"the shape program draws {json.dumps(node_to_json(program.shape))} ({miscounted[0]}), "
                            f"but {prompt!r} reads as {json.dumps(node_to_json(expected.shape))} ({miscounted[1]}; "
                            f"the builtin backend draws that): it does not answer the prompt")
    misplaced = _misplaced(expected, program)
    if misplaced:
        raise LLMReplyError(f"the shape program draws {json.dumps(node_to_json(program.shape))}, but {prompt!r} "
                            f"reads as {json.dumps(node_to_json(expected.shape))} (the builtin backend draws "
                            f"that): where that has the {_name(misplaced[0])}, the program has the "
                            f"{_name(misplaced[1])}, so it does not answer the prompt")
    try:
        drawn_strokes = image_strokes(program)
    except SynthesisError:
        return program      # undrawable: request_program says so
    distance = outline_distance(drawn_strokes, image_strokes(expected))
    if distance > DRAWING_TOLERANCE:
        raise LLMReplyError(f"the shape program draws {json.dumps(node_to_json(program.shape))}, but {prompt!r} "
                            f"reads as {json.dumps(node_to_json(expected.shape))} (the builtin backend draws "
                            f"that): the drawings differ by {distance:.3f} of the shape's size (at most "
                            f"{DRAWING_TOLERANCE} allowed), so it does not answer the prompt")
    return program


def _name(identity):
    return f"text {identity[1]!r}" if isinstance(identity, tuple) else identity


# ---------------------------------------------------------------- the request

def request_program(shape, client, structured="auto", max_tokens=None):
    """Asks the LLM for the program of `shape`; one re-ask after a bad or off-prompt reply.

    client: anything with complete(messages, grammar=None, json_schema=None, max_tokens=None) -> str.
    structured: 'auto' (grammar where the server takes one, else the JSON schema), 'grammar',
    'json_schema' or 'none'. max_tokens: the reply bound (default PROGRAM_MAX_TOKENS)."""
    def read(reply):
        program = check_answers_prompt(shape, parse_program(reply))
        try:   # a program that draws nothing usable fails here, inside the re-ask
            strokes = image_strokes(program)
        except SynthesisError as exc:
            raise LLMReplyError(f"the shape program cannot be drawn: {exc}") from None
        if sum(len(s) for s in strokes) < 2 or not np.ptp(np.concatenate(strokes), axis=0).max() > 0:
            raise LLMReplyError("the shape program draws a single point")
        return program

    def re_ask(reply, error):
        return [{"role": "user", "content": f"That program cannot be used: {error}. Answer again for the target "
                 f"shape \"{shape}\" with only a JSON program {{\"target\": ..., \"shape\": ...}} as described."}]
    return ask_twice(client, build_messages(shape), read, re_ask, structured, grammar=PROGRAM_GRAMMAR,
                     json_schema=PROGRAM_SCHEMA, max_tokens=max_tokens or PROGRAM_MAX_TOKENS,
                     gave_up=f"the LLM gave no usable shape program for {shorten(shape)!r}",
                     advice="try a stronger model, the coordinates mode, or the builtin backend")
