"""SynthConfig: every setting of text -> goals synthesis, with readable validation."""
import math
from dataclasses import asdict, dataclass, fields
from typing import Optional

BACKENDS = ("builtin", "openai")
STRUCTURED_MODES = ("json_schema", "grammar", "auto", "none")
LLM_MODES = ("coordinates", "program")


@dataclass
class SynthConfig:
    robots: int = 20
    """K: how many goals to produce (one per robot)."""
    half_width: float = 3.0
    """Half the side of the square arena, world units."""
    radius: float = 0.15
    """Robot radius R; goals are at least spacing_radii * R apart."""
    backend: str = "builtin"
    """'builtin' (offline shapes, letters, words) or 'openai' (any OpenAI-compatible server)."""
    margin: float = 0.4
    """A shape's larger side nominally spans +-(half_width - margin) (DESIGN.md)."""
    spacing_radii: float = 3.0
    """Minimum goal spacing in multiples of R."""
    base_url: str = "http://127.0.0.1:8080/v1"
    """Chat-completions server, up to and including /v1."""
    model: str = "gpt-4o-mini"
    """Model name sent to the server."""
    api_key_env: str = "OPENAI_API_KEY"
    """Environment variable holding the API key; unset or empty sends no key (local servers)."""
    temperature: float = 0.2
    timeout: float = 60.0
    """Seconds per HTTP request."""
    retries: int = 2
    """Extra attempts after a connection error, timeout, 429 or 5xx."""
    backoff: float = 1.0
    """Seconds before the first retry; doubles each time."""
    structured: str = "auto"
    """Ask for structured output: 'auto' (the llama.cpp grammar where the server takes one; where
    it answers HTTP 400 or 422 to it, e.g. OpenAI, the JSON schema; then plain; what a server
    refuses is remembered per base URL in a cache file, llm_client.support_cache_path), 'json_schema'
    (OpenAI response_format), 'grammar' (llama.cpp) or 'none'."""
    llm_mode: str = "coordinates"
    """What the LLM answers: 'coordinates' (box centres, the paper) or 'program' (a program of the
    shape language, executed like a built-in shape; shape_program.py)."""
    max_tokens: Optional[int] = None
    """Cap on the length of an LLM reply in tokens (None: derived, enough for `boxes` pairs in
    coordinate mode, prompt_template.boxes_token_bound, or shape_program.PROGRAM_MAX_TOKENS)."""
    boxes: Optional[int] = None
    """Number of boxes to ask the LLM for (the grammar and schema allow exactly that many);
    None: K (robots)."""
    template: Optional[str] = None
    """Path of a prompt template YAML; None uses the packaged data/prompt_template.yaml."""
    max_lanes: int = 3
    """When K goals do not fit along a shape's strokes at the minimum spacing even grown to the
    arena limit, draw the strokes up to this many goals thick (parallel lanes: a bold letter);
    beyond that a closed outline is filled and text drawn in more lanes while legible
    (silhouette.beyond_outline); 1 never thickens nor fills."""
    max_prompt_chars: int = 2000
    """Longest prompt accepted (a whole chain); longer ones fail before any LLM request."""

    def __post_init__(self):
        problems = []
        if not (isinstance(self.robots, int) and self.robots >= 1):
            problems.append(f"robots must be a whole number >= 1, got {self.robots!r}")
        if not self.radius > 0:
            problems.append(f"radius must be > 0, got {self.radius}")
        if not self.half_width > self.margin:
            problems.append(f"half_width ({self.half_width}) must be larger than margin ({self.margin})")
        if not self.half_width > self.radius:
            problems.append(f"half_width ({self.half_width}) must be larger than radius ({self.radius})")
        if self.backend not in BACKENDS:
            problems.append(f"backend must be one of {', '.join(BACKENDS)}, got {self.backend!r}")
        if self.structured not in STRUCTURED_MODES:
            problems.append(f"structured must be one of {', '.join(STRUCTURED_MODES)}, got {self.structured!r}")
        if self.llm_mode not in LLM_MODES:
            problems.append(f"llm_mode must be one of {', '.join(LLM_MODES)}, got {self.llm_mode!r}")
        if self.max_tokens is not None and self.max_tokens < 1:
            problems.append(f"max_tokens must be >= 1 or None, got {self.max_tokens}")
        if not self.timeout > 0:
            problems.append(f"timeout must be > 0 seconds, got {self.timeout}")
        if self.retries < 0 or self.backoff < 0:
            problems.append("retries and backoff must be >= 0")
        if self.spacing_radii < 0:
            problems.append(f"spacing_radii must be >= 0, got {self.spacing_radii}")
        if not (isinstance(self.max_prompt_chars, int) and self.max_prompt_chars >= 1):
            problems.append(f"max_prompt_chars must be a whole number >= 1, got {self.max_prompt_chars!r}")
        if not (isinstance(self.max_lanes, int) and self.max_lanes >= 1):
            problems.append(f"max_lanes must be a whole number >= 1, got {self.max_lanes!r}")
        if self.boxes is not None and self.boxes < 3:
            problems.append(f"boxes must be >= 3 or None, got {self.boxes}")
        if not problems and self.spacing_radii > 0 and self.robots > self.max_goals():
            # disks of diameter `spacing` in the goal square grown by spacing/2: a strict upper bound,
            # so a K that fails here can never be synthesized (shapes fit far fewer)
            s = self.min_spacing
            need = (math.sqrt(self.robots * math.sqrt(3) / 2) * s - s) / 2 + self.radius
            problems.append(f"{self.robots} goals cannot be {s:.2f} apart in an arena of half-width "
                            f"{self.half_width:g}: at most {self.max_goals()} fit even tightly packed — use "
                            f"fewer robots or a larger arena (half_width >= {need:.1f})")
        if problems:
            raise ValueError("invalid SynthConfig: " + "; ".join(problems))

    def max_goals(self):
        """Upper bound on goals min_spacing apart inside the arena (hexagonal packing density)."""
        side, s = 2 * self.arena_limit, self.min_spacing
        return int((side + s) ** 2 * 2 / (math.sqrt(3) * s * s))

    @property
    def min_spacing(self):
        return self.spacing_radii * self.radius

    @property
    def arena_limit(self):
        """Largest |x| or |y| of a goal: a robot standing on it stays inside the arena."""
        return self.half_width - self.radius

    def as_dict(self):
        return asdict(self)

    @classmethod
    def field_names(cls):
        return [f.name for f in fields(cls)]
