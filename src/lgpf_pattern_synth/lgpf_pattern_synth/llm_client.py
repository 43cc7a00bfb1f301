"""A small client for OpenAI-compatible chat-completions servers (OpenAI, vLLM, Ollama,
llama.cpp server) on httpx, with retries, backoff (or the server's Retry-After), an optional
deadline over all attempts, a listener that sees every attempt, and optional structured output."""
import email.utils
import json
import math
import os
import time

import httpx

from .errors import LLMConnectionError, LLMReplyError

RETRY_STATUS = {408, 409, 425, 429, 500, 502, 503, 504}


STRUCTURED_FIELDS = ("grammar", "json_schema")
REJECTED_STATUS = (400, 422)      # how servers refuse a request field they do not take
SUPPORT_CACHE_MAX_AGE_S = 7 * 24 * 3600.0   # a remembered refusal is probed again after this


def support_cache_path():
    """The file that remembers which servers refuse which structured-output field, across
    processes: $LGPF_CACHE_DIR, else $XDG_CACHE_HOME/lgpf, else ~/.cache/lgpf, /structured_output.json."""
    if os.environ.get("LGPF_CACHE_DIR"):
        base = os.environ["LGPF_CACHE_DIR"]
    else:
        base = os.path.join(os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "lgpf")
    return os.path.join(base, "structured_output.json")


def _read_support(path):
    try:
        with open(path) as f:
            data = json.load(f)
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def load_unsupported(path, base_url):
    """The structured-output fields the cache says base_url refuses (none when unknown or old)."""
    entry = _read_support(path).get(base_url) if path else None
    if not isinstance(entry, dict) or time.time() - float(entry.get("at", 0)) > SUPPORT_CACHE_MAX_AGE_S:
        return set()
    return {f for f in entry.get("unsupported", []) if f in STRUCTURED_FIELDS}


def save_unsupported(path, base_url, unsupported):
    """Records base_url's refused fields (atomically: other processes may read at the same time);
    a cache that cannot be written only costs a probe in the next process."""
    if not path:
        return
    data = _read_support(path)
    data[base_url] = {"unsupported": sorted(unsupported), "at": time.time()}
    try:
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        tmp = f"{path}.{os.getpid()}.tmp"
        with open(tmp, "w") as f:
            json.dump(data, f)
        os.replace(tmp, path)
    except OSError:
        pass


class OpenAIChatClient:
    """POSTs {base_url}/chat/completions and returns the first choice's message content.

    base_url: up to and including the API version, e.g. "https://api.openai.com/v1" or
    "http://127.0.0.1:8080/v1". The API key is read from the environment variable api_key_env
    at each request; when it is unset or empty no Authorization header is sent (local servers).

    timeout: seconds per attempt. retries: extra attempts after a connection error, a timeout, 408,
    409, 425, 429 or 5xx; before each the client waits backoff seconds (doubling), or as long as the
    server's Retry-After header says. deadline: seconds for one request over all its attempts and
    waits (None: no limit beyond the attempts); an attempt never runs past it, and a Retry-After
    is capped at what is left of it (at timeout without a deadline).

    seed: sent as the request's "seed" (llama.cpp and OpenAI seed their sampler with it), so that a
    sampled reply (temperature > 0) repeats; None sends none.

    listener: None or a callable(event, **details), called on the calling thread:
      "attempt"  before each HTTP request: attempt, attempts (1-based), timeout (this attempt's)
      "retry"    an attempt failed and another follows: attempt, attempts, problem, wait (seconds)
      "gave_up"  the last attempt failed (or the deadline left no room): attempt, attempts, problem
      "answered" the server answered (any HTTP status not retried): attempt, attempts, status
    """

    def __init__(self, base_url, model, api_key_env="OPENAI_API_KEY", temperature=0.2, timeout=60.0,
                 retries=2, backoff=1.0, max_tokens=None, transport=None, deadline=None, listener=None,
                 support_cache=None, seed=None):
        if not base_url:
            raise LLMConnectionError("no LLM server configured: set base_url (e.g. http://127.0.0.1:8080/v1)")
        self.base_url = base_url.rstrip("/")
        self.model = model
        self.api_key_env = api_key_env
        self.temperature = temperature
        self.seed = seed
        self.timeout = timeout
        self.retries = int(retries)
        self.backoff = backoff
        self.max_tokens = max_tokens
        self.deadline = deadline
        self.listener = listener
        # The structured-output fields this server refuses (HTTP 400 or 422 to them, then an
        # answer without): skipped from then on, and kept in the support_cache file (a path; None:
        # this client only) so the next process does not probe again.
        self.support_cache = support_cache
        self.unsupported = load_unsupported(support_cache, self.base_url)
        self._http = httpx.Client(timeout=httpx.Timeout(timeout), transport=transport)

    @property
    def url(self):
        return self.base_url + "/chat/completions"

    def close(self):
        self._http.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _headers(self):
        headers = {"Content-Type": "application/json"}
        key = os.environ.get(self.api_key_env, "") if self.api_key_env else ""
        if key:
            headers["Authorization"] = f"Bearer {key}"
        return headers

    def _body(self, messages, field, value, max_tokens):
        body = {"model": self.model, "messages": list(messages), "temperature": self.temperature}
        if max_tokens or self.max_tokens:
            body["max_tokens"] = int(max_tokens or self.max_tokens)
        if self.seed is not None:
            body["seed"] = int(self.seed)
        if field == "grammar":
            body["grammar"] = value            # llama.cpp server's GBNF constraint
        elif field == "json_schema":
            body["response_format"] = {"type": "json_schema", "json_schema": {"name": "reply", "schema": value}}
        return body

    def complete(self, messages, grammar=None, json_schema=None, max_tokens=None):
        """The assistant's reply text, constrained by the grammar, else (where the server refuses
        it) the JSON schema, else plain. max_tokens bounds this reply (default: the client's).
        Raises LLMConnectionError or LLMReplyError."""
        tries = [(f, v) for f, v in (("grammar", grammar), ("json_schema", json_schema))
                 if v is not None and f not in self.unsupported] + [(None, None)]
        refused = []
        for field, value in tries:
            response = self._post_with_retries(self._body(messages, field, value, max_tokens))
            if field is None or response.status_code not in REJECTED_STATUS:
                break
            refused.append(field)
        if response.status_code >= 400:
            raise LLMConnectionError(self._status_message(response))
        if refused:
            # Refused, and then answered without it: the field was the problem. Remembered
            # only now, so a request that is bad for another reason teaches nothing wrong.
            self.unsupported |= set(refused)
            save_unsupported(self.support_cache, self.base_url, self.unsupported)
        return self._content(response)

    def _notify(self, event, **details):
        if self.listener is not None:
            self.listener(event, **details)

    def _post_with_retries(self, body):
        attempts = self.retries + 1
        end = None if self.deadline is None else time.monotonic() + self.deadline
        delay = self.backoff
        made, problem, out_of_time = 0, None, False
        while made < attempts:
            attempt_timeout = self.timeout
            if end is not None:
                attempt_timeout = min(attempt_timeout, end - time.monotonic())
                if attempt_timeout <= 0:
                    out_of_time = True
                    break
            made += 1
            self._notify("attempt", attempt=made, attempts=attempts, timeout=attempt_timeout)
            retry_after = None
            try:
                response = self._http.post(self.url, json=body, headers=self._headers(),
                                           timeout=httpx.Timeout(attempt_timeout))
            except httpx.TimeoutException:
                problem = f"no reply within {_seconds(attempt_timeout)} s"
            except httpx.TransportError as exc:
                problem = f"cannot connect ({type(exc).__name__}: {exc})"
            else:
                if response.status_code not in RETRY_STATUS:
                    self._notify("answered", attempt=made, attempts=attempts, status=response.status_code)
                    return response
                problem = self._status_problem(response, hint=False)
                retry_after = parse_retry_after(response.headers.get("Retry-After"))
            if made == attempts:
                break
            wait, delay = (delay if retry_after is None else retry_after), delay * 2.0
            left = self.timeout if end is None else end - time.monotonic()
            if retry_after is not None and retry_after > left:
                problem += f"; it asked to retry after {_seconds(retry_after)} s"
                if end is not None:
                    out_of_time = True   # no room for another attempt: say so now, not at the deadline
                    break
                wait = left              # no deadline: wait at most one timeout
            elif end is not None and wait >= left:
                out_of_time = True
                break
            self._notify("retry", attempt=made, attempts=attempts, problem=problem, wait=wait)
            time.sleep(wait)
        if problem is None:
            problem = "no time for an attempt"
        if out_of_time:
            problem += f" (the {_seconds(self.deadline)} s deadline leaves no room for attempt {made + 1} of {attempts})"
        self._notify("gave_up", attempt=made, attempts=attempts, problem=problem)
        raise LLMConnectionError(
            f"LLM server {self.url}: {problem} after {made} attempt(s) — check that "
            f"the server runs and base_url is right, raise timeout, or use the builtin backend")

    def _status_problem(self, response, hint=True):
        detail = response.text.strip().replace("\n", " ")[:300]
        problem = f"answered HTTP {response.status_code} ({detail})"
        if hint:
            problem += "; " + {401: f"the API key was refused: set ${self.api_key_env}",
                               403: f"the API key has no access to model {self.model!r}",
                               404: "wrong base_url (it should end in /v1) or unknown model"}.get(
                                   response.status_code, "see the server's log")
        return problem

    def _status_message(self, response):
        return f"LLM server {self.url} {self._status_problem(response)}"

    def _content(self, response):
        try:
            payload = response.json()
        except ValueError:
            raise LLMReplyError(f"LLM server {self.url} did not answer JSON: "
                                f"{response.text[:200]!r}") from None
        try:
            content = payload["choices"][0]["message"]["content"]
        except (KeyError, IndexError, TypeError):
            raise LLMReplyError(f"LLM server {self.url} answered without choices[0].message.content: "
                                f"{str(payload)[:200]}") from None
        if not isinstance(content, str) or not content.strip():
            raise LLMReplyError(f"LLM server {self.url} answered an empty message")
        return content


def parse_retry_after(value):
    """Seconds from a Retry-After header (delta-seconds or an HTTP date); None when absent or unreadable."""
    if value is None:
        return None
    value = value.strip()
    try:
        seconds = float(value)
    except ValueError:
        try:
            when = email.utils.parsedate_to_datetime(value)
        except (TypeError, ValueError, IndexError):
            return None
        if when is None:
            return None
        seconds = when.timestamp() - time.time()
    if not math.isfinite(seconds):
        return None
    return max(0.0, seconds)


def _seconds(value):
    return f"{round(value, 2):g}"
