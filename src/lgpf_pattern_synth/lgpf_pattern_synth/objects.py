"""The object library: everyday objects ("a house", "a sailboat", "a cat's face"), each a short
definition in the shape language itself (shape_language.py, its JSON form), with the words people
use for it. The library is data: data/objects.yaml in the package, and any YAML file of the same
form named by the LGPF_SHAPE_OBJECTS environment variable (several, separated by os.pathsep),
whose entries are added to it (an entry of the same name replaces the packaged one):

    kite:
      words: [kite]                      # what a prompt says; several words are one phrase
      shape: {union: [{draw: polygon, sides: 4, scale: [0.6, 1.0]}, ...]}

A definition may use another object ({"object": "boat"}), not itself; shape_language.named reads
one into a node of the language.
"""
import functools
import os

import yaml

PACKAGED = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "objects.yaml")
ENV = "LGPF_SHAPE_OBJECTS"


def files():
    """The library's files: the packaged one, then those $LGPF_SHAPE_OBJECTS names."""
    extra = [p for p in os.environ.get(ENV, "").split(os.pathsep) if p.strip()]
    return tuple([PACKAGED] + extra)


@functools.lru_cache(maxsize=8)
def library_of(files):
    """{name: {"words": [...], "shape": JSON node}} of the objects in those files (a later entry of
    the same name replaces an earlier one)."""
    entries = {}
    for path in files:
        try:
            with open(path) as f:
                data = yaml.safe_load(f)
        except (OSError, yaml.YAMLError) as exc:
            raise ValueError(f"object library {path}: {exc}") from None
        if not isinstance(data, dict):
            raise ValueError(f"object library {path}: expected a mapping of name -> {{words, shape}}")
        for name, entry in data.items():
            if not (isinstance(entry, dict) and isinstance(entry.get("shape"), dict)):
                raise ValueError(f"object library {path}: {name!r} needs a 'shape' (a node of the language)")
            words = entry.get("words", [name])
            if not (isinstance(words, list) and words and all(isinstance(w, str) and w.strip() for w in words)):
                raise ValueError(f"object library {path}: {name!r} has 'words', a list of phrases")
            entries[str(name)] = {"words": [" ".join(w.lower().split()) for w in words], "shape": entry["shape"]}
    return entries


def library():
    """{name: {"words": [...], "shape": JSON node}} of every object, packaged and added."""
    return library_of(files())


def names():
    return tuple(library())


def words():
    """[(phrase, name)], the longest phrases first (a 'christmas tree' before a 'tree')."""
    pairs = [(w, name) for name, e in library().items() for w in e["words"]]
    return sorted(pairs, key=lambda p: (-len(p[0]), p[0]))
