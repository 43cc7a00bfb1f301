"""The OpenAI-compatible client and the LLM backend against a real HTTP server on loopback:
good replies, garbage, slow replies past the timeout, server errors, Retry-After, the deadline over
all attempts, connection refused."""
import email.utils
import json
import re
import socket
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import numpy as np
import pytest

from lgpf_pattern_synth import (LLMConnectionError, LLMReplyError, SynthConfig, SynthesisError,
                                synthesize, synthesize_chain)
from lgpf_pattern_synth.geometry import min_pairwise_distance
from lgpf_pattern_synth.llm_client import OpenAIChatClient, parse_retry_after
from lgpf_pattern_synth.image_frame import IMAGE_SIZE
from lgpf_pattern_synth.prompt_template import (boxes_grammar, boxes_json_schema, build_messages, integers_up_to,
                                             load_template)

BOXES_JSON_SCHEMA = boxes_json_schema(3)


@pytest.fixture(autouse=True)
def own_cache(tmp_path, monkeypatch):
    """The structured-output support cache of each test in its own directory."""
    monkeypatch.setenv("LGPF_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"

CIRCLE = [[256 + round(180 * np.cos(a)), 256 + round(180 * np.sin(a))]
          for a in np.linspace(0, 2 * np.pi, 16, endpoint=False)]


def chat_body(content):
    return {"id": "x", "object": "chat.completion",
            "choices": [{"index": 0, "message": {"role": "assistant", "content": content}, "finish_reason": "stop"}]}


class FakeLLMServer:
    """A real HTTP server; each request takes the next scripted answer (the last one repeats).

    An answer is (status, body-or-text, delay seconds[, headers]) or a callable(request_json) -> such
    a tuple. times: when each request arrived (time.monotonic()).
    """

    def __init__(self):
        self.requests = []
        self.times = []
        self.headers = []
        self.script = []
        self.release = threading.Event()
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args):
                pass

            def do_POST(self):
                length = int(self.headers.get("Content-Length", 0))
                request = json.loads(self.rfile.read(length) or b"{}")
                server.times.append(time.monotonic())
                server.requests.append((self.path, request))
                server.headers.append(dict(self.headers))
                answer = server.script[min(len(server.requests) - 1, len(server.script) - 1)]
                if callable(answer):
                    answer = answer(request)
                status, body, delay, *more = answer
                if delay:
                    server.release.wait(delay)   # released at shutdown so the test never hangs
                payload = body.encode() if isinstance(body, str) else json.dumps(body).encode()
                try:
                    self.send_response(status)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(len(payload)))
                    for name, value in (more[0] if more else {}).items():
                        self.send_header(name, value)
                    self.end_headers()
                    self.wfile.write(payload)
                except (BrokenPipeError, ConnectionResetError):
                    pass   # the client gave up (timeout)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.thread = threading.Thread(target=self.httpd.serve_forever, args=(0.02,), daemon=True)
        self.thread.start()
        self.base_url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"

    def close(self):
        self.release.set()
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture
def server():
    s = FakeLLMServer()
    yield s
    s.close()


def client_for(server, **kw):
    kw = {"timeout": 2.0, "retries": 1, "backoff": 0.01, **kw}
    return OpenAIChatClient(server.base_url, "test-model", **kw)


MESSAGES = [{"role": "user", "content": "Target shape: a circle"}]


def test_good_reply_is_returned_and_the_request_is_openai_shaped(server, monkeypatch):
    monkeypatch.setenv("LGPF_TEST_KEY", "sk-test")
    server.script = [(200, chat_body(json.dumps(CIRCLE)), 0)]
    with client_for(server, api_key_env="LGPF_TEST_KEY", temperature=0.3) as client:
        assert json.loads(client.complete(MESSAGES)) == CIRCLE
    path, request = server.requests[0]
    assert path == "/v1/chat/completions"
    assert request["model"] == "test-model" and request["temperature"] == 0.3
    assert request["messages"] == MESSAGES
    assert "grammar" not in request and "response_format" not in request and "seed" not in request
    assert server.headers[0]["Authorization"] == "Bearer sk-test"
    with client_for(server, seed=7) as client:       # a seeded sampler, for replies that repeat
        client.complete(MESSAGES)
    assert server.requests[1][1]["seed"] == 7


def test_no_key_in_the_environment_sends_no_authorization(server, monkeypatch):
    monkeypatch.delenv("LGPF_TEST_KEY", raising=False)
    server.script = [(200, chat_body("[[1, 2], [3, 4], [5, 6]]"), 0)]
    with client_for(server, api_key_env="LGPF_TEST_KEY") as client:
        client.complete(MESSAGES)
    assert "Authorization" not in server.headers[0]


def test_structured_output_fields_are_sent(server):
    server.script = [(200, chat_body('{"boxes": [[1, 2], [3, 4], [5, 6]]}'), 0)]
    with client_for(server) as client:
        client.complete(MESSAGES, grammar="root ::= \"[\" \"]\"", json_schema=BOXES_JSON_SCHEMA)
        client.complete(MESSAGES, json_schema=BOXES_JSON_SCHEMA, max_tokens=77)
    grammar, schema = server.requests[0][1], server.requests[1][1]
    # One constraint per request: the grammar where the server takes it (this one does).
    assert grammar["grammar"].startswith("root ::=") and "response_format" not in grammar
    assert schema["response_format"]["type"] == "json_schema" and schema["max_tokens"] == 77
    assert schema["response_format"]["json_schema"]["schema"] == BOXES_JSON_SCHEMA


def test_a_server_that_rejects_structured_output_gets_the_plain_request(server):
    def answer(request):
        if "response_format" in request or "grammar" in request:
            return 400, {"error": {"message": "unknown field response_format"}}, 0
        return 200, chat_body("[[1, 2], [3, 4], [5, 6]]"), 0
    server.script = [answer]
    with client_for(server) as client:
        assert client.complete(MESSAGES, json_schema=BOXES_JSON_SCHEMA) == "[[1, 2], [3, 4], [5, 6]]"
        client.complete(MESSAGES, json_schema=BOXES_JSON_SCHEMA)   # remembered: straight to plain
    kinds = ["response_format" in r for _, r in server.requests]
    assert kinds == [True, False, False]


def test_garbage_http_body_is_a_reply_error(server):
    server.script = [(200, "<html>oops</html>", 0)]
    with client_for(server) as client, pytest.raises(LLMReplyError, match="did not answer JSON"):
        client.complete(MESSAGES)


def test_json_without_choices_is_a_reply_error(server):
    server.script = [(200, {"result": "hello"}, 0)]
    with client_for(server) as client, pytest.raises(LLMReplyError, match="choices"):
        client.complete(MESSAGES)


def test_slow_reply_past_the_timeout_is_a_connection_error_after_retries(server):
    server.script = [(200, chat_body("[[1, 2], [3, 4], [5, 6]]"), 30.0)]
    started = time.monotonic()
    with client_for(server, timeout=0.3, retries=1) as client, \
            pytest.raises(LLMConnectionError, match=r"no reply within 0.3 s after 2 attempt"):
        client.complete(MESSAGES)
    assert time.monotonic() - started < 10.0                   # not the 30 s the server holds each reply
    assert len(server.requests) == 2


def test_server_errors_are_retried_with_backoff_then_succeed(server):
    server.script = [(500, {"error": "boom"}, 0), (503, {"error": "busy"}, 0),
                     (200, chat_body("[[1, 2], [3, 4], [5, 6]]"), 0)]
    with client_for(server, retries=2, backoff=0.05) as client:
        started = time.monotonic()
        assert client.complete(MESSAGES) == "[[1, 2], [3, 4], [5, 6]]"
        assert time.monotonic() - started >= 0.05 + 0.1   # two waits, the second one doubled
    assert len(server.requests) == 3


def test_persistent_server_errors_raise_a_connection_error_that_says_what_to_do(server):
    server.script = [(500, {"error": "internal"}, 0)]
    with client_for(server, retries=2) as client, pytest.raises(LLMConnectionError) as info:
        client.complete(MESSAGES)
    assert "HTTP 500" in str(info.value) and "builtin backend" in str(info.value)
    assert len(server.requests) == 3


def test_a_refused_key_is_not_retried_and_names_the_variable(server):
    server.script = [(401, {"error": "bad key"}, 0)]
    with client_for(server, api_key_env="MY_LLM_KEY") as client, pytest.raises(LLMConnectionError, match=r"\$MY_LLM_KEY"):
        client.complete(MESSAGES)
    assert len(server.requests) == 1


def test_retry_after_replaces_the_backoff(server):
    ok = (200, chat_body("[[1, 2], [3, 4], [5, 6]]"), 0)
    server.script = [(503, {"error": "busy"}, 0, {"Retry-After": "1"}), ok]
    with client_for(server, retries=2, backoff=0.01) as client:
        assert client.complete(MESSAGES) == "[[1, 2], [3, 4], [5, 6]]"
    assert server.times[1] - server.times[0] >= 0.95          # the server's 1 s, not the 0.01 s backoff

    server.requests.clear(), server.times.clear()
    server.script = [(429, {"error": "slow down"}, 0, {"Retry-After": "0"}), ok]
    with client_for(server, retries=2, backoff=30.0) as client:
        started = time.monotonic()
        client.complete(MESSAGES)
        assert time.monotonic() - started < 15.0               # "retry now" beats a 30 s backoff


def test_a_retry_after_past_the_deadline_gives_up_at_once_and_says_why(server):
    server.script = [(429, {"error": "quota"}, 0, {"Retry-After": "120"})]
    events = []
    with client_for(server, retries=3, deadline=5.0,
                    listener=lambda event, **d: events.append((event, d))) as client:
        started = time.monotonic()
        with pytest.raises(LLMConnectionError) as info:
            client.complete(MESSAGES)
        assert time.monotonic() - started < 4.0                # not at the 5 s deadline, nor after 120 s
    message = str(info.value)
    assert "HTTP 429" in message and "retry after 120 s" in message and "5 s deadline" in message
    assert server.base_url in message and "after 1 attempt(s)" in message
    assert len(server.requests) == 1
    assert [e for e, _ in events] == ["attempt", "gave_up"]


def test_without_a_deadline_a_long_retry_after_waits_one_timeout(server):
    server.script = [(503, {"error": "busy"}, 0, {"Retry-After": "3600"}),
                     (200, chat_body("[[1, 2], [3, 4], [5, 6]]"), 0)]
    with client_for(server, timeout=0.5, retries=1) as client:
        client.complete(MESSAGES)
    assert 0.45 <= server.times[1] - server.times[0] < 10.0    # one timeout, not the hour asked for


def test_the_deadline_bounds_all_attempts_together(server):
    server.script = [(200, chat_body("[[1, 2], [3, 4], [5, 6]]"), 30.0)]   # never in time
    started = time.monotonic()
    with client_for(server, timeout=1.0, retries=10, backoff=0.01, deadline=1.6) as client, \
            pytest.raises(LLMConnectionError, match="1.6 s deadline") as info:
        client.complete(MESSAGES)
    assert time.monotonic() - started < 6.0                     # not 11 attempts of 1 s
    assert len(server.requests) == 2                            # 1 s, then what was left of 1.6 s
    # what was left: about 0.6 s, less however late the first timeout came back on a loaded machine
    left = float(re.search(r"no reply within (\d+(?:\.\d+)?) s", str(info.value)).group(1))
    assert 0.0 < left <= 0.6, str(info.value)


def test_the_listener_sees_every_attempt(server):
    events = []

    def listener(event, **details):
        events.append((event, details))
    server.script = [(200, chat_body("[[1, 2], [3, 4], [5, 6]]"), 30.0)]
    with client_for(server, timeout=0.3, retries=1, backoff=0.05, listener=listener) as client, \
            pytest.raises(LLMConnectionError):
        client.complete(MESSAGES)
    assert [e for e, _ in events] == ["attempt", "retry", "attempt", "gave_up"]
    assert events[0][1] == {"attempt": 1, "attempts": 2, "timeout": 0.3}
    assert events[1][1]["problem"] == "no reply within 0.3 s" and events[1][1]["wait"] == 0.05
    assert events[3][1]["attempt"] == 2 and "no reply" in events[3][1]["problem"]

    events.clear()
    server.script = [(200, chat_body("[[1, 2], [3, 4], [5, 6]]"), 0)]
    server.requests.clear()
    with client_for(server, listener=listener) as client:
        client.complete(MESSAGES)
    assert [e for e, _ in events] == ["attempt", "answered"] and events[1][1]["status"] == 200


def test_retry_after_values():
    assert parse_retry_after(None) is None and parse_retry_after("soon") is None
    assert parse_retry_after(" 7 ") == 7.0 and parse_retry_after("-3") == 0.0 and parse_retry_after("inf") is None
    in_a_minute = email.utils.formatdate(time.time() + 60, usegmt=True)
    assert 58 <= parse_retry_after(in_a_minute) <= 61
    assert parse_retry_after(email.utils.formatdate(time.time() - 60, usegmt=True)) == 0.0


def test_connection_refused_is_a_connection_error():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    client = OpenAIChatClient(f"http://127.0.0.1:{port}/v1", "m", retries=1, backoff=0.01, timeout=1.0)
    with pytest.raises(LLMConnectionError, match="cannot connect"):
        client.complete(MESSAGES)
    assert issubclass(LLMConnectionError, SynthesisError)


# ---------------------------------------------------------------- the LLM backend end to end

def openai_cfg(server, **kw):
    return SynthConfig(backend="openai", base_url=server.base_url, model="test-model", timeout=2.0,
                       retries=0, backoff=0.01, **kw)


def test_synthesize_with_the_openai_backend(server):
    server.script = [(200, chat_body("Here is the circle:\n```json\n" + json.dumps(CIRCLE) + "\n```"), 0)]
    cfg = openai_cfg(server, robots=20)
    goals = synthesize("a circle", cfg)
    assert goals.shape == (20, 2) and min_pairwise_distance(goals) >= cfg.min_spacing
    radii = np.linalg.norm(goals, axis=1)
    assert radii.min() > 2.3 and radii.max() <= 2.6 + 1e-9   # on the circle, mapped to +-2.6
    request = server.requests[0][1]
    system, user = request["messages"]
    assert "512" in system["content"] and "20 by 20" in system["content"]
    assert user["content"].startswith("Target shape: a circle")
    # structured defaults to auto: the grammar first (llama.cpp servers take it).
    # Exactly K = 20 pairs, and a reply bound that K pairs fit in.
    assert request["grammar"] == boxes_grammar(20) and "response_format" not in request
    assert "{19}" in request["grammar"] and request["max_tokens"] == 14 * 20 + 32


def test_auto_falls_back_to_the_json_schema_where_the_grammar_is_rejected(server):
    # OpenAI answers 400 to the unknown "grammar" field; auto then sends response_format.
    def answer(request):
        if "grammar" in request:
            return 400, {"error": {"message": "Unrecognized request argument supplied: grammar"}}, 0
        return 200, chat_body(json.dumps({"boxes": CIRCLE})), 0
    server.script = [answer]
    cfg = openai_cfg(server, robots=12)
    assert cfg.structured == "auto"
    chain = synthesize_chain("a circle, then a circle", cfg)
    assert [len(g) for g in chain] == [12, 12]
    sent = [("grammar" in r, "response_format" in r) for _, r in server.requests]
    # The rejected grammar, then the JSON schema; the client remembers, so the second shape goes
    # straight to the JSON schema.
    assert sent == [(True, False), (False, True), (False, True)]
    assert server.requests[-1][1]["response_format"]["json_schema"]["schema"] == boxes_json_schema(12)


def test_json_schema_can_still_be_asked_for(server):
    server.script = [(200, chat_body(json.dumps({"boxes": CIRCLE})), 0)]
    synthesize("a circle", openai_cfg(server, robots=10, structured="json_schema"))
    request = server.requests[0][1]
    assert request["response_format"]["json_schema"]["schema"] == boxes_json_schema(10) and "grammar" not in request


def test_a_bad_reply_is_asked_again_once_with_the_error(server):
    server.script = [(200, chat_body("I would love to draw a circle!"), 0),
                     (200, chat_body(json.dumps({"boxes": CIRCLE})), 0)]
    goals = synthesize("a circle", openai_cfg(server, robots=10))
    assert len(goals) == 10
    second = server.requests[1][1]["messages"]
    assert second[-2] == {"role": "assistant", "content": "I would love to draw a circle!"}
    assert "no [x, y] coordinates" in second[-1]["content"]


def test_two_bad_replies_raise_a_readable_reply_error(server):
    server.script = [(200, chat_body("[[10, 10], [20, 20]]"), 0), (200, chat_body("[[900, 10], [20, 20], [5, 5]]"), 0)]
    with pytest.raises(LLMReplyError) as info:
        synthesize("a circle", openai_cfg(server, robots=10))
    message = str(info.value)
    assert "two tries" in message and "at least 3" in message and "outside" in message
    assert "builtin" in message
    assert len(server.requests) == 2


def test_the_number_of_boxes_goes_into_the_prompt(server):
    server.script = [(200, chat_body(json.dumps(CIRCLE)), 0)]
    synthesize("a circle", openai_cfg(server, robots=10, boxes=16, structured="grammar"))
    request = server.requests[0][1]
    assert "Number of boxes: 16" in request["messages"][1]["content"]
    assert "grammar" in request and "response_format" not in request


def test_a_chain_uses_one_request_per_shape(server):
    square = [[100, 100], [256, 100], [412, 100], [412, 256], [412, 412], [256, 412], [100, 412], [100, 256]]
    server.script = [(200, chat_body(json.dumps(CIRCLE)), 0), (200, chat_body(json.dumps(square)), 0)]
    chain = synthesize_chain("a circle, then a square", openai_cfg(server, robots=8))
    assert len(chain) == 2 and all(len(g) == 8 for g in chain)
    assert [r["messages"][1]["content"].splitlines()[0] for _, r in server.requests] == [
        "Target shape: a circle", "Target shape: a square"]


def test_the_template_has_the_papers_four_parts_and_ten_examples():
    template = load_template()
    for key in ("task_definition", "content_rules", "unwanted_behaviours", "examples"):
        assert template[key]
    examples = template["examples"]
    assert len(examples) >= 10
    for e in examples:
        pts = np.array(e["output"])
        assert len(pts) == e["boxes"] and pts.min() >= 0 and pts.max() <= IMAGE_SIZE
        assert min_pairwise_distance(pts) >= 20   # 20x20 boxes do not overlap
    shapes = " ".join(e["shape"].lower() for e in examples)
    assert all(w in shapes for w in ("circle", "triangle", "square", "letter"))
    messages = build_messages("the letter R", boxes=None, template=template)
    assert messages[1]["content"] == "Target shape: the letter R\nOutput:"


@pytest.mark.parametrize("n", [0, 7, 10, 99, 100, 101, 512, 1000, 2048])
def test_the_grammar_s_integers_are_exactly_0_to_n(n):
    # The GBNF alternatives as a regular expression: literals in quotes, character classes as they are.
    alternatives = integers_up_to(n).split(" | ")
    pattern = "|".join("(?:" + a.replace(" ", "").replace('"', "") + ")" for a in alternatives)
    assert {v for v in range(2 * n + 20) if re.fullmatch(pattern, str(v))} == set(range(n + 1))


def test_the_boxes_stay_inside_the_image_frame_in_the_grammar_and_the_schema():
    assert f"int ::= {integers_up_to(IMAGE_SIZE)}\n" in boxes_grammar(3)
    assert boxes_json_schema(3)["properties"]["boxes"]["items"]["items"]["maximum"] == IMAGE_SIZE
