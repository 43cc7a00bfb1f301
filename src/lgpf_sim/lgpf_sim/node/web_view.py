"""The live web view's core (ROS-free): what the page shows, and the HTTP/WebSocket server that shows it.

`WebViewState` keeps the swarm as the ROS topics last described it (goals, robot poses, completion over
time, the chain's progress, each node's health from /diagnostics) and the prompts typed in the page until
the synth node answers them; `WebViewServer` serves one page on a loopback address with aiohttp: the page
(`lgpf_sim/node/web/`), plotly.js read from the installed `plotly` package (no CDN, nothing vendored), and a
WebSocket `/ws` that pushes a snapshot of the state a few times a second and takes the prompts. The web
node (`lgpf_sim.node.web_node`) only turns messages into calls on WebViewState.

A typed prompt is answered to the page that typed it: the synth node names the prompt it worked on in
its diagnostic values ("prompt", shortened as lgpf_pattern_synth.errors.shorten does), so an ERROR
naming that prompt is the refusal of that prompt, and an OK naming it once it publishes is its acceptance.
The synth node's newest refusal, whoever sent the prompt, is also in every page's state ("refusal"), so
every viewer sees it; and each goal set carries the label the synth node gave it ("goals_prompt": the
part of the prompt that made it).

The server listens on the first free port of port, port + 1, ... (tries ports): a second swarm's view
beside the first takes the next one. When none is free the error names the processes holding them.
"""
from __future__ import annotations

import asyncio
import errno
import itertools
import json
import threading
import time
from collections import deque
from dataclasses import dataclass
from importlib import resources
from typing import Callable

import numpy as np

from lgpf_sim.world import metrics

SYNTH_STATUS_PREFIX = "lgpf_pattern_synth"
STATUS_NAME = "lgpf_web_view"
"""The view's own /diagnostics status: OK with value url once its server accepts connections."""
DEFAULT_PORT = 8088
"""Not 8080: that is lgpf-llm-serve's (and llama.cpp's) port, the synth node's default base_url."""
PORT_TRIES = 10
MAX_PROMPT_CHARS = 2000
LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}


class PromptRefused(ValueError):
    """A prompt the page refuses before it reaches the synth node (empty, too long)."""


def check_prompt(text) -> str:
    """The prompt to publish, stripped; PromptRefused with a readable reason otherwise."""
    if not isinstance(text, str):
        raise PromptRefused("the prompt must be text")
    text = text.strip()
    if not text:
        raise PromptRefused("type a shape description first, e.g. \"the letter R, then a heart\"")
    if len(text) > MAX_PROMPT_CHARS:
        raise PromptRefused(f"the prompt has {len(text)} characters; at most {MAX_PROMPT_CHARS} are sent")
    return text


def names_prompt(shown: str, prompt: str) -> bool:
    """Whether the synth node's shortened "prompt" value names this prompt ('first chars… (n characters)')."""
    if shown == prompt:
        return True
    head, sep, tail = shown.partition("… (")
    return bool(sep) and prompt.startswith(head) and tail == f"{len(prompt)} characters)"


def colliding_pairs(positions: np.ndarray, radius: float) -> list[tuple[int, int]]:
    """Robot pairs (i < j) closer than 2R (strict, lgpf_sim.world.metrics.colliding_pairs, a spatial index at
    large K); NaN rows (robots not seen yet) skipped."""
    pos = np.asarray(positions, float)
    seen = np.flatnonzero(np.all(np.isfinite(pos), axis=1))
    pairs = seen[metrics.colliding_pairs(pos[seen], radius)] if len(seen) else np.zeros((0, 2), int)
    return list(zip(pairs[:, 0].tolist(), pairs[:, 1].tolist()))


@dataclass
class PendingPrompt:
    client: int
    text: str
    sent: float
    taken: bool = False
    """The synth node has said it is synthesizing this prompt: its next answer naming it is this one's
    (an answer to an earlier, equal prompt, repeated by the node's status timer, is not)."""
    stamp: str | None = None
    """The synth node's goals_stamp when it took the prompt: a newer one means its goals are published."""


@dataclass
class WebViewState:
    """Thread-safe: ROS callbacks write, the server's thread reads snapshots and submits prompts."""
    robots: int
    half_width: float = 3.0
    radius: float = 0.15
    history_seconds: float = 600.0
    clock: Callable[[], float] = time.monotonic
    health_stale_after: float = 5.0
    """Seconds without a status from a node before the page shows it STALE."""
    take_timeout: float = 20.0
    """Seconds a typed prompt may wait for the synth node to say it is synthesizing it before the page
    is told that nobody took it."""
    history_step: float = 0.5
    """Seconds between the chart's points (a newer completion within it replaces the newest point's value),
    so a page receives at most history_seconds / history_step points however fast completion comes."""

    def __post_init__(self):
        if not (isinstance(self.robots, int) and self.robots >= 1):
            raise ValueError(f"robots must be an integer >= 1, got {self.robots!r}")
        self.lock = threading.Lock()
        self.t0 = self.clock()
        self.positions = np.full((self.robots, 2), np.nan)
        self.goals = np.zeros((0, 2))
        self.goals_stamp = ""
        self.goal_sets = 0
        self.labels: dict[int, str] = {}     # goal set index -> the synth node's label of it
        self.refusal: dict | None = None     # the synth node's newest refusal, for every page
        self.completion: float | None = None
        self.history: deque = deque()          # (t, completion, goal set index)
        self.health: dict[str, dict] = {}
        self.chain = {"shape": None, "shapes": None, "message": "waiting for a prompt", "prompt": None}
        self.pending: list[PendingPrompt] = []
        self.answers: list[tuple[int, dict]] = []   # (client, answer) not yet sent

    # ---- from the topics ------------------------------------------------------------------------
    def on_goals(self, goals, stamp: str = "") -> None:
        """A goal set; stamp its header stamp ("sec.nanosec", as the synth node's goals_stamp names it)."""
        with self.lock:
            self.goals = np.asarray(goals, float).reshape(-1, 2)
            self.goals_stamp = stamp
            self.goal_sets += 1
            self.completion = None

    def on_pose(self, i: int, x: float, y: float) -> None:
        if 0 <= i < self.robots:
            with self.lock:
                self.positions[i] = (x, y)

    def on_poses(self, xy) -> None:
        """Every robot's position at once, robot i's in row i ([n, 2]; rows beyond the robots drawn ignored)."""
        xy = np.asarray(xy, float).reshape(-1, 2)[:self.robots]
        with self.lock:
            self.positions[:len(xy)] = xy

    def on_completion(self, value: float) -> None:
        with self.lock:
            now = self.clock() - self.t0
            self.completion = float(value)
            last = self.history[-1] if self.history else None
            if last is not None and last[2] == self.goal_sets and now - last[0] < self.history_step:
                self.history[-1] = (last[0], float(value), self.goal_sets)
            else:
                self.history.append((now, float(value), self.goal_sets))
            while self.history and self.history[0][0] < now - self.history_seconds:
                self.history.popleft()

    def on_status(self, name: str, level: int, message: str, values: dict) -> None:
        """One DiagnosticStatus (level 0 OK .. 3 STALE)."""
        now = self.clock()
        with self.lock:
            self.health[name] = {"level": int(level), "message": message, "seen": now}
            if not name.startswith(SYNTH_STATUS_PREFIX):
                return
            # the chain's progress: a refusal keeps the current chain going, and so does a prompt in synthesis
            if values.get("shape") and values.get("shapes") and level < 2 and not message.startswith("synthesizing"):
                self.chain.update(shape=int(values["shape"]), shapes=int(values["shapes"]), message=message)
            if values.get("goals_prompt") and values.get("goals_stamp") == self.goals_stamp and self.goal_sets:
                self.labels.setdefault(self.goal_sets, values["goals_prompt"])
                for k in [k for k in self.labels if k < self.goal_sets - 100]:   # long gone from the chart
                    del self.labels[k]
            shown = values.get("prompt")
            if level >= 2 and shown is not None:
                if self.refusal is None or (self.refusal["prompt"], self.refusal["error"]) != (shown, message):
                    self.refusal = {"prompt": shown, "error": message, "at": round(now - self.t0, 1)}
            elif message.startswith("synthesizing"):
                self.refusal = None   # a newer prompt is in synthesis
            if shown is None:
                return
            named = [p for p in self.pending if names_prompt(shown, p.text)]
            stamp = values.get("goals_stamp")
            if level < 2 and message.startswith("synthesizing"):
                for p in named:
                    p.taken, p.stamp = True, stamp
                return
            if level >= 2:
                answer, done = {"type": "prompt_error", "error": message}, [p for p in named if p.taken]
            elif level == 0:   # accepted once the goals are out (a WARN, e.g. waiting for the LLM, is not an answer)
                answer, done = {"type": "prompt_accepted", "message": message}, [
                    p for p in named if p.taken and stamp and stamp != p.stamp]
                if done:
                    self.chain["prompt"] = shown
            else:
                return
            for p in done:
                self.pending.remove(p)
                self.answers.append((p.client, {**answer, "prompt": p.text}))

    # ---- from the page --------------------------------------------------------------------------
    def submit_prompt(self, client: int, text) -> str:
        """The checked prompt (the caller publishes it), remembered until the synth node answers it."""
        text = check_prompt(text)
        with self.lock:
            self.pending.append(PendingPrompt(client, text, self.clock()))
            del self.pending[:-50]   # a page that types without end cannot grow this
        return text

    def withdraw_prompt(self, client: int, text: str) -> None:
        """The prompt was not published after all (the caller tells the page why)."""
        with self.lock:
            for p in self.pending:
                if p.client == client and p.text == text:
                    self.pending.remove(p)
                    break

    def take_answers(self, client: int) -> list[dict]:
        """The answers for client's prompts since the last call, including the prompts nobody took."""
        now = self.clock()
        with self.lock:
            for p in [p for p in self.pending if p.client == client and not p.taken
                      and now - p.sent > self.take_timeout]:
                self.pending.remove(p)
                self.answers.append((client, {"type": "prompt_error", "prompt": p.text, "error":
                                              f"no synth node took the prompt within {self.take_timeout:g} s "
                                              f"(is lgpf_pattern_synth's synth_node running?)"}))
            mine = [a for c, a in self.answers if c == client]
            self.answers = [(c, a) for c, a in self.answers if c != client]
        return mine

    def forget_client(self, client: int) -> None:
        with self.lock:
            self.pending = [p for p in self.pending if p.client != client]
            self.answers = [(c, a) for c, a in self.answers if c != client]

    # ---- to the page ----------------------------------------------------------------------------
    def snapshot(self) -> dict:
        now = self.clock()
        with self.lock:
            pos = self.positions.copy()
            pairs = colliding_pairs(pos, self.radius)
            return {
                "type": "state",
                "t": round(now - self.t0, 2),
                "arena": {"half_width": self.half_width, "radius": self.radius},
                "robots": [None if not np.all(np.isfinite(p)) else [round(float(p[0]), 4), round(float(p[1]), 4)]
                           for p in pos],
                "goals": [[round(float(x), 4), round(float(y), 4)] for x, y in self.goals],
                "goal_sets": self.goal_sets,
                "labels": {str(k): v for k, v in self.labels.items()},
                "label": self.labels.get(self.goal_sets),
                "refusal": None if self.refusal is None else dict(self.refusal),
                "collisions": [list(p) for p in pairs],
                "completion": self.completion,
                "history": [[round(t, 2), round(c, 4), k] for t, c, k in self.history],
                "chain": dict(self.chain),
                "health": {name: {"level": LEVELS.get(h["level"], str(h["level"])) if now - h["seen"]
                                  <= self.health_stale_after else "STALE", "message": h["message"],
                                  "age": round(now - h["seen"], 1)} for name, h in sorted(self.health.items())},
            }


# -------------------------------------------------------------------------------------------------
# the server
# -------------------------------------------------------------------------------------------------
def page_file(name: str) -> bytes:
    return (resources.files("lgpf_sim") / "node" / "web" / name).read_bytes()


def favicon_ico() -> bytes:
    """The tab icon: a goal ring around a robot, drawn with Pillow and saved as an .ico."""
    import io

    from PIL import Image, ImageDraw
    img = Image.new("RGBA", (32, 32), (0, 0, 0, 0))
    d = ImageDraw.Draw(img)
    d.ellipse([2, 2, 29, 29], outline=(20, 150, 40, 255), width=3)
    d.ellipse([10, 10, 21, 21], fill=(40, 90, 220, 255))
    out = io.BytesIO()
    img.save(out, format="ICO", sizes=[(32, 32), (16, 16)])
    return out.getvalue()


def plotly_js() -> str:
    """plotly.js from the installed plotly package (plotly.offline.get_plotlyjs reads its bundled file)."""
    from plotly.offline import get_plotlyjs
    return get_plotlyjs()


class WebViewServer:
    """aiohttp on its own thread and event loop: GET / (the page), /app.js, /app.css, /plotly.min.js,
    /favicon.ico, /state (the snapshot as JSON) and the WebSocket /ws. publish(prompt) is called (from the
    server's thread) for each checked prompt; it may raise PromptRefused, which the page is shown.
    It listens on the first free port of port .. port + tries - 1 (port 0: any free one)."""

    def __init__(self, state: WebViewState, publish: Callable[[str], None], host: str = "127.0.0.1",
                 port: int = DEFAULT_PORT, period: float = 0.2, tries: int = 1):
        if not (isinstance(tries, int) and tries >= 1):
            raise ValueError(f"tries must be an integer >= 1, got {tries!r}")
        self.state, self.publish, self.host, self.port, self.period = state, publish, host, port, period
        self.tries = 1 if port == 0 else min(tries, 65536 - port)
        self.loop: asyncio.AbstractEventLoop | None = None
        self.thread: threading.Thread | None = None
        self.runner = None
        self.clients = itertools.count(1)
        self._started = threading.Event()
        self._error: BaseException | None = None
        self._plotly: bytes | None = None
        self._icon: bytes | None = None
        self.taken: list[str] = []
        """Why each port tried before the one taken was passed over ('127.0.0.1:8088 is in use by ...')."""

    def app(self):
        from aiohttp import web
        app = web.Application()
        static = {"/": ("index.html", "text/html"), "/app.js": ("app.js", "text/javascript"),
                  "/app.css": ("app.css", "text/css")}

        def page(name, kind):
            async def handler(request):
                return web.Response(body=page_file(name), content_type=kind, charset="utf-8")
            return handler

        for route, (name, kind) in static.items():
            app.router.add_get(route, page(name, kind))

        async def plotly(request):
            if self._plotly is None:
                self._plotly = plotly_js().encode()
            return web.Response(body=self._plotly, content_type="text/javascript", charset="utf-8",
                                headers={"Cache-Control": "max-age=3600"})

        async def icon(request):
            if self._icon is None:
                self._icon = favicon_ico()
            return web.Response(body=self._icon, content_type="image/x-icon",
                                headers={"Cache-Control": "max-age=86400"})

        app.router.add_get("/plotly.min.js", plotly)
        app.router.add_get("/favicon.ico", icon)
        app.router.add_get("/state", self.state_json)
        app.router.add_get("/ws", self.websocket)
        return app

    async def state_json(self, request):
        from aiohttp import web
        return web.json_response(self.state.snapshot())

    async def websocket(self, request):
        from aiohttp import WSMsgType, web
        ws = web.WebSocketResponse(heartbeat=10.0)
        await ws.prepare(request)
        client = next(self.clients)

        async def push():
            while not ws.closed:
                await ws.send_str(json.dumps(self.state.snapshot()))
                for answer in self.state.take_answers(client):
                    await ws.send_str(json.dumps(answer))
                await asyncio.sleep(self.period)

        pusher = asyncio.ensure_future(push())
        try:
            async for msg in ws:
                if msg.type != WSMsgType.TEXT:
                    continue
                try:
                    data = json.loads(msg.data)
                except json.JSONDecodeError:
                    data = None
                typed = data.get("prompt") if isinstance(data, dict) else None
                try:
                    text = self.state.submit_prompt(client, typed)
                except PromptRefused as e:
                    await ws.send_str(json.dumps({"type": "prompt_error", "error": str(e), "prompt": typed}))
                    continue
                try:
                    self.publish(text)
                except PromptRefused as e:
                    self.state.withdraw_prompt(client, text)
                    await ws.send_str(json.dumps({"type": "prompt_error", "error": str(e), "prompt": text}))
                    continue
                await ws.send_str(json.dumps({"type": "prompt_sent", "prompt": text}))
        finally:
            pusher.cancel()
            self.state.forget_client(client)
        return ws

    # ---- life cycle ----------------------------------------------------------------------------
    def start(self, timeout: float = 10.0) -> int:
        """Serves in a background thread; returns the bound port. OSError naming the processes that hold
        them when every port tried is taken."""
        self.thread = threading.Thread(target=self._run, name="web_view", daemon=True)
        self.thread.start()
        if not self._started.wait(timeout):
            raise RuntimeError(f"the web server did not start within {timeout:g} s")
        if self._error is not None:
            raise self._error
        return self.port

    def _run(self):
        from aiohttp import web
        self.loop = asyncio.new_event_loop()
        asyncio.set_event_loop(self.loop)
        try:
            self.runner = web.AppRunner(self.app(), handle_signals=False, access_log=None, shutdown_timeout=1.0)
            self.loop.run_until_complete(self.runner.setup())
            self.port = self._listen(web)
        except BaseException as e:  # reported to start()'s caller, e.g. the port in use
            self._error = e
            self._started.set()
            return
        self._started.set()
        self.loop.run_forever()
        self.loop.run_until_complete(self.runner.cleanup())
        self.loop.close()

    def _listen(self, web) -> int:
        from lgpf_ros.ports import taken_message
        taken = []
        for port in range(self.port, self.port + self.tries):
            site = web.TCPSite(self.runner, self.host, port)
            try:
                self.loop.run_until_complete(site.start())
            except OSError as e:
                if e.errno != errno.EADDRINUSE:
                    raise
                taken.append(taken_message(self.host, port))
                continue
            self.taken = taken
            return self.runner.addresses[0][1]
        raise OSError(errno.EADDRINUSE, "no free port for the live view: " + "; ".join(taken)
                      + ("" if self.tries == 1 else f" (ports {self.port}..{self.port + self.tries - 1} tried)")
                      + "; pick another with port (lgpf-up --web PORT), 0 for any free one")

    def stop(self, timeout: float = 5.0) -> None:
        if self.loop is not None and self.loop.is_running():
            self.loop.call_soon_threadsafe(self.loop.stop)
        if self.thread is not None:
            self.thread.join(timeout)
