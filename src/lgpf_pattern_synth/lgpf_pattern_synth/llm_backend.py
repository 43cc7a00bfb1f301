"""The LLM backend: prompt -> chat -> parsed, validated box centres, asking again once when a
reply is unusable."""
from .errors import LLMReplyError
from .llm_client import complete_structured
from .parser import parse_reply
from .prompt_template import (BOXES_GRAMMAR, BOXES_JSON_SCHEMA, build_messages, load_template,
                              retry_message)
from .synthesis import shorten


def request_points(shape, client, boxes=None, structured="auto", template_path=None):
    """Box centres [N, 2] (512x512 image, y down) for the shape description, from the LLM.

    client: anything with complete(messages, grammar=None, json_schema=None) -> str.
    """
    template = load_template(template_path)
    messages = build_messages(shape, boxes, template)
    extra = {"json_schema": BOXES_JSON_SCHEMA} if structured == "json_schema" else (
        {"grammar": BOXES_GRAMMAR} if structured == "grammar" else {})
    if structured == "auto":
        def ask(msgs):
            return complete_structured(client, msgs, grammar=BOXES_GRAMMAR, json_schema=BOXES_JSON_SCHEMA)
    else:
        def ask(msgs):
            return client.complete(msgs, **extra)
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
