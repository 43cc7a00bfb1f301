"""The LLM prompt template (paper IV-C) loaded from an editable YAML file and turned into chat
messages: task definition, content rules, unwanted behaviours, few-shot examples, completion."""
import functools
import json
import os

import yaml

from .errors import SynthesisError
from .image_frame import IMAGE_SIZE

DEFAULT_TEMPLATE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "prompt_template.yaml")
REQUIRED_KEYS = ("task_definition", "content_rules", "unwanted_behaviours", "few_shot_intro",
                 "example_format", "completion", "completion_with_boxes", "retry", "examples")

# Structured output for exactly k boxes: an object with one list of [x, y] pairs (OpenAI's
# json_schema needs an object at the top), and a llama.cpp GBNF grammar for a bare list of
# integer pairs inside the image frame. Without the count the grammar allowed an unbounded list, and a
# small model wrote pairs until the timeout.
TOKENS_PER_BOX = 14      # "[123, 456], " is 11-12 tokens where digits are single tokens (Gemma)
TOKENS_OVERHEAD = 32


def boxes_json_schema(k):
    return {"type": "object",
            "properties": {"boxes": {"type": "array", "minItems": int(k), "maxItems": int(k),
                                     "items": {"type": "array", "minItems": 2, "maxItems": 2,
                                               "items": {"type": "number", "minimum": 0,
                                                         "maximum": IMAGE_SIZE}}}},
            "required": ["boxes"], "additionalProperties": False}


def integers_up_to(n):
    """GBNF alternatives that match the decimal integers 0..n (no leading zeros): for 512,
    [0-9] | [1-9] [0-9] | [1-4] [0-9] [0-9] | "50" [0-9] | "51" [0-2]."""
    digits = str(int(n))
    if len(digits) == 1:
        return f"[0-{digits}]"
    alts = ["[0-9]"] + [" ".join(["[1-9]"] + ["[0-9]"] * (w - 1)) for w in range(2, len(digits))]
    for i, d in enumerate(digits):
        last = i == len(digits) - 1
        low, high = (1 if i == 0 else 0), (int(d) if last else int(d) - 1)
        if high < low:
            continue
        prefix = digits[:i] + (str(low) if high == low else "")
        parts = ([f'"{prefix}"'] if prefix else []) + ([f"[{low}-{high}]"] if high > low else [])
        alts.append(" ".join(parts + ["[0-9]"] * (len(digits) - 1 - i)))
    return " | ".join(alts)


def boxes_grammar(k):
    more = f' (ws "," ws pair){{{int(k) - 1}}}' if int(k) > 1 else ""
    return (f'root ::= "[" ws pair{more} ws "]"\n'
            'pair ::= "[" ws int ws "," ws int ws "]"\n'
            f'int ::= {integers_up_to(IMAGE_SIZE)}\n'
            'ws ::= [ \\t\\n]?\n')


def boxes_token_bound(k):
    """Tokens enough for k pairs in either structured form (the reply bound of coordinate mode)."""
    return TOKENS_PER_BOX * int(k) + TOKENS_OVERHEAD


@functools.lru_cache(maxsize=8)
def _load(path):
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except OSError as exc:
        raise SynthesisError(f"cannot read the prompt template {path}: {exc}") from None
    except yaml.YAMLError as exc:
        raise SynthesisError(f"the prompt template {path} is not valid YAML: {exc}") from None
    missing = [k for k in REQUIRED_KEYS if not isinstance(data, dict) or k not in data]
    if missing:
        raise SynthesisError(f"the prompt template {path} lacks {', '.join(missing)}")
    return data


def load_template(path=None):
    return _load(os.path.abspath(path or DEFAULT_TEMPLATE))


def system_prompt(template):
    examples = "\n\n".join(
        template["example_format"].format(shape=e["shape"], boxes=e["boxes"],
                                          output=json.dumps(e["output"]))
        for e in template["examples"])
    return "\n\n".join([template["task_definition"].strip(), template["content_rules"].strip(),
                        template["unwanted_behaviours"].strip(),
                        template["few_shot_intro"].strip() + "\n\n" + examples])


def build_messages(shape, boxes=None, template=None):
    """Chat messages asking for the box centres of `shape` (optionally exactly `boxes` of them)."""
    template = template or load_template()
    if boxes:
        user = template["completion_with_boxes"].format(shape=shape, boxes=int(boxes))
    else:
        user = template["completion"].format(shape=shape)
    return [{"role": "system", "content": system_prompt(template)}, {"role": "user", "content": user}]


def retry_message(template, shape, error):
    return {"role": "user", "content": template["retry"].strip().format(shape=shape, error=error)}
