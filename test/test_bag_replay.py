"""Recordings as rosbag2 MCAP: `lgpf-up --bag` writes the run's topics with the rosbags writer; the
bag is read back with mcap-ros2-support (another library, from the MCAP file alone) and with rosbags'
own reader, the two agree with each other and with the live run, and `lgpf-replay` recomputes the
live run's four metrics from the bag exactly. The same run serves the live view (`lgpf-up --web`), where
a second prompt is typed: lgpf-up's lines, its metrics and the replay label each goal set with the prompt
that made it."""
import asyncio
import json
import os
import signal
import socket
import subprocess

import httpx
import numpy as np
import pytest
import yaml
from conftest import wait_for
from PIL import Image
from helpers import PYTHON, REPO, seeded_config

from lgpf_pattern_synth import SynthConfig, synthesize
from lgpf_bringup.bag import BagError, RunBagWriter, read_messages, swarm_topics

BIN = os.path.dirname(PYTHON)   # the console scripts lgpf-up and lgpf-replay, as a user runs them
METRICS = ("completion", "collisions", "inter_agent_distance", "time_to_formation")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_bag_goes_into_a_new_directory_and_reads_back_field_by_field(tmp_path):
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import serialize_message

    with pytest.raises(BagError, match="exists"):
        RunBagWriter(tmp_path, swarm_topics(1))
    writer = RunBagWriter(tmp_path / "bag", swarm_topics(2), {"robots": 2})
    for n in range(3):
        msg = PoseStamped()
        msg.header.stamp.sec, msg.header.stamp.nanosec = n, 5
        msg.pose.position.x, msg.pose.position.y = 0.5 * n, -1.25
        writer.write("/robot_1/pose", serialize_message(msg), t_ns=1000)   # equal times still keep their order
    writer.close()
    got = list(read_messages(tmp_path / "bag"))
    assert [m.topic for m in got] == ["/robot_1/pose"] * 3
    assert [m.log_time_ns for m in got] == [1000, 1001, 1002]
    assert [(m.message.header.stamp.sec, m.message.pose.position.x, m.message.pose.position.y) for m in got] == \
        [(0, 0.0, -1.25), (1, 0.5, -1.25), (2, 1.0, -1.25)]
    info = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["storage_identifier"] == "mcap" and info["message_count"] == 3
    from mcap.reader import make_reader      # what Foxglove needs: ROS 2 schemas and CDR messages
    with open(next((tmp_path / "bag").glob("*.mcap")), "rb") as f:
        summary = make_reader(f).get_summary()
    assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
    assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
    assert "geometry_msgs/msg/PoseStamped" in {s.name for s in summary.schemas.values()}
    with pytest.raises(BagError, match="no .mcap file"):
        list(read_messages(tmp_path))
    bad = subprocess.run([os.path.join(BIN, "lgpf-replay"), str(tmp_path / "nothing")], capture_output=True, text=True)
    assert bad.returncode == 2 and "no .mcap file" in bad.stderr


async def type_prompt(ws_url, text):
    """Sends a prompt as the live view's page does and waits for the page's answer that it went out."""
    import aiohttp
    async with aiohttp.ClientSession() as session, session.ws_connect(ws_url) as ws:
        await ws.send_str(json.dumps({"prompt": text}))
        while True:
            m = json.loads((await ws.receive(timeout=30)).data)
            if m["type"] == "prompt_sent":
                return
            assert m["type"] == "state", m


def _rosbags_messages(path):
    """topic -> [decoded message] with rosbags' own reader and CDR decoder (the writer's library)."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    out = {}
    with Reader(path) as reader:
        for connection, _, raw in reader.messages():
            out.setdefault(connection.topic, []).append(store.deserialize_cdr(raw, connection.msgtype))
    return out


def test_a_recorded_run_reads_back_and_replays_to_the_live_metrics(ros_domain, tmp_path):
    k, bag, port = 10, tmp_path / "run_bag", free_port()
    # --hold 20: the formed circle stays up 20 simulated seconds, so the page is polled while the run is
    # still live however fast the circle forms (a run that ends first would fail the page check)
    cmd = [os.path.join(BIN, "lgpf-up"), "--robots", str(k), "--prompt", "a circle", "--formed-at", "0.8",
           "--hold", "20", "--rate-factor", "4", "--lockstep", "--timeout", "150", "--config-dir", str(seeded_config(tmp_path)),
           "--metrics-json", str(tmp_path / "live.json"), "--log-dir", str(tmp_path / "logs"),
           "--bag", str(bag), "--web", str(port)]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    try:
        def page_state():
            assert proc.poll() is None, proc.stdout.read()
            try:
                state = httpx.get(f"http://127.0.0.1:{port}/state", timeout=2).json()
            except httpx.HTTPError:
                return None
            # the circle under way (completion > 0: its steps are recorded) before the next prompt replaces it
            return state if len(state["goals"]) == k and all(state["robots"]) and (state["completion"] or 0) > 0 \
                else None
        seen = wait_for(page_state, 90, interval=0.5, message="the live view showing the circle under way")
        assert seen["arena"]["half_width"] == 3.0
        asyncio.run(type_prompt(f"http://127.0.0.1:{port}/ws", "the letter E"))   # as a person on the page
        out, _ = proc.communicate(timeout=150)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(timeout=30)
    assert proc.returncode == 0, out
    assert f"messages recorded in {bag}" in out
    assert f"lgpf-up: live view on http://127.0.0.1:{port}/" in out
    assert "shape 1/1 'the letter E': 10 goals" in out and "shape 1/1 'the letter E' formed" in out, out
    live = json.loads((tmp_path / "live.json").read_text())
    assert [s["shape"] for s in live["shapes"]] == ["a circle", "the letter E"]

    # mcap-ros2-support (lgpf_bringup.bag.read_messages) and rosbags' reader see the same messages
    mcap = {}
    for m in read_messages(bag):
        mcap.setdefault(m.topic, []).append(m.message)
    other = _rosbags_messages(bag)
    assert {t: len(v) for t, v in mcap.items()} == {t: len(v) for t, v in other.items()}
    for i in range(k):
        a, b = mcap[f"/robot_{i}/pose"], other[f"/robot_{i}/pose"]
        assert [(m.header.stamp.sec, m.header.stamp.nanosec, m.pose.position.x, m.pose.position.y) for m in a] == \
               [(m.header.stamp.sec, m.header.stamp.nanosec, m.pose.position.x, m.pose.position.y) for m in b]
        assert len(a) >= live["shapes"][0]["steps"] // 2   # best effort: most steps of each robot are there
        assert len(mcap[f"/robot_{i}/velocity_offset"]) > 0
    assert [m.data for m in mcap["/lgpf/prompt"]][0] == "a circle" and mcap["/lgpf/prompt"][-1].data == "the letter E"
    goals = np.array([(p.position.x, p.position.y) for p in mcap["/lgpf/goals"][0].poses])
    assert np.allclose(goals, synthesize("a circle", SynthConfig(robots=k)), atol=1e-9)
    assert any(s.name.startswith("lgpf_pattern_synth") for m in mcap["/diagnostics"] for s in m.status)
    assert len(mcap["/lgpf/markers"]) > 0 and len(mcap["/lgpf/completion"]) > 0
    # one timeline: /clock recorded; log times are sim time, and every header stamp lies on it
    clock = [m for m in read_messages(bag, topics=["/clock"])]
    assert len(clock) > 10 and all(m.log_time_ns >= m.message.clock.sec * 10**9 + m.message.clock.nanosec
                                   for m in clock)
    end_ns = clock[-1].log_time_ns
    assert end_ns < 10**6 * 10**9     # simulated seconds from 0, not the wall clock's epoch
    stamped = [m for m in read_messages(bag) if hasattr(m.message, "header")]
    assert {m.topic for m in stamped} >= {"/robot_0/pose", "/robot_0/velocity_offset", "/lgpf/goals", "/diagnostics"}
    for m in stamped:
        t = m.message.header.stamp.sec * 10**9 + m.message.header.stamp.nanosec
        if m.topic == "/lgpf/goals" and t > end_ns:
            continue   # a goal set published before the first /clock is stamped by the system clock (synth node)
        if t == 0:
            continue   # a node on sim time that has not received its first /clock yet stamps 0 (ROS's "no time")
        assert t <= end_ns + 10**9 and t >= m.log_time_ns - 5 * 10**9, (m.topic, t, m.log_time_ns)
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]   # `ros2 bag info`
    assert info["storage_identifier"] == "mcap" and info["relative_file_paths"][0].endswith(".mcap")
    assert {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]
            if t["message_count"]} == {t: len(v) for t, v in mcap.items()}

    # lgpf-replay: the same four metrics, per shape, and the drawing
    replay = subprocess.run([os.path.join(BIN, "lgpf-replay"), str(bag), "--json", "--record", str(tmp_path / "r.gif")],
                            cwd=REPO, capture_output=True, text=True, timeout=300)
    assert replay.returncode == 0, replay.stderr
    again = json.loads(replay.stdout)
    assert {m: again[m] for m in METRICS} == {m: live[m] for m in METRICS}
    assert [{key: s[key] for key in ("shape", "goals", "steps", *METRICS)} for s in live["shapes"]] == again["shapes"]
    with Image.open(tmp_path / "r.gif") as gif:
        assert gif.n_frames > 10
    assert (tmp_path / "r.png").is_file()
