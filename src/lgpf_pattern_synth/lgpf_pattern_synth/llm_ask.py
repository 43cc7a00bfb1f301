"""Asking an LLM through any chat client (complete(messages, grammar=None, json_schema=None,
max_tokens=None) -> str, e.g. llm_client.OpenAIChatClient): which structured output a request
carries (`ask`), and the one ask-then-re-ask loop both LLM modes use (`ask_twice`)."""
from .errors import LLMReplyError


def ask(client, messages, structured, grammar=None, json_schema=None, max_tokens=None):
    """client.complete with the structured output `structured` asks for: 'auto' (the grammar,
    else the JSON schema, else plain, whichever the server takes: the client probes once and
    remembers), 'grammar', 'json_schema' or 'none'."""
    extra = {"auto": {"grammar": grammar, "json_schema": json_schema}, "grammar": {"grammar": grammar},
             "json_schema": {"json_schema": json_schema}}.get(structured, {})
    return client.complete(messages, max_tokens=max_tokens, **extra)


def ask_twice(client, messages, read, re_ask, structured, grammar=None, json_schema=None, max_tokens=None,
              gave_up="the LLM gave no usable reply", advice=""):
    """read(reply) for the reply to messages (ask); where read raises LLMReplyError, asks once more
    with messages + re_ask(reply, error) (the turns that say what was wrong) and reads that reply.
    A second unusable reply raises LLMReplyError: gave_up, both errors, then advice."""
    reply = ask(client, messages, structured, grammar, json_schema, max_tokens)
    try:
        return read(reply)
    except LLMReplyError as exc:
        first = exc
    reply = ask(client, messages + re_ask(reply, first), structured, grammar, json_schema, max_tokens)
    try:
        return read(reply)
    except LLMReplyError as second:
        raise LLMReplyError(f"{gave_up} in two tries (first: {first}; then: {second})"
                            + (f" — {advice}" if advice else "")) from None
