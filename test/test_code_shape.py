"""The shape of the code that the structure issue set as targets: no function in src/ longer than 80
lines, and the trainer's loop (lgpf_policy.train.train) nested at most 4 blocks deep, as CleanRL's is."""
from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
MAX_LINES = 80
BLOCKS = (ast.With, ast.AsyncWith, ast.Try, ast.While, ast.For, ast.AsyncFor, ast.If, ast.Match)


def functions(tree):
    return [n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))]


def depth(node, level=0) -> int:
    """How many blocks (with, try, while, for, if, match) deep the deepest statement of node stands."""
    deepest = level
    for child in ast.iter_child_nodes(node):
        if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda)):
            continue   # a nested definition is its own function
        inner = level + 1 if isinstance(child, BLOCKS) and not _is_elif(node, child) else level
        deepest = max(deepest, depth(child, inner))
    return deepest


def _is_elif(parent, child) -> bool:
    return isinstance(parent, ast.If) and isinstance(child, ast.If) and parent.orelse == [child]


def test_no_function_in_src_is_longer_than_80_lines():
    long = [f"{p.relative_to(SRC)}:{f.lineno} {f.name} ({f.end_lineno - f.lineno + 1} lines)"
            for p in sorted(SRC.rglob("*.py")) for f in functions(ast.parse(p.read_text()))
            if f.end_lineno - f.lineno + 1 > MAX_LINES]
    assert not long, "functions over 80 lines: " + ", ".join(long)


def test_the_training_loop_is_nested_at_most_4_deep():
    tree = ast.parse((SRC / "lgpf_policy" / "lgpf_policy" / "train.py").read_text())
    train, = [f for f in functions(tree) if f.name == "train"]
    assert depth(train) <= 4


def test_depth_counts_blocks_and_not_elif():
    flat = ast.parse("def f():\n    if a:\n        pass\n    elif b:\n        pass\n").body[0]
    deep = ast.parse("def f():\n    with a:\n        try:\n            while b:\n                if c:\n"
                     "                    for d in e:\n                        pass\n        finally:\n"
                     "            pass\n").body[0]
    assert depth(flat) == 1 and depth(deep) == 5
