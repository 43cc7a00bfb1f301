"""lgpf-synth: text -> K goal coordinates in world units, printed or as JSON, with a picture."""
import argparse
import json
import os
import sys

from .config import LLM_MODES, STRUCTURED_MODES, SynthConfig
from .errors import SynthesisError


def build_parser():
    p = argparse.ArgumentParser(
        prog="lgpf-synth",
        description="Turn a shape description into goal coordinates for K robots "
                    "(e.g. lgpf-synth \"the letter R\" --robots 20 --png r.png). "
                    "Chains ('a circle, then a square') give one goal set per shape.")
    p.add_argument("prompt", help="shape description, e.g. 'the letter R', 'a five-pointed star'")
    p.add_argument("--robots", "-k", type=int, required=True, help="number of robots K (goals per shape)")
    p.add_argument("--backend", choices=("builtin", "openai"), default="builtin",
                   help="builtin: offline shapes, letters, digits, words; openai: any OpenAI-compatible server")
    p.add_argument("--png", metavar="FILE", help="write the box picture and the K goals in world units")
    p.add_argument("--json", action="store_true", help='print {"goals": [[x, y], ...], "prompt": ..., "backend": ...}')
    p.add_argument("--half-width", type=float, default=3.0, help="arena half-width, world units (default 3.0)")
    p.add_argument("--radius", type=float, default=0.15, help="robot radius R (goals >= 3R apart; default 0.15)")
    p.add_argument("--base-url", default=os.environ.get("LGPF_LLM_BASE_URL", SynthConfig.base_url),
                   help="chat-completions server up to /v1 (default $LGPF_LLM_BASE_URL or %(default)s)")
    p.add_argument("--model", default=os.environ.get("LGPF_LLM_MODEL", SynthConfig.model),
                   help="model name (default $LGPF_LLM_MODEL or %(default)s)")
    p.add_argument("--api-key-env", default=SynthConfig.api_key_env,
                   help="environment variable with the API key (default %(default)s)")
    p.add_argument("--temperature", type=float, default=SynthConfig.temperature)
    p.add_argument("--timeout", type=float, default=SynthConfig.timeout, help="seconds per LLM request")
    p.add_argument("--boxes", type=int, default=None,
                   help="number of boxes to ask the LLM for (coordinates mode; default K: the grammar "
                        "and the schema allow exactly that many)")
    p.add_argument("--structured", choices=STRUCTURED_MODES, default=SynthConfig.structured,
                   help="structured output to request from the LLM server (default auto: the grammar "
                        "where the server takes one, e.g. lgpf-llm-serve; on HTTP 400 or 422, e.g. OpenAI, "
                        "the JSON schema; then plain; remembered per server in a cache file)")
    p.add_argument("--llm-mode", choices=LLM_MODES, default=SynthConfig.llm_mode,
                   help="coordinates: the LLM lists box centres (the paper); program: it writes a "
                        "program of the shape language (primitives, transforms, composition)")
    p.add_argument("--max-tokens", type=int, default=None,
                   help="cap on the LLM reply length in tokens (default: enough for the boxes asked "
                        "for, 14 per box + 32; a program: 400)")
    p.add_argument("--template", default=None, help="prompt template YAML (default: the packaged one)")
    return p


def _png_paths(path, count):
    if count == 1:
        return [path]
    root, ext = os.path.splitext(path)
    return [f"{root}_{i + 1}{ext or '.png'}" for i in range(count)]


def tolerant_streams():
    """stdout and stderr write what their encoding lacks as escapes (a prompt with "É" under
    LANG=C), instead of raising UnicodeEncodeError after the work is done."""
    for stream in (sys.stdout, sys.stderr):
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="backslashreplace")


def _coordinate(value):
    # repr round-trips the float: 4 decimals could print two goals 0.4499 apart, under 3 R.
    return repr(float(value) + 0.0)


def run_command(prog, body, argv=None):
    """body(argv) of the command prog, with tolerant_streams, and Ctrl-C as 'prog: interrupted'
    and exit status 130."""
    tolerant_streams()
    try:
        return body(argv)
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130


def main(argv=None):
    return run_command("lgpf-synth", _main, argv)


def _main(argv):
    args = build_parser().parse_args(argv)
    try:
        cfg = SynthConfig(robots=args.robots, half_width=args.half_width, radius=args.radius,
                          backend=args.backend, base_url=args.base_url, model=args.model,
                          api_key_env=args.api_key_env, temperature=args.temperature,
                          timeout=args.timeout, boxes=args.boxes, structured=args.structured,
                          llm_mode=args.llm_mode, max_tokens=args.max_tokens,
                          template=args.template)
    except ValueError as exc:
        print(f"lgpf-synth: {exc}", file=sys.stderr)
        return 2
    from .synthesis import synthesize_chain_detailed
    try:
        results = synthesize_chain_detailed(args.prompt, cfg)
    except SynthesisError as exc:
        print(f"lgpf-synth: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    if args.png:
        from .picture import write_png
        for path, result in zip(_png_paths(args.png, len(results)), results):
            write_png(path, result, cfg.half_width, cfg.radius)
    if args.json:
        # Full precision (json writes floats round-trip): rounding could break the spacing.
        out = {"goals": (results[0].goals + 0.0).tolist(), "prompt": args.prompt, "backend": cfg.backend}
        if len(results) > 1:
            # A chain: "goals" is the first shape's set, "chain" every set in order.
            out["chain"] = [{"prompt": r.prompt, "goals": (r.goals + 0.0).tolist()} for r in results]
        print(json.dumps(out))
    else:
        for result in results:
            print(f"# {result.prompt} ({result.backend}, {len(result.goals)} goals, world units)")
            for x, y in result.goals:
                print(f"{_coordinate(x)} {_coordinate(y)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
