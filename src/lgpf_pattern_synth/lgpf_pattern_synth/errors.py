"""Typed synthesis errors: each message says what went wrong and what to do about it, quoting the
prompt as `shorten` shows it."""

PROMPT_SHOWN = 80   # characters of a prompt that logs, errors and /diagnostics show


def shorten(text, limit=PROMPT_SHOWN):
    """text itself when it has at most limit characters, else its first limit characters and how
    long it was: 'the letter R the letter R … (104000 characters)'. For logs and diagnostics."""
    text = str(text)
    if len(text) <= limit:
        return text
    return f"{text[:limit]}… ({len(text)} characters)"


class SynthesisError(Exception):
    """Base class: text could not be turned into a valid goal set."""


class ShapeDoesNotFit(SynthesisError):
    """K robots cannot be placed on the shape at the minimum spacing inside the arena."""

    def __init__(self, message, largest_k=None):
        super().__init__(message)
        self.largest_k = largest_k


class UnknownShape(SynthesisError):
    """The built-in synthesizer has no shape for the prompt."""


class LLMReplyError(SynthesisError):
    """The LLM answered, but the answer cannot be used as coordinates."""


class LLMConnectionError(SynthesisError):
    """No usable answer from the LLM server: unreachable, timed out, failing or misconfigured."""
