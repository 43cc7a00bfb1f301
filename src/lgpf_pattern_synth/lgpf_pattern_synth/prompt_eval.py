"""Held-out prompt evaluation (`lgpf-synth-eval --prompts`): every prompt of a list (the packaged
sets: held-out, data/eval_prompts.yaml; relations, data/eval_prompts_relations.yaml: where things
go, counts, everyday objects) through one backend, each answer judged against what the prompt asks
for (an object's reference is its definition in the object library), with a contact sheet of every
drawing (--png) and a one-file HTML report beside it:

    right      drawn, and it reads as the letter/digit (letter score >= LETTER_RIGHT) or its Chamfer
               distance to the reference drawn with the shape language is at most CHAMFER_SLACK
               times that of the reference's own K goals (K points can only come so close to an
               outline) and at most CHAMFER_FLOOR more
    wrong      drawn, but not that: wrong without an error, the failure that misleads
    refused    a SynthesisError that says why (unknown shape, unusable reply, does not fit)
    no server  the LLM could not be reached
    unjudged   drawn where there is no reference (a prompt the built-in cannot draw)
"""
import json
import os
import sys
import time

import yaml

from .errors import LLMConnectionError, SynthesisError
from .eval_rows import eval_rows
from .quality.fidelity import fidelity
from .quality.letters import LetterRecognizer, OCRUnavailable
from .quality.render import box_image, fit_to_image
from .shape_language import Primitive, Program, from_json, image_strokes, node_to_json
from .synthesis import llm_client, program_result, synthesize_detailed

_DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")
HELD_OUT = os.path.join(_DATA, "eval_prompts.yaml")
PROMPT_SETS = {"held-out": HELD_OUT, "relations": os.path.join(_DATA, "eval_prompts_relations.yaml")}
LETTER_RIGHT = 0.5      # the intended symbol is the likeliest reading, or close to it
# Chamfer distances are fractions of the shape's size; K goals only come so close to the reference,
# a neighbouring shape lies farther (the distances: the package README, held-out prompts).
CHAMFER_SLACK = 1.2
CHAMFER_FLOOR = 0.005
STATUSES = ("right", "wrong", "refused", "no server", "unjudged")


def load_prompts(path=None):
    """[{"prompt", "kind": text|shape|none, "text" | "reference" (a Program) | "why"}] from the YAML
    (a packaged set's name or a file); an object entry is a shape whose reference is the object."""
    path = PROMPT_SETS.get(path, path) if path else HELD_OUT
    with open(path) as f:
        data = yaml.safe_load(f)
    if not isinstance(data, list) or not data:
        raise ValueError(f"{path}: expected a list of prompts")
    out = []
    for i, item in enumerate(data):
        if not isinstance(item, dict) or "prompt" not in item:
            raise ValueError(f"{path}: entry {i + 1} has no prompt")
        if "text" in item:
            out.append({"prompt": item["prompt"], "kind": "text", "text": str(item["text"])})
        elif "shape" in item:
            out.append({"prompt": item["prompt"], "kind": "shape",
                        "reference": from_json({"shape": item["shape"]})})
        elif "object" in item:
            out.append({"prompt": item["prompt"], "kind": "shape", "object": str(item["object"]),
                        "reference": from_json({"shape": {"object": str(item["object"])}})})
        elif "none" in item:
            out.append({"prompt": item["prompt"], "kind": "none", "why": item["none"]})
        else:
            raise ValueError(f"{path}: entry {i + 1} ({item['prompt']!r}) says neither text, shape, object nor none")
    return out


def reference_strokes(entry):
    if entry["kind"] == "shape":
        return image_strokes(entry["reference"])
    if entry["kind"] == "text":
        return image_strokes(Primitive("text", entry["text"]))
    return None


def reference_program(entry):
    return entry["reference"] if entry["kind"] == "shape" else Program(Primitive("text", entry["text"]))


def chamfer_limit(entry, cfg):
    """The largest Chamfer distance judged right: CHAMFER_SLACK times the reference's own K goals'."""
    own = program_result(entry["prompt"], reference_program(entry), cfg, "reference").goals
    return CHAMFER_SLACK * fidelity(own, reference_strokes(entry)).chamfer + CHAMFER_FLOOR


def judge(entry, goals, recognizer, cfg):
    """(status, scores) of goals drawn for the entry with cfg (its K)."""
    scores = {}
    reference = reference_strokes(entry)
    if reference is not None:
        scores.update(fidelity(goals, reference).as_dict())
    if entry["kind"] == "none":
        return "unjudged", scores
    if entry["kind"] == "text" and len(entry["text"]) == 1 and recognizer is not None:
        scores["letter"] = recognizer.score(goals, entry["text"])
        return ("right" if scores["letter"] >= LETTER_RIGHT else "wrong"), scores
    try:
        limit = chamfer_limit(entry, cfg)
    except SynthesisError:     # the reference itself does not fit K: judge by the floor alone
        limit = CHAMFER_FLOOR * 8
    return ("right" if scores["chamfer"] <= limit else "wrong"), scores


def run_prompts(cfg, entries, recognizer, log, client=None):
    """One row per prompt: prompt, status, scores, seconds, error (the first line)."""
    rows = []
    for entry in entries:
        t0 = time.monotonic()
        row = {"prompt": entry["prompt"], "kind": entry["kind"], "scores": {}, "error": "", "drawn": "",
               "goals": None}
        try:
            result = synthesize_detailed(entry["prompt"], cfg, client)
            goals = result.goals
        except LLMConnectionError as exc:
            row["status"], row["error"] = "no server", f"{type(exc).__name__}: {exc}"
        except SynthesisError as exc:
            row["status"], row["error"] = "refused", f"{type(exc).__name__}: {exc}"
        else:
            row["status"], row["scores"] = judge(entry, goals, recognizer, cfg)
            row["goals"] = goals
            if result.program is not None:   # what was drawn, to see why it is wrong
                row["drawn"] = json.dumps(node_to_json(result.program.shape))
        row["seconds"] = time.monotonic() - t0
        log(f"  {entry['prompt']!r}: {row['status']} ({row['seconds']:.1f} s)")
        rows.append(row)
    return rows


def summary(rows):
    """Shares of each status, and the mean letter score and coverage where measured."""
    n = len(rows)
    out = {"prompts": n, **{s: sum(r["status"] == s for r in rows) / n for s in STATUSES}}
    for metric in ("letter", "coverage", "chamfer"):
        values = [r["scores"][metric] for r in rows if metric in r["scores"]]
        if values:
            out[metric] = sum(values) / len(values)
    out["seconds"] = sum(r["seconds"] for r in rows) / n
    return out


def format_rows(name, k, rows):
    lines = [f"{name}, K = {k}: per prompt (letter: recognizer score of the intended letter/digit; "
             f"chamfer and coverage against the reference)",
             f"{'prompt':<34}{'status':<11}{'letter':>8}{'chamfer':>9}{'coverage':>10}{'s':>7}  error, or the program drawn"]
    for r in rows:
        sc = r["scores"]
        cells = [f"{sc[m]:.3f}" if m in sc else "-" for m in ("letter", "chamfer", "coverage")]
        error = (r["error"].split(";")[0] or r.get("drawn", ""))[:90]
        lines.append(f"{r['prompt'][:33]:<34}{r['status']:<11}{cells[0]:>8}{cells[1]:>9}{cells[2]:>10}"
                     f"{r['seconds']:>7.1f}  {error}")
    return lines


def format_summary(name, k, s):
    shares = ", ".join(f"{st} {s[st]:.0%}" for st in STATUSES)
    extra = "".join(f", mean {m} {s[m]:.3f}" for m in ("letter", "coverage") if m in s)
    return f"{name}, K = {k}, {s['prompts']} prompts: {shares}{extra}, {s['seconds']:.1f} s per prompt"


def run_prompt_list(args, backends, modes, base_url, model, log):
    """lgpf-synth-eval --prompts: every backend row and K over the list; prints the per-prompt
    tables and the summary lines (or JSON). Returns the exit status."""
    try:
        entries = load_prompts(args.prompts)
    except (OSError, ValueError, yaml.YAMLError) as exc:
        print(f"lgpf-synth-eval: {exc}", file=sys.stderr)
        return 2
    try:
        recognizer = LetterRecognizer()
    except OCRUnavailable as exc:
        recognizer = None
        log(f"letter score skipped: {exc}")
    results, summaries = {}, []
    for k, name, cfg in eval_rows(args, backends, modes, base_url, model):
        if cfg is None:
            return 2
        subset = entries if cfg.backend == "builtin" or not args.llm_limit else entries[:args.llm_limit]
        log(f"K = {k}, {name}: {len(subset)} prompts")
        if cfg.backend == "builtin":
            rows = run_prompts(cfg, subset, recognizer, log)
        else:
            with llm_client(cfg) as client:
                rows = run_prompts(cfg, subset, recognizer, log, client)
        results[f"{name}, K = {k}"] = {"rows": rows, "summary": summary(rows)}
        summaries.append(format_summary(name, k, summary(rows)))
        if not args.json:   # each row's table as soon as it is done: LLM rows take long
            print("\n".join(format_rows(name, k, rows) + [""]), flush=True)
    pictures = write_contact_sheet(args.png, results) if args.png else None
    html = args.html if args.html is not None else (os.path.splitext(args.png)[0] + ".html" if args.png else "")
    if html:
        html = str(write_prompt_report(html, args.prompts, results, summaries, pictures))
    for r in results.values():
        for row in r["rows"]:
            row.pop("goals", None)
    if args.json:
        print(json.dumps(results))
    else:
        print("\n".join(summaries))
        for path in (pictures, html):
            if path:
                print(f"report: {path}")
    return 0


def write_contact_sheet(path, results, tile=132, columns=6):
    """Every prompt's drawing for every row (backend and K): one tile each, its prompt and status
    under it (a refusal's tile grey, with the first words of its reason)."""
    from PIL import Image, ImageDraw
    cells = [(name, row) for name, r in results.items() for row in r["rows"]]
    label = 30
    n_rows = -(-len(cells) // columns)
    img = Image.new("RGB", (columns * tile, n_rows * (tile + label)), "white")
    draw = ImageDraw.Draw(img)
    for i, (name, row) in enumerate(cells):
        x, y = (i % columns) * tile, (i // columns) * (tile + label)
        if row.get("goals") is not None:
            img.paste(box_image(fit_to_image(row["goals"], flip_y=True)).resize((tile - 4, tile - 4)), (x + 2, y + 2))
        else:
            draw.rectangle([x + 2, y + 2, x + tile - 3, y + tile - 3], fill=(225, 225, 225))
            words = row["error"].split(": ", 1)[-1]
            for j in range(5):
                draw.text((x + 6, y + 10 + 14 * j), words[j * 20:(j + 1) * 20], fill="black")
        colour = {"right": "darkgreen", "wrong": "red"}.get(row["status"], "black")
        draw.text((x + 4, y + tile), row["prompt"][:22], fill="black")
        draw.text((x + 4, y + tile + 13), f"{row['status']}, {name.split(', ')[-1]}"[:22], fill=colour)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    img.save(path)
    return path


def write_prompt_report(path, prompt_set, results, summaries, picture):
    """The per-prompt tables, the summary lines and the contact sheet in one HTML file."""
    from pathlib import Path
    from lgpf_ros.html_report import Picture, Section, Table, write_report
    sections = []
    for name, r in results.items():
        rows = [[row["prompt"], row["status"]] + [f"{row['scores'][m]:.3f}" if m in row["scores"] else "–"
                                                  for m in ("letter", "chamfer", "coverage")]
                + [(row["error"] or row["drawn"])[:160]] for row in r["rows"]]
        sections.append(Section(name, tables=[Table(["prompt", "status", "letter", "chamfer", "coverage",
                                                     "error, or the program drawn"], rows)]))
    if picture:
        sections.append(Section("Every drawing", pictures=[Picture(Path(picture), "each prompt at each K: "
                                                                    "the goals as the paper's boxes")]))
    return write_report(path, f"lgpf-synth-eval --prompts {prompt_set}", sections, intro=list(summaries))
