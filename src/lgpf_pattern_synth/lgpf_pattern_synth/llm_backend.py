"""The LLM backend: prompt -> chat -> parsed, validated box centres, asking again once when a
reply is unusable."""
from .errors import LLMReplyError
from .llm_client import ask as ask_client
from .parser import MIN_POINTS, parse_reply
from .prompt_template import (boxes_grammar, boxes_json_schema, boxes_token_bound, build_messages,
                              load_template, retry_message)
from .synthesis import shorten


def request_points(shape, client, boxes, structured="auto", template_path=None, max_tokens=None):
    """Box centres [N, 2] (512x512 image, y down) for the shape description, from the LLM.

    boxes: how many to ask for (the grammar and the schema allow exactly that many, at least
    MIN_POINTS). max_tokens: the reply bound (default: enough for `boxes` pairs, boxes_token_bound).
    client: anything with complete(messages, grammar=None, json_schema=None, max_tokens=None) -> str.
    """
    boxes = max(int(boxes), MIN_POINTS)
    template = load_template(template_path)
    messages = build_messages(shape, boxes, template)
    bound = max_tokens or boxes_token_bound(boxes)

    def ask(msgs):
        return ask_client(client, msgs, structured, grammar=boxes_grammar(boxes),
                          json_schema=boxes_json_schema(boxes), max_tokens=bound)
    reply = ask(messages)
    try:
        return parse_reply(reply)
    except LLMReplyError as first:
        messages = messages + [{"role": "assistant", "content": reply},
                               retry_message(template, shape, first)]
        second_reply = ask(messages)
        try:
            return parse_reply(second_reply)
        except LLMReplyError as second:
            raise LLMReplyError(
                f"the LLM gave no usable coordinates for {shorten(shape)!r} in two tries (first: {first}; "
                f"then: {second}) — try a stronger model, a lower temperature, or the builtin "
                f"backend") from None
