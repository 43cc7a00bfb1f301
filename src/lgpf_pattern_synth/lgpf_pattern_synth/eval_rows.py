"""The rows of lgpf-synth-eval (both its shape tables and its prompt lists): one SynthConfig for
each K, backend and LLM mode its flags name, in the order the tables print them."""
import sys

from .config import SynthConfig


def eval_config(args, robots: int, backend: str, mode: str, base_url, model) -> SynthConfig | None:
    """The SynthConfig of one row of the evaluation (None, with the reason printed, when the flags make
    none)."""
    try:
        return SynthConfig(robots=robots, backend=backend, base_url=base_url, model=model,
                           api_key_env=args.api_key_env, temperature=args.temperature, timeout=args.timeout,
                           structured=args.structured, llm_mode=mode if backend == "openai" else "coordinates",
                           max_tokens=args.max_tokens, retries=1)
    except ValueError as exc:
        print(f"lgpf-synth-eval: {exc}", file=sys.stderr)
        return None


def eval_rows(args, backends, modes, base_url, model):
    """(k, name, cfg) for every K of args.robots, backend and (for openai) LLM mode: name is
    'builtin' or 'openai:<mode>'; cfg is None where the flags make none (the reason printed)."""
    for k in args.robots:
        for backend in backends:
            for mode in (modes if backend == "openai" else ["-"]):
                name = "builtin" if backend == "builtin" else f"{backend}:{mode}"
                yield k, name, eval_config(args, k, backend, mode, base_url, model)
