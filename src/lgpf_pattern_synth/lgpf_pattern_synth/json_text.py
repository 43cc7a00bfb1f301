"""JSON values inside a model's reply: the reply parsers of both LLM modes (parser.py for box
coordinates, shape_program.py for programs) read their JSON with `json_values`, whatever code
fences, chatter, trailing commas or Python-style tuples and quotes surround or fill it."""
import json
import re

_TRAILING_COMMA = re.compile(r",\s*([\]}])")
_CLOSER = {"[": "]", "{": "}"}


def loads_lenient(span):
    """The JSON value of span, else of span without trailing commas, else with Python tuples and
    single quotes turned into lists and double quotes (which some models write); None if none."""
    for text in (span, _TRAILING_COMMA.sub(r"\1", span)):
        try:
            return json.loads(text)
        except ValueError:
            pass
    try:
        return json.loads(_TRAILING_COMMA.sub(r"\1", span).replace("(", "[").replace(")", "]").replace("'", '"'))
    except ValueError:
        return None


def _balanced_end(text, start, openers):
    """The index of the bracket that closes the one at start (brackets inside double-quoted
    strings do not count), or None when the text ends first."""
    closers = {_CLOSER[o] for o in openers}
    depth, in_str, escaped = 0, False, False
    for i in range(start, len(text)):
        ch = text[i]
        if in_str:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_str = False
        elif ch == '"':
            in_str = True
        elif ch in openers:
            depth += 1
        elif ch in closers:
            depth -= 1
            if depth == 0:
                return i
    return None


def json_values(text, openers="[{"):
    """Every JSON value written in the text, in order: each balanced span that starts with one of
    openers ('[', '{' or both) and loads (loads_lenient). A span that does not load is searched
    for values inside it; one that does is not (its values come as one)."""
    i = 0
    while True:
        starts = [p for p in (text.find(o, i) for o in openers) if p != -1]
        if not starts:
            return
        start = min(starts)
        end = _balanced_end(text, start, openers)
        value = None if end is None else loads_lenient(text[start:end + 1])
        if value is None:
            i = start + 1
            continue
        yield value
        i = end + 1
