"""lgpf-synth-eval: Table II style evaluation of synthesized patterns.

For every shape and backend (the built-in synthesizer; an OpenAI-compatible LLM in the paper's
coordinate mode and in the shape-program mode) it synthesizes K goals N times and scores each
pattern: the paper's CLIP score (with local weights), the offline letter score (letters), and the
geometric fidelity to the built-in outline of the same shape. It prints mean +- std over the
successful samples beside the paper's Table II and writes a PNG grid of the sampled patterns and a
one-file HTML report of both (lgpf_pattern_synth.synth_report).

    lgpf-synth-eval --shapes ellipse E K R Z --samples 20 --backends builtin,openai --local-llm
"""
import argparse
import json
import os
import string
import sys
import time

import numpy as np

from .cli import run_command
from .config import STRUCTURED_MODES, LLM_MODES, SynthConfig
from .errors import SynthesisError, UnknownShape
from .eval_rows import eval_rows
from .phrasing import parse_shape_prompt
from .prompt_eval import run_prompt_list
from .quality.clip_score import ClipScorer, ClipUnavailable
from .quality.fidelity import fidelity
from .quality.letters import LetterRecognizer, OCRUnavailable
from .quality.paper import TABLE_II, TABLE_II_SHAPES, table_ii
from .quality.render import box_image, fit_to_image
from .shape_language import image_strokes
from .synthesis import llm_client, synthesize_detailed

METRICS = ("clip", "clip_all", "letter", "letter_all", "chamfer", "hausdorff", "coverage", "spacing_cv")
METRIC_LABELS = {"clip": "CLIP", "clip_all": "CLIP, all", "letter": "letter", "letter_all": "letter, all",
                 "chamfer": "Chamfer", "hausdorff": "Hausdorff", "coverage": "coverage",
                 "spacing_cv": "spacing CV"}
# "<score>, all": the mean over every sample, a failed one scoring 0 (the others are over the
# successful samples only), so a backend that rarely answers cannot look good on its few answers.
SCORED_ALL = {"clip_all": "clip", "letter_all": "letter"}
LETTER_TARGET = 0.95
SHORT_ERRORS = {"ShapeDoesNotFit": "does not fit", "LLMReplyError": "unusable reply",
                "LLMConnectionError": "no server", "UnknownShape": "unknown shape"}


def shape_prompt(shape):
    """'ellipse' -> 'an ellipse', 'E' -> 'the letter E', '7' -> 'the digit 7'; longer text is
    used as it is."""
    s = shape.strip()
    if len(s) == 1 and s.isalpha():
        return f"the letter {s.upper()}"
    if len(s) == 1 and s.isdigit():
        return f"the digit {s}"
    if " " in s:
        return s
    return f"an {s}" if s[0].lower() in "aeiou" else f"a {s}"


def expand_shapes(shapes):
    out = []
    for s in shapes:
        out.extend(string.ascii_uppercase if s.lower() == "letters" else
                   string.digits if s.lower() == "digits" else [s])
    return out


def reference_strokes(prompt):
    """The built-in outline of the prompt's shape, or None when there is none."""
    try:
        return image_strokes(parse_shape_prompt(prompt))
    except UnknownShape:
        return None


class Scorers:
    """Every metric's scorer, created once; CLIP only where weights are configured."""

    def __init__(self, clip_weights=None):
        try:
            self.clip = ClipScorer(clip_weights)
            self.clip_note = f"CLIP: {self.clip.weights}"
        except ClipUnavailable as exc:
            self.clip, self.clip_note = None, f"CLIP score skipped: {exc}"
        try:
            self.letters = LetterRecognizer()
            self.letters_note = None
        except OCRUnavailable as exc:
            self.letters, self.letters_note = None, f"letter score skipped: {exc}"

    def score(self, goals, shape, prompt, reference, rng):
        out = {}
        if self.clip is not None:
            out["clip"] = self.clip.score(goals, prompt, rng=rng)
        if self.letters is not None and len(shape) == 1 and shape.isalnum() and shape.isascii():
            out["letter"] = self.letters.score(goals, shape)
        if reference is not None:
            out.update(fidelity(goals, reference).as_dict())
        return out


def run_row(name, cfg, shapes, samples, scorers, seed, log):
    """{shape: {"n": N, "ok": n_ok, "errors": [...], "scores": [dict...], "goals": [...]}}; a goals
    entry is the [K, 2] array, or a short reason for a failed sample."""
    client = llm_client(cfg) if cfg.backend != "builtin" else None
    # The built-in synthesizer is deterministic: one sample is all of them.
    n = 1 if cfg.backend == "builtin" else samples
    rows = {}
    for shape in shapes:
        prompt = shape_prompt(shape)
        reference = reference_strokes(prompt)
        entry = {"n": n, "ok": 0, "errors": [], "scores": [], "goals": [], "seconds": 0.0}
        for i in range(n):
            rng = np.random.default_rng([seed, i])
            t0 = time.monotonic()
            try:
                result = synthesize_detailed(prompt, cfg, client)
            except SynthesisError as exc:
                entry["errors"].append(f"{type(exc).__name__}: {exc}")
                entry["goals"].append(SHORT_ERRORS.get(type(exc).__name__, "failed"))
                log(f"  {name} {shape} #{i + 1}: {type(exc).__name__}")
                entry["seconds"] += time.monotonic() - t0
                continue
            entry["seconds"] += time.monotonic() - t0
            entry["ok"] += 1
            entry["goals"].append(result.goals)
            entry["scores"].append(scorers.score(result.goals, shape, prompt, reference, rng))
        log(f"  {name} {shape}: {entry['ok']}/{n} ok, {entry['seconds']:.0f} s")
        rows[shape] = entry
    if client is not None:
        client.close()
    return rows


def summarise(entry):
    out = {"n": entry["n"], "ok": entry["ok"]}
    for m in METRICS:
        if m in SCORED_ALL:
            values = [s[SCORED_ALL[m]] for s in entry["scores"] if SCORED_ALL[m] in s]
            if not values or entry["ok"] == entry["n"]:
                continue     # the same as the plain row
            values += [0.0] * (entry["n"] - entry["ok"])
        else:
            values = [s[m] for s in entry["scores"] if m in s]
        if values:
            out[m] = [float(np.mean(values)), float(np.std(values))]
    if entry["errors"]:
        out["first_error"] = entry["errors"][0][:300]
    return out


def format_long_table(k, shapes, summary):
    """Many shapes: one line per backend and shape, the metrics side by side."""
    width = 16
    metrics = [m for m in METRICS if any(m in per[s] for per in summary.values() for s in shapes)]
    lines = [f"Pattern quality, K = {k} robots (mean +- std over the successful samples)"]
    header = f"{'backend':<22}{'shape':<10}{'ok':>7}" + "".join(f"{METRIC_LABELS[m]:>{width}}" for m in metrics)
    lines += [header, "-" * len(header)]
    for row, per_shape in summary.items():
        for s in shapes:
            e = per_shape[s]
            cells = [("%.3f +- %.3f" % tuple(e[m])) if m in e else "-" for m in metrics]
            lines.append(f"{row:<22}{s:<10}{e['ok']:>3}/{e['n']:<3}" + "".join(f"{c:>{width}}" for c in cells))
    return lines


def format_table(k, shapes, summary, notes):
    width = 16
    if len(shapes) > 8:
        return "\n".join(format_long_table(k, shapes, summary) + [""] + [n for n in notes if n])
    lines = [f"Pattern quality, K = {k} robots (mean +- std over the successful samples; "
             f"', all': over every sample, a failed one scoring 0)"]
    header = f"{'backend':<22}{'metric':<12}" + "".join(f"{s:>{width}}" for s in shapes)
    lines += [header, "-" * len(header)]
    for row, per_shape in summary.items():
        cells = [f"{per_shape[s]['ok']}/{per_shape[s]['n']}" for s in shapes]
        lines.append(f"{row:<22}{'ok':<12}" + "".join(f"{c:>{width}}" for c in cells))
        for m in METRICS:
            if not any(m in per_shape[s] for s in shapes):
                continue
            cells = [("%.3f +- %.3f" % tuple(per_shape[s][m])) if m in per_shape[s] else "-" for s in shapes]
            lines.append(f"{'':<22}{METRIC_LABELS[m]:<12}" + "".join(f"{c:>{width}}" for c in cells))
    lines += ["", "Paper, Table II (CLIP score, mean +- std; GPT-4 etc. with the paper's template):"]
    for model in TABLE_II:
        cells = []
        for s in shapes:
            ref = table_ii(model, s.upper() if len(s) == 1 else s)
            cells.append("%.3f +- %.3f" % ref if ref else "-")
        lines.append(f"{model:<34}" + "".join(f"{c:>{width}}" for c in cells))
    lines += [""] + [n for n in notes if n]
    return "\n".join(lines)


def letter_target_lines(k, summary):
    lines = []
    for (row, per_shape), kind in [(item, kind) for item in summary.items() for kind in ("letters", "digits")]:
        letters = [s for s in per_shape if len(s) == 1 and (s.isalpha() if kind == "letters" else s.isdigit())]
        if not letters:
            continue
        # Failed samples count as 0 here: the target is about what the robots would be given.
        scored = {s: per_shape[s].get("letter_all", per_shape[s].get("letter"))[0]
                  for s in letters if "letter" in per_shape[s]}
        met = [s for s, v in scored.items() if v >= LETTER_TARGET]
        low = ", ".join(f"{s} {v:.3f}" for s, v in sorted(scored.items()) if v < LETTER_TARGET)
        failed = [s for s in letters if s not in scored]
        reasons = sorted({per_shape[s].get("first_error", "failed").split(":")[0] for s in failed})
        text = (f"target letter >= {LETTER_TARGET} ({row}, K = {k}): {len(met)}/{len(letters)} {kind}"
                + (f"; below: {low}" if low else "") + (f"; not synthesized: {' '.join(failed)} ({', '.join(reasons)})" if failed else ""))
        lines.append(text)
    return lines


def write_grid(path, shapes, results_by_k, per_cell=4, tile=112):
    """Rows: backend (and K); columns: shapes; each cell the first `per_cell` samples."""
    from PIL import Image, ImageDraw
    rows = [(k, row) for k, res in results_by_k.items() for row in res]
    per_cell = max(1, min(per_cell, max(len(e["goals"]) for res in results_by_k.values()
                                        for per in res.values() for e in per.values())))
    label_w, head_h, gap = 190, 24, 8
    cell_w = per_cell * tile + gap
    img = Image.new("RGB", (label_w + cell_w * len(shapes), head_h + len(rows) * (tile + gap)), "white")
    draw = ImageDraw.Draw(img)
    for j, s in enumerate(shapes):
        draw.text((label_w + j * cell_w + 4, 6), shape_prompt(s), fill="black")
    for i, (k, row) in enumerate(rows):
        y = head_h + i * (tile + gap)
        draw.text((4, y + tile // 2 - 12), row, fill="black")
        draw.text((4, y + tile // 2 + 2), f"K = {k}", fill="black")
        for j, s in enumerate(shapes):
            entry = results_by_k[k][row][s]
            for c, goals in enumerate(entry["goals"][:per_cell]):
                x = label_w + j * cell_w + c * tile
                if isinstance(goals, str):      # why the sample failed
                    draw.rectangle([x + 2, y + 2, x + tile - 3, y + tile - 3], fill=(225, 225, 225))
                    draw.text((x + 8, y + tile // 2 - 6), goals, fill="black")
                    continue
                thumb = box_image(fit_to_image(goals, flip_y=True)).resize((tile - 4, tile - 4))
                img.paste(thumb, (x + 2, y + 2))
                draw.rectangle([x + 2, y + 2, x + tile - 3, y + tile - 3], outline=(160, 160, 160))
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    img.save(path)
    return path


def build_parser():
    p = argparse.ArgumentParser(prog="lgpf-synth-eval", description=__doc__.split("\n\n")[0])
    p.add_argument("--shapes", nargs="+", default=["ellipse", "E", "K", "R", "Z"],
                   help="shapes: a letter, a digit, a shape name, a phrase, 'letters' for A-Z, 'digits' for 0-9")
    p.add_argument("--samples", type=int, default=20, help="samples per shape and LLM backend")
    p.add_argument("--backends", default="builtin,openai", help="comma list of builtin, openai")
    p.add_argument("--llm-modes", default="coordinates,program",
                   help=f"comma list of {', '.join(LLM_MODES)}: one row each for the openai backend")
    p.add_argument("--robots", "-k", type=int, nargs="+", default=[20], help="K (several: one table each)")
    p.add_argument("--local-llm", action="store_true",
                   help="start the bundled local LLM (lgpf-llm-serve) in this process and use it")
    p.add_argument("--base-url", default=os.environ.get("LGPF_LLM_BASE_URL", SynthConfig.base_url))
    p.add_argument("--model", default=os.environ.get("LGPF_LLM_MODEL", SynthConfig.model))
    p.add_argument("--api-key-env", default=SynthConfig.api_key_env)
    p.add_argument("--structured", choices=STRUCTURED_MODES, default="auto")
    p.add_argument("--temperature", type=float, default=0.7, help="LLM sampling temperature (default 0.7)")
    p.add_argument("--max-tokens", type=int, default=320, help="cap on each LLM reply (default 320)")
    p.add_argument("--timeout", type=float, default=120.0, help="seconds per LLM request")
    p.add_argument("--clip-weights", default=None,
                   help="local transformers CLIP checkpoint directory (default $LGPF_CLIP_WEIGHTS)")
    p.add_argument("--png", default=None, help="picture grid of the samples (default out/synth_eval.png; "
                   "'' for none); with --prompts: the contact sheet, none by default")
    p.add_argument("--html", default=None, help="one-file HTML report: tables, bar charts, the grid "
                   "(default: beside --png as .html; '' for none)")
    p.add_argument("--seed", type=int, default=0, help="seed of the CLIP negatives")
    p.add_argument("--json", action="store_true", help="print the summary as JSON instead of tables")
    p.add_argument("--prompts", nargs="?", const="held-out", default=None, metavar="SET|FILE",
                   help="judge a list of prompts instead of --shapes: a packaged set, held-out "
                        "(data/eval_prompts.yaml, the default) or relations (where things go, counts, "
                        "everyday objects: data/eval_prompts_relations.yaml), or a YAML file like them; "
                        "per prompt right / wrong / refused, letter score, Chamfer distance and coverage, "
                        "and a contact sheet of every drawing at --png with the HTML report beside it")
    p.add_argument("--llm-limit", type=int, default=None, metavar="N",
                   help="with --prompts: only the first N prompts for the LLM rows (the bundled model is slow)")
    return p


def main(argv=None):
    return run_command("lgpf-synth-eval", _main, argv)


def _main(argv):
    args = build_parser().parse_args(argv)
    shapes = expand_shapes(args.shapes)
    backends = [b.strip() for b in args.backends.split(",") if b.strip()]
    modes = [m.strip() for m in args.llm_modes.split(",") if m.strip()]
    bad = [b for b in backends if b not in ("builtin", "openai")] + [m for m in modes if m not in LLM_MODES]
    if bad or args.samples < 1:
        print(f"lgpf-synth-eval: unknown backend or mode {', '.join(bad)}" if bad
              else "lgpf-synth-eval: --samples must be >= 1", file=sys.stderr)
        return 2

    def log(msg):
        print(msg, file=sys.stderr, flush=True)

    server = None
    base_url, model = args.base_url, args.model
    if "openai" in backends and args.local_llm:
        from .llm_serve import LocalLLMError, LocalLLMServer
        try:
            server = LocalLLMServer(port=0, threads=1)
        except LocalLLMError as exc:
            print(f"lgpf-synth-eval: {exc}", file=sys.stderr)
            return 2
        base_url, model = server.base_url, server.model
        log(f"local LLM at {base_url}")
    try:
        if args.prompts:
            return run_prompt_list(args, backends, modes, base_url, model, log)
        scorers = Scorers(args.clip_weights)
        notes = [scorers.clip_note, scorers.letters_note,
                 f"LLM: model {model!r} at {base_url}, temperature {args.temperature}, structured "
                 f"{args.structured}, max_tokens {args.max_tokens}" if "openai" in backends else None,
                 "Scores are of the K goals (the pattern the robots form); builtin is deterministic "
                 "(one sample)."]
        results_by_k = {k: {} for k in args.robots}
        for k, name, cfg in eval_rows(args, backends, modes, base_url, model):
            if cfg is None:
                return 2
            log(f"K = {k}, {name}:")
            results_by_k[k][name] = run_row(name, cfg, shapes, args.samples, scorers, args.seed, log)
        summary_by_k = {k: {row: {s: summarise(e) for s, e in per.items()} for row, per in rows.items()}
                        for k, rows in results_by_k.items()}
        png_path = "out/synth_eval.png" if args.png is None else args.png
        png = write_grid(png_path, shapes, results_by_k) if png_path else None
        html_path = args.html if args.html is not None else (os.path.splitext(png_path)[0] + ".html" if png_path else "")
        if html_path:
            from .synth_report import write_synth_report
            html_path = str(write_synth_report(html_path, shapes, summary_by_k, notes, png, METRIC_LABELS))
    finally:
        if server is not None:
            server.close()
    if args.json:
        print(json.dumps({"shapes": shapes, "samples": args.samples,
                          "results": {str(k): v for k, v in summary_by_k.items()},
                          "paper_table_ii": {"shapes": list(TABLE_II_SHAPES), **TABLE_II},
                          "notes": [n for n in notes if n], "png": png, "html": html_path or None}))
    else:
        for k, summary in summary_by_k.items():
            print(format_table(k, shapes, summary, notes))
            for line in letter_target_lines(k, summary):
                print(line)
            print()
        if png:
            print(f"picture grid: {png}")
        if html_path:
            print(f"report: {html_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
