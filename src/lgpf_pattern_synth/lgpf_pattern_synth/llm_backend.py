"""The LLM backend's coordinate mode (the paper's): prompt -> chat -> parsed, validated box
centres, asking again once when a reply is unusable."""
from .errors import shorten
from .llm_ask import ask_twice
from .parser import MIN_POINTS, parse_reply
from .prompt_template import (boxes_grammar, boxes_json_schema, boxes_token_bound, build_messages,
                              load_template, retry_message)


def request_points(shape, client, boxes, structured="auto", template_path=None, max_tokens=None):
    """Box centres [N, 2] (the image frame, y down) for the shape description, from the LLM.

    boxes: how many to ask for (the grammar and the schema allow exactly that many, at least
    MIN_POINTS). max_tokens: the reply bound (default: enough for `boxes` pairs, boxes_token_bound).
    client: anything with complete(messages, grammar=None, json_schema=None, max_tokens=None) -> str.
    """
    boxes = max(int(boxes), MIN_POINTS)
    template = load_template(template_path)

    def re_ask(reply, error):
        return [{"role": "assistant", "content": reply}, retry_message(template, shape, error)]
    return ask_twice(client, build_messages(shape, boxes, template), parse_reply, re_ask, structured,
                     grammar=boxes_grammar(boxes), json_schema=boxes_json_schema(boxes),
                     max_tokens=max_tokens or boxes_token_bound(boxes),
                     gave_up=f"the LLM gave no usable coordinates for {shorten(shape)!r}",
                     advice="try a stronger model, a lower temperature, or the builtin backend")
