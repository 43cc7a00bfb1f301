"""Bounded LLM calls against a real HTTP server on loopback: exactly K pairs asked for with a
token bound, structured output probed once per server and remembered across clients (a cache
file), a 422 handled like a 400, a refusal for another reason not remembered; and the command:
Ctrl-C is one line, text its encoding lacks does not crash it, printed goals keep the spacing."""
import json
import os
import subprocess
import time

import numpy as np
import pytest

from conftest import PYTHON, interrupt, wait_for
from lgpf_pattern_synth import LLMConnectionError, SynthConfig, synthesize
from lgpf_pattern_synth.geometry import min_pairwise_distance
from lgpf_pattern_synth.llm_client import (OpenAIChatClient, load_unsupported, save_unsupported,
                                           support_cache_path)
from lgpf_pattern_synth.prompt_template import boxes_grammar, boxes_json_schema, boxes_token_bound
from test_synth_llm_client import CIRCLE, FakeLLMServer, chat_body

MESSAGES = [{"role": "user", "content": "Target shape: a circle"}]


@pytest.fixture
def server():
    s = FakeLLMServer()
    yield s
    s.close()


@pytest.fixture(autouse=True)
def cache_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("LGPF_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


def refusing(field_in_request, status=400):
    def answer(request):
        if field_in_request in request:
            return status, {"error": {"message": f"unknown field {field_in_request}"}}, 0
        return 200, chat_body(json.dumps({"boxes": CIRCLE})), 0
    return answer


def test_coordinate_mode_asks_for_exactly_k_pairs_within_a_token_bound(server):
    server.script = [(200, chat_body(json.dumps(CIRCLE)), 0)]
    cfg = SynthConfig(robots=16, backend="openai", base_url=server.base_url, model="m", retries=0)
    synthesize("a circle", cfg)
    request = server.requests[0][1]
    assert request["grammar"] == boxes_grammar(16) and request["max_tokens"] == boxes_token_bound(16)
    assert "Number of boxes: 16" in request["messages"][1]["content"]
    schema = boxes_json_schema(16)["properties"]["boxes"]
    assert schema["minItems"] == schema["maxItems"] == 16
    # A configured cap wins over the derived bound.
    synthesize("a circle", SynthConfig(robots=16, backend="openai", base_url=server.base_url, model="m",
                                       retries=0, max_tokens=50))
    assert server.requests[1][1]["max_tokens"] == 50


def test_program_mode_has_a_token_bound_too(server):
    program = {"target": "A circle", "shape": {"draw": "circle"}}
    server.script = [(200, chat_body(json.dumps(program)), 0)]
    cfg = SynthConfig(robots=12, backend="openai", base_url=server.base_url, model="m", retries=0,
                      llm_mode="program")
    assert synthesize("a circle", cfg).shape == (12, 2)
    assert 0 < server.requests[0][1]["max_tokens"] <= 400


@pytest.mark.parametrize("status", [400, 422])
def test_a_refused_grammar_falls_back_to_the_schema_and_is_remembered_across_processes(server, status, cache_dir):
    server.script = [refusing("grammar", status)]
    cfg = SynthConfig(robots=10, backend="openai", base_url=server.base_url, model="m", retries=0)
    synthesize("a circle", cfg)
    assert [("grammar" in r, "response_format" in r) for _, r in server.requests] == [(True, False), (False, True)]
    cached = json.loads((cache_dir / "structured_output.json").read_text())
    assert cached[server.base_url]["unsupported"] == ["grammar"]
    # A new process: no probe, straight to the schema.
    code = ("import sys; from lgpf_pattern_synth import synthesize, SynthConfig; "
            f"synthesize('a circle', SynthConfig(robots=10, backend='openai', base_url={server.base_url!r}, "
            "model='m', retries=0))")
    run = subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, timeout=60, env=os.environ.copy())
    assert run.returncode == 0, run.stderr
    assert [("grammar" in r, "response_format" in r) for _, r in server.requests[2:]] == [(False, True)]


def test_a_server_refusing_both_gets_the_plain_request_once(server, tmp_path):
    def answer(request):
        if "grammar" in request or "response_format" in request:
            return 422, {"error": "unprocessable"}, 0
        return 200, chat_body(json.dumps(CIRCLE)), 0
    server.script = [answer]
    path = str(tmp_path / "support.json")
    with OpenAIChatClient(server.base_url, "m", retries=0, support_cache=path) as client:
        client.complete(MESSAGES, grammar="root ::= \"x\"", json_schema={"type": "object"})
        client.complete(MESSAGES, grammar="root ::= \"x\"", json_schema={"type": "object"})
    assert len(server.requests) == 4      # grammar, schema, plain; then plain only
    assert load_unsupported(path, server.base_url) == {"grammar", "json_schema"}


def test_a_request_refused_for_another_reason_teaches_nothing(server, tmp_path):
    server.script = [(400, {"error": {"message": "the context is too long"}}, 0)]
    path = str(tmp_path / "support.json")
    with OpenAIChatClient(server.base_url, "m", retries=0, support_cache=path) as client:
        with pytest.raises(LLMConnectionError, match="HTTP 400.*context is too long"):
            client.complete(MESSAGES, grammar="root ::= \"x\"")
        assert client.unsupported == set()
    assert not os.path.exists(path)


def test_an_old_cache_entry_is_probed_again(tmp_path, monkeypatch):
    path = str(tmp_path / "support.json")
    save_unsupported(path, "http://h/v1", {"grammar"})
    assert load_unsupported(path, "http://h/v1") == {"grammar"} and load_unsupported(path, "http://x/v1") == set()
    data = json.loads(open(path).read())
    data["http://h/v1"]["at"] = time.time() - 30 * 24 * 3600
    open(path, "w").write(json.dumps(data))
    assert load_unsupported(path, "http://h/v1") == set()
    open(path, "w").write("not json")
    assert load_unsupported(path, "http://h/v1") == set()     # a broken cache costs a probe, no error
    monkeypatch.setenv("LGPF_CACHE_DIR", str(tmp_path / "c"))
    assert support_cache_path() == str(tmp_path / "c" / "structured_output.json")


# ---------------------------------------------------------------- the command

def _cli(*args, env=None, **kw):
    return subprocess.Popen([PYTHON, "-m", "lgpf_pattern_synth.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env={**os.environ, **(env or {})},
                            start_new_session=True, **kw)


def test_ctrl_c_during_an_llm_request_is_one_line(server):
    server.script = [(200, chat_body(json.dumps(CIRCLE)), 60)]    # answers only at shutdown
    proc = _cli("a circle", "-k", "10", "--backend", "openai", "--base-url", server.base_url, "--model", "m")
    try:
        wait_for(lambda: server.requests, timeout=60, message="the request to arrive")
    finally:
        out, err = interrupt(proc)
    assert proc.returncode == 130 and out == ""
    assert err.strip().splitlines() == ["lgpf-synth: interrupted"]


def test_text_the_output_encoding_lacks_is_escaped_not_a_crash():
    ascii_only = {"PYTHONIOENCODING": "ascii:strict"}
    proc = _cli("“ROS”", "-k", "12", env=ascii_only)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert out.startswith("# \\u201cROS\\u201d (builtin, 12 goals") and len(out.splitlines()) == 13
    proc = _cli("the word ÉCOLE", "-k", "12", env=ascii_only)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 1 and "UnicodeEncodeError" not in err and "'\\xc9'" in err


@pytest.mark.parametrize("as_json", [False, True])
def test_printed_goals_are_the_goals_exactly(as_json):
    # K = 13 on an I: the shape is grown to the arena limit, the goals exactly 3 R apart.
    cfg = SynthConfig(robots=13)
    goals = synthesize("the letter I", cfg)
    proc = _cli("the letter I", "-k", "13", *(["--json"] if as_json else []))
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    if as_json:
        printed = np.array(json.loads(out)["goals"])
    else:
        printed = np.array([[float(v) for v in line.split()] for line in out.splitlines()[1:]])
    np.testing.assert_array_equal(printed, goals)
    assert min_pairwise_distance(printed) >= cfg.min_spacing
