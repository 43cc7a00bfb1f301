"""The live web view: its core (what a typed prompt is answered with, and to whom), its real aiohttp
server over HTTP and WebSocket, and the page in a real browser (Debian's Chromium, driven by
playwright) on the real graph: a prompt typed in the page after one sent from outside it (as lgpf-up or
`ros2 topic pub` sends it) forms, the page labels each goal set by the prompt that made it (the typed one
by the typed prompt), the chart has its axis titles, and a refused prompt's error is shown to the page
that typed it and, as the synth node's newest refusal, to every other viewer."""
import asyncio
import json
import os
import re
import tempfile

import httpx
import numpy as np
import pytest
from conftest import wait_for
from helpers import POLICY_SEED, PYTHON, Probe, params
from std_msgs.msg import String

from lgpf_sim.node.web_view import (DEFAULT_PORT, STATUS_NAME, PromptRefused, WebViewServer, WebViewState,
                                    check_prompt, colliding_pairs, names_prompt)

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync"]
SYNTH = "lgpf_pattern_synth: synth_node"
BIN = os.path.dirname(PYTHON)   # the packages' console scripts, as a user runs them


def node(executable, *ros_args):
    return [os.path.join(BIN, executable), *params(), *ros_args]


# ---- the core -----------------------------------------------------------------------------------
def test_a_refusal_goes_to_the_page_that_typed_the_prompt_and_only_after_the_synth_took_it():
    state = WebViewState(robots=3)
    state.submit_prompt(1, "  a flying spaghetti monster ")
    state.submit_prompt(2, "the letter R")
    # a repeated status about an earlier, equal prompt (before the synth said it is working on this one)
    state.on_status(SYNTH, 2, "UnknownShape: old", {"prompt": "a flying spaghetti monster"})
    assert state.take_answers(1) == []
    state.on_status(SYNTH, 0, "synthesizing 'a flying spaghetti monster'", {"prompt": "a flying spaghetti monster"})
    state.on_status(SYNTH, 2, "UnknownShape: no built-in shape matches", {"prompt": "a flying spaghetti monster",
                                                                           "shape": "0", "shapes": "0"})
    assert state.take_answers(1) == [{"type": "prompt_error", "error": "UnknownShape: no built-in shape matches",
                                      "prompt": "a flying spaghetti monster"}]
    assert state.take_answers(2) == [] and state.take_answers(1) == []   # answered once, to its page only
    state.on_status(SYNTH, 0, "synthesizing 'the letter R'", {"prompt": "the letter R", "goals_stamp": "1.0"})
    state.on_status(SYNTH, 1, "waiting 5 s for the LLM", {"prompt": "the letter R", "goals_stamp": "1.0"})
    state.on_status(SYNTH, 0, "synthesizing 'the letter R'", {"prompt": "the letter R", "goals_stamp": "1.0"})
    assert state.take_answers(2) == []    # neither a WARN nor the status timer's repeat is an answer
    state.on_status(SYNTH, 0, "publishing shape 1/1: 'the letter R'",
                    {"prompt": "the letter R", "shape": "1", "shapes": "1", "goals_stamp": "4.5"})
    assert state.take_answers(2)[0]["type"] == "prompt_accepted"
    assert state.snapshot()["chain"]["shape"] == 1 and state.snapshot()["chain"]["shapes"] == 1


def test_every_page_sees_the_newest_refusal_and_each_goal_set_its_label():
    state = WebViewState(robots=3)
    state.on_goals([(0, 0)] * 3, "7.000000001")
    # a status about an older goal set labels nothing; the one naming this set's stamp labels it
    state.on_status(SYNTH, 0, "publishing shape 1/2", {"goals_stamp": "6.0", "goals_prompt": "a circle"})
    assert state.snapshot()["label"] is None
    state.on_status(SYNTH, 0, "publishing shape 2/2", {"goals_stamp": "7.000000001", "goals_prompt": "the letter E"})
    state.on_status(SYNTH, 0, "publishing shape 2/2", {"goals_stamp": "7.000000001", "goals_prompt": "the letter E"})
    s = state.snapshot()
    assert s["label"] == "the letter E" and s["labels"] == {"1": "the letter E"} and s["refusal"] is None
    # a refusal of a prompt nobody typed in this page (ros2 topic pub): still every page's to see
    state.on_status(SYNTH, 0, "synthesizing 'a dragon'", {"prompt": "a dragon"})
    state.on_status(SYNTH, 2, "UnknownShape: no built-in shape matches", {"prompt": "a dragon"})
    refusal = state.snapshot()["refusal"]
    assert refusal["prompt"] == "a dragon" and refusal["error"].startswith("UnknownShape")
    state.on_status(SYNTH, 2, "UnknownShape: no built-in shape matches", {"prompt": "a dragon"})   # the repeat
    assert state.snapshot()["refusal"] == refusal
    state.on_status(SYNTH, 0, "synthesizing 'a star'", {"prompt": "a star"})
    assert state.snapshot()["refusal"] is None    # a newer prompt is being worked on


def test_a_prompt_nobody_takes_is_answered_after_the_take_timeout():
    now = [0.0]
    state = WebViewState(robots=1, clock=lambda: now[0], take_timeout=20.0)
    state.submit_prompt(7, "a star")
    now[0] = 19.0
    assert state.take_answers(7) == []
    now[0] = 21.0
    (answer,) = state.take_answers(7)
    assert answer["type"] == "prompt_error" and "no synth node took the prompt within 20 s" in answer["error"]
    assert state.pending == []


def test_prompts_the_page_refuses_itself_and_shortened_prompt_names():
    with pytest.raises(PromptRefused, match="type a shape description"):
        check_prompt("   ")
    with pytest.raises(PromptRefused, match="2001 characters"):
        check_prompt("x" * 2001)
    with pytest.raises(PromptRefused):
        check_prompt(None)
    long = "the letter R " * 20
    assert names_prompt(f"{long[:80]}… ({len(long)} characters)", long)
    assert not names_prompt(f"{long[:80]}… ({len(long) + 1} characters)", long)
    assert not names_prompt("the letter R", "the letter E")


def test_snapshot_draws_collisions_as_the_metrics_count_them():
    state = WebViewState(robots=3, radius=0.15)
    state.on_goals([(0, 0), (1, 1), (2, 2)])
    for i, (x, y) in enumerate([(0.0, 0.0), (0.29, 0.0), (2.0, 2.0)]):
        state.on_pose(i, x, y)
    state.on_completion(1 / 3)
    s = state.snapshot()
    assert s["collisions"] == [[0, 1]] and s["goal_sets"] == 1 and s["completion"] == pytest.approx(1 / 3)
    assert colliding_pairs(np.array([[0, 0], [0.3, 0], [np.nan, np.nan]]), 0.15) == []   # exactly 2R: not closer
    assert len(s["history"]) == 1 and s["robots"][2] == [2.0, 2.0]


def test_every_robots_position_at_once_as_the_swarms_pose_array_gives_them():
    state = WebViewState(robots=3, radius=0.15)
    state.on_poses(np.array([[0.0, 0.0], [1.0, 0.5]]))          # a shorter array leaves the others unseen
    assert state.snapshot()["robots"] == [[0.0, 0.0], [1.0, 0.5], None]
    state.on_poses(np.array([[0.1, 0.0], [1.0, 0.6], [2.0, 2.0], [9.0, 9.0]]))   # rows beyond K ignored
    assert state.snapshot()["robots"] == [[0.1, 0.0], [1.0, 0.6], [2.0, 2.0]]
    state.on_pose(1, -1.0, -1.0)                                  # the robot topics' way still holds
    assert state.snapshot()["robots"][1] == [-1.0, -1.0]


def test_the_chart_keeps_one_point_per_history_step_and_a_new_one_per_goal_set():
    now = [0.0]
    state = WebViewState(robots=1, clock=lambda: now[0], history_step=0.5, history_seconds=10.0)
    state.on_goals([(0, 0)])
    for n in range(100):                  # 20 Hz for 5 s
        now[0] = n * 0.05
        state.on_completion(n / 100)
    history = state.snapshot()["history"]
    assert len(history) == 10 and history[-1][1] == 0.99 and history[0][0] == 0.0
    state.on_goals([(1, 1)])
    state.on_completion(0.0)
    assert state.snapshot()["history"][-1] == [4.95, 0.0, 2]
    now[0] = 30.0
    state.on_completion(1.0)
    assert state.snapshot()["history"] == [[30.0, 1.0, 2]]    # older than history_seconds: dropped


def test_a_node_silent_for_too_long_is_shown_stale():
    now = [0.0]
    state = WebViewState(robots=1, clock=lambda: now[0], health_stale_after=5.0)
    state.on_status("lgpf_sim", 0, "stepping", {})
    assert state.snapshot()["health"]["lgpf_sim"]["level"] == "OK"
    now[0] = 6.0
    assert state.snapshot()["health"]["lgpf_sim"]["level"] == "STALE"


# ---- the server (real HTTP, real WebSocket) ------------------------------------------------------
def test_the_server_serves_the_page_plotly_and_takes_prompts_over_the_websocket():
    import aiohttp

    published = []

    def publish(text):
        if text == "nobody listens":
            raise PromptRefused("no node subscribes to lgpf/prompt")
        published.append(text)
    state = WebViewState(robots=2)
    server = WebViewServer(state, publish, port=0, period=0.05)
    port = server.start()
    try:
        base = f"http://127.0.0.1:{port}"
        page = httpx.get(base + "/", timeout=10)
        assert page.status_code == 200 and "plotly.min.js" in page.text and "<canvas" in page.text
        js = httpx.get(base + "/plotly.min.js", timeout=30)
        assert js.status_code == 200 and "plotly.js" in js.text[:2000] and len(js.content) > 1_000_000
        assert httpx.get(base + "/app.js", timeout=10).headers["content-type"].startswith("text/javascript")
        icon = httpx.get(base + "/favicon.ico", timeout=10)
        assert icon.status_code == 200 and icon.headers["content-type"] == "image/x-icon"
        assert icon.content[:4] == b"\x00\x00\x01\x00"   # the .ico header

        async def talk():
            async with aiohttp.ClientSession() as session, session.ws_connect(base + "/ws") as ws:
                first = json.loads((await ws.receive(timeout=10)).data)
                await ws.send_str(json.dumps({"prompt": ""}))
                await ws.send_str("not json")
                await ws.send_str(json.dumps({"prompt": "nobody listens"}))
                await ws.send_str(json.dumps({"prompt": " a star "}))
                got = []
                while len([m for m in got if m["type"] != "state"]) < 4:
                    got.append(json.loads((await ws.receive(timeout=10)).data))
                return first, [m for m in got if m["type"] != "state"]

        first, answers = asyncio.run(talk())
        assert first["type"] == "state" and len(first["robots"]) == 2
        assert [a["type"] for a in answers] == ["prompt_error", "prompt_error", "prompt_error", "prompt_sent"]
        assert "type a shape description" in answers[0]["error"] and "no node subscribes" in answers[2]["error"]
        assert published == ["a star"]
    finally:
        server.stop()


def test_a_port_in_use_names_its_process_and_a_second_view_takes_the_next_free_port():
    first = WebViewServer(WebViewState(robots=1), print, port=0)
    port = first.start()
    second = None
    try:
        with pytest.raises(OSError, match=rf"127\.0\.0\.1:{port} is in use .*by pid {os.getpid()} \("):
            WebViewServer(WebViewState(robots=1), print, port=port).start()
        if port < 65535:
            second = WebViewServer(WebViewState(robots=1), print, port=port, tries=2)
            try:
                assert second.start() == port + 1
                assert len(second.taken) == 1   # why port was passed over, naming this process
                assert second.taken[0].startswith(f"127.0.0.1:{port} is in use by pid {os.getpid()} (")
            except OSError as e:   # port + 1 held by some other process of the machine: named too
                assert "is in use" in str(e) and f"{port + 1}" in str(e)
                second = None
    finally:
        first.stop()
        if second is not None:
            second.stop()


# ---- the page in a real browser, on the real graph ----------------------------------------------
@pytest.fixture
def browser(tmp_path):
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"{CHROMIUM} is absent (Debian's chromium package: scripts/setup_env.sh installs it "
                    f"with apt-get where it runs as root)")
    from playwright.sync_api import sync_playwright
    with tempfile.TemporaryDirectory(prefix="lgpf-chromium-") as profile, sync_playwright() as p:
        context = p.chromium.launch_persistent_context(profile, executable_path=CHROMIUM, headless=True,
                                                       args=CHROMIUM_FLAGS, viewport={"width": 1280, "height": 900})
        try:
            yield context
        finally:
            context.close()


def test_the_page_forms_a_typed_prompt_and_shows_a_refusal_to_every_viewer(ros_domain, processes, tmp_path, browser):
    k = 10
    nodes = {   # the synth node and the view hear the swarm through the sim node's lgpf/poses, as lgpf-up runs them
        "synth_node": node("synth_node", "-p", f"robots:={k}", "-p", "swarm_streams:=true"),
        "sim_node": node("sim_node", "-p", f"robots:={k}", "-p", "rate_factor:=4.0", "-p", "lockstep:=true"),
        "policy_container": node("policy_container", "-p", f"robots:={k}", "-p", f"seed:={POLICY_SEED}"),
        "web_view": node("web_view", "-p", f"robots:={k}", "-p", "port:=0", "-p", "swarm_streams:=true"),
    }
    procs = {name: processes.start(cmd, name=name) for name, cmd in nodes.items()}

    def url():
        for name, proc in procs.items():
            assert proc.poll() is None, f"{name} exited:\n{processes.log(proc)}"
        found = re.search(r"live view on (http://127\.0\.0\.1:\d+/)", processes.log(procs["web_view"]))
        return found and found.group(1)
    page = browser.new_page()
    page.set_default_timeout(180_000)    # a loaded machine: the graph's five processes and Chromium share it
    page.goto(wait_for(url, 90, message="the web view's URL in its log"), wait_until="commit")
    page.wait_for_selector("#link.live")
    # the synth node takes prompts once the page shows its health (and the sim's, for the formation)
    page.wait_for_selector(f"#health tr[data-node='{SYNTH}']", timeout=300_000)
    page.wait_for_selector("#health tr[data-node='lgpf_sim']", timeout=300_000)

    # first a prompt from outside the page, as lgpf-up --prompt (or ros2 topic pub) sends it: the page labels
    # its goal set with it, and the typed prompt's goal set below with the typed prompt, not with this one
    probe = Probe("command_line_prompt")
    try:
        wait_for(lambda: probe.subscribers("/lgpf/prompt") >= 1, 60, message="the synth node on /lgpf/prompt")
        probe.publisher("/lgpf/prompt", String).publish(String(data="a circle"))
        page.wait_for_selector("#shape[data-label='a circle']")
        page.wait_for_function("() => { const c = document.getElementById('chart'); "
                               "return !!(c && c.data && c.data.some(t => t.name.includes('a circle'))); }")
    finally:
        probe.close()

    page.fill("#prompt", "the letter L")
    page.click("#send")
    page.wait_for_selector("#prompt-answer[data-state='accepted']")
    assert "the letter L" in page.inner_text("#prompt-answer")
    page.wait_for_function("Number(document.getElementById('completion').dataset.value) >= 0.8", timeout=300_000)
    arena = page.locator("#arena")
    assert arena.get_attribute("data-robots-drawn") == str(k) and arena.get_attribute("data-goals-drawn") == str(k)
    assert page.inner_text("#chain").startswith("shape 1 of 1") and "'the letter L'" in page.inner_text("#chain")
    assert page.locator("#shape").get_attribute("data-label") == "the letter L"   # the synth node's label
    assert page.inner_text("#shape").startswith('"the letter L" (goal set ')
    # plotly drew the L's completion curve (an earlier goal set's flat line at 0 has no height: not "visible")
    page.wait_for_function("() => { const c = document.getElementById('chart'); return !!(c && c.data && c.data.some("
                           "t => t.name.includes('the letter L') && Math.max(...t.y) >= 0.8)); }")
    page.wait_for_selector("#chart .scatterlayer .trace", state="attached")
    # plotly drew both axis titles (a title given as a bare string is not drawn by plotly.js 2+)
    page.wait_for_selector("#chart .g-ytitle text")
    assert page.text_content("#chart .g-ytitle text") == "completion"
    assert page.text_content("#chart .g-xtitle text") == "s since the view started"
    # one curve per goal set, each named by its own prompt
    names = page.evaluate("() => document.getElementById('chart').data.map(t => t.name)")
    assert [n for n in names if "the letter L" in n] and [n for n in names if "a circle" in n], names
    assert not [n for n in names if "the letter L" in n and "a circle" in n], names
    legend = page.locator("#chart .legendtext").all_text_contents()
    assert any("the letter L" in t for t in legend) and any("a circle" in t for t in legend), legend
    levels = dict(zip(page.locator("#health tr[data-node] td:first-child").all_inner_texts(),
                      page.locator("#health tr[data-node]").evaluate_all("rows => rows.map(r => r.dataset.level)")))
    assert levels.get("lgpf_sim") in ("OK", "WARN") and levels.get(SYNTH) == "OK", levels
    # robots really are on the canvas: blue pixels where the page drew them
    blue = page.evaluate("""() => { const c = document.getElementById('arena');
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; let n = 0;
        for (let i = 0; i < d.length; i += 4) if (d[i] < 80 && d[i + 1] < 120 && d[i + 2] > 180) n++; return n; }""")
    assert blue > 10 * k, blue
    shot = tmp_path / "formed.png"
    page.screenshot(path=str(shot))
    assert shot.stat().st_size > 10_000

    other = browser.new_page()        # a second viewer: it sees the refusal too, though not as its own answer
    other.set_default_timeout(180_000)
    other.goto(page.url, wait_until="commit")
    other.wait_for_selector("#link.live")
    page.fill("#prompt", "a flying spaghetti monster")
    page.click("#send")
    page.wait_for_selector("#prompt-answer[data-state='error']")
    text = page.inner_text("#prompt-answer")
    assert text.startswith("refused: UnknownShape") and "flying spaghetti monster" in text, text
    assert other.locator("#prompt-answer").get_attribute("data-state") == "none"
    other.wait_for_selector("#refusal[data-prompt='a flying spaghetti monster']")
    assert other.inner_text("#refusal").startswith('"a flying spaghetti monster": UnknownShape')
    assert STATUS_NAME in other.locator("#health tr[data-node] td:first-child").all_inner_texts()
    page.screenshot(path=str(tmp_path / "refused.png"))
    assert page.inner_text("#chain").startswith("shape 1 of 1")   # the formed L stays the goal set
    assert page.locator("#shape").get_attribute("data-label") == "the letter L"


@pytest.mark.parametrize("swarm_streams", [False, True], ids=["robot_topics", "swarm_poses"])
def test_the_view_node_shows_where_the_robots_are_from_either_pose_stream(ros_domain, processes, swarm_streams):
    """A real web_view node over DDS: by default each robot_<i>/pose (a deployed base's tracker), with
    swarm_streams the sim node's lgpf/poses (one PoseArray); GET /state gives every robot where it was sent."""
    from geometry_msgs.msg import Pose, PoseArray, PoseStamped
    from helpers import BEST_EFFORT
    k, xy = 3, [(-1.0, 0.5), (0.25, -0.75), (1.5, 1.0)]
    proc = processes.start(node("web_view", "-p", f"robots:={k}", "-p", "port:=0",
                                "-p", f"swarm_streams:={str(swarm_streams).lower()}"), name="web_view")
    probe = Probe("pose_source")
    try:
        url = wait_for(lambda: (m := re.search(r"live view on (http://127\.0\.0\.1:\d+/)", processes.log(proc)))
                       and m.group(1), 90, message="the web view's URL in its log")
        if swarm_streams:
            pub = probe.publisher("/lgpf/poses", PoseArray, BEST_EFFORT)
            msg = PoseArray()
            for x, y in xy:
                pose = Pose()
                pose.position.x, pose.position.y = x, y
                msg.poses.append(pose)
            messages = [(pub, msg)]
        else:
            messages = []
            for i, (x, y) in enumerate(xy):
                msg = PoseStamped()
                msg.pose.position.x, msg.pose.position.y = x, y
                messages.append((probe.publisher(f"/robot_{i}/pose", PoseStamped, BEST_EFFORT), msg))

        def shown():
            for pub, msg in messages:   # best effort: sent until the view has them
                pub.publish(msg)
            return httpx.get(url + "state", timeout=5).json()["robots"] == [list(p) for p in xy]
        wait_for(shown, 60, interval=0.2, message=f"the view showing the {k} robots sent")
    finally:
        probe.close()


# ---- wiring: the graph description and lgpf-up's flags ------------------------------------------
def test_the_graph_plan_adds_the_web_view_only_when_asked(tmp_path):
    from lgpf_bringup.processes import REPO_CONFIG, node_commands
    from lgpf_bringup.up import parse_args
    from lgpf_bringup.graph import GraphPlan

    assert "web_view" not in [n.label for n in GraphPlan(4).nodes(REPO_CONFIG)]
    web = [n for n in GraphPlan(4, web=8123).nodes(REPO_CONFIG) if n.label == "web_view"]
    assert len(web) == 1 and web[0].parameters == {"robots": 4, "half_width": 3.0, "use_sim_time": True,
                                                   "swarm_streams": True, "port": 8123, "port_tries": 1}
    assert web[0].namespace == ""
    assert [f.name for f in web[0].files] == ["swarm.yaml", "web.yaml"]
    assert "port" not in [n for n in GraphPlan(4, web=True).nodes(REPO_CONFIG) if n.label == "web_view"][0].parameters
    (label, argv), = [c for c in node_commands(web, tmp_path)]
    assert label == "web_view" and argv[-1] == str(tmp_path / "web_view.params.yaml")
    with pytest.raises(ValueError, match="TCP port"):
        GraphPlan(4, web=70000)
    assert parse_args(["--prompt", "a star", "--web"]).web is True     # web.yaml's port, or the next free one
    # the defaults never collide: the view's ports are not lgpf-llm-serve's, which the synth node calls by default
    from lgpf_pattern_synth.config import SynthConfig
    from lgpf_pattern_synth.llm_serve import DEFAULT_PORT as LLM_PORT
    from lgpf_ros.parameter_files import read_parameters
    web_yaml = read_parameters(REPO_CONFIG / "web.yaml")
    assert web_yaml["port"] == DEFAULT_PORT and web_yaml["port_tries"] > 1
    assert LLM_PORT not in range(DEFAULT_PORT, DEFAULT_PORT + web_yaml["port_tries"])
    assert SynthConfig.base_url == read_parameters(REPO_CONFIG / "synth.yaml")["base_url"] == \
        f"http://127.0.0.1:{LLM_PORT}/v1"
    assert parse_args(["--prompt", "a star", "--web", "9000"]).web == 9000
    for bad in (["--web", "0"], ["--bag", str(tmp_path)]):
        with pytest.raises(SystemExit):
            parse_args(["--prompt", "a star", *bad])


def test_the_graph_plan_has_the_synth_node_hear_the_sim_node_only_where_it_takes_the_offsets():
    """swarm_streams on the synth node where a holonomic sim node publishes lgpf/answered, never behind the
    diff-drive bridge (there no one does); the web view reads lgpf/poses in both."""
    from lgpf_bringup.processes import REPO_CONFIG
    from lgpf_bringup.graph import GraphPlan

    for dynamics, synth_streams in (("holonomic", True), ("diff_drive", False)):
        nodes = {n.label: n for n in GraphPlan(4, dynamics=dynamics, web=True).nodes(REPO_CONFIG)}
        assert nodes["synth_node"].parameters.get("swarm_streams", False) is synth_streams, dynamics
        assert nodes["web_view"].parameters["swarm_streams"] is True, dynamics


def test_lgpf_up_chooses_the_synth_nodes_llm_back_end_by_flag():
    from lgpf_bringup.processes import REPO_CONFIG
    from lgpf_bringup.up import parse_args, read_setup
    args = parse_args(["--prompt", "a circle", "--web", "--backend", "openai", "--model", "gemma3-270m",
                       "--llm-mode", "program"])
    synth, = [n for n in read_setup(args, REPO_CONFIG).plan.nodes(REPO_CONFIG) if n.label == "synth_node"]
    assert {k: synth.parameters[k] for k in ("backend", "model", "llm_mode")} == \
        {"backend": "openai", "model": "gemma3-270m", "llm_mode": "program"}
    assert "base_url" not in synth.parameters    # synth.yaml's: where lgpf-up's neighbour lgpf-llm-serve listens
    plain, = [n for n in read_setup(parse_args(["--prompt", "a circle"]), REPO_CONFIG).plan.nodes(REPO_CONFIG)
              if n.label == "synth_node"]
    assert "backend" not in plain.parameters
    with pytest.raises(SystemExit):
        parse_args(["--prompt", "a circle", "--backend", "gpt"])


def test_lgpf_up_says_where_the_view_is_only_once_it_accepts_connections(capsys):
    import socket

    from lgpf_bringup.monitor import announce_web

    class Monitor:
        web_url, web_announced = None, False
    monitor = Monitor()
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        monitor.web_url = f"http://127.0.0.1:{port}/"
        announce_web(monitor)                       # bound, not yet listening: nothing said
        assert capsys.readouterr().out == "" and not monitor.web_announced
        s.listen()
        announce_web(monitor)
        announce_web(monitor)                       # once
    assert capsys.readouterr().out == f"lgpf-up: live view on http://127.0.0.1:{port}/\n"
