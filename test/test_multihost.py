"""The swarm deployed on 11 hosts of one machine: a base host and 10 robot hosts, each a network
namespace of its own linked to a switch namespace by a veth pair (test/netns_lab.py; nothing attached to
the machine's own interfaces, checked), each running its own processes with their own DDS participants
(ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET and UDPv4 only inside those namespaces), discovering each other as a
field deployment does by default: through the base's Fast DDS discovery server (lgpf_bringup.deployment).
The base runs the discovery server, the synth node, the formation node, the pose relay and the sim node
standing in for the diff-drive robots and the tracker; robot host i runs /robot_i/policy and its one-robot
bridge. In order, on one set-up:

- a chained prompt published on the base ("the letter L, then a circle") is formed by the robots;
- with 2 % and with 10 % random loss on every robot link, a prompt is still formed, and with 30 % loss
  switched on and off in bursts of 2-5 s on every robot link it is formed with no two robots ever closer
  than 2R and no re-plan;
- one robot's link cut mid-formation: its bridge halts it within its watchdog, the base reports it lost
  on /diagnostics and the nine others form the re-planned shape; the link restored: it rejoins (same
  processes) and the ten form the shape again;
- the base killed mid-formation (its discovery server too): every robot's bridge halts its robot; the base
  restarted (the simulated robots where they stood): the robots rediscover it and resume the latest goals.

Times are printed (docs/DEPLOYMENT.md, benchmarks/results/multihost_test.txt). Needs root; skipped with
the reason elsewhere. Marker: multihost.
"""
import json
import os
import random
import re
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from netns_lab import NetnsLab
from helpers import PYTHON, seeded_config

from lgpf_bringup.processes import node_commands
from lgpf_bringup.deployment import (DISCOVERY_PORT, base_host_nodes, client_environment, discovery_mode,
                                     discovery_server_command, robot_host_nodes)
from lgpf_sim.world.metrics import completion_rate

pytestmark = pytest.mark.multihost

ROBOTS = 10
LOSS_TIMEOUT = 3.0
POSE_TIMEOUT = 0.5      # the bridges' watchdog (config/bridge.yaml)
HALT_MARGIN = 4.0       # on top of it: 23 processes share the machine's cores, a watchdog tick can come late
RADIUS = 0.15
FORM_TIMEOUT = 180.0
SETTLE = 1.5            # s from a goal set on the base to the sim node's reports being of it
HERE = Path(__file__).resolve().parent


class Swarm:
    """The lab, its processes, and what the probe on the base host saw (events.jsonl)."""

    def __init__(self, lab, workdir, robots=ROBOTS, discovery=None):
        self.lab, self.dir, self.k = lab, Path(workdir), robots
        self.config = seeded_config(self.dir)
        self.logs = self.dir / "logs"
        self.logs.mkdir()
        self.events_path, self.commands = self.dir / "events.jsonl", self.dir / "commands.jsonl"
        self.events, self._offset = [], 0
        self.base, self.robots, self.probe = [], {}, None
        self.starts = 0
        # the deployment's default discovery for hosts whose DDS crosses links (the lab's: SUBNET): a Fast DDS
        # discovery server on the base, every participant its client (the base's through loopback, as
        # base.launch.py sets it, the robots' through the base's address)
        self.discovery = discovery_mode(discovery, lab.env())
        server = self.discovery == "server"
        self.env = {h: client_environment(f"{'127.0.0.1' if h == 'base' else lab.addresses['base']}:{DISCOVERY_PORT}")
                    if server else {} for h in lab.hosts}

    def start_nodes(self, host, nodes):
        out = []
        for label, argv in node_commands(nodes, self.logs):
            self.starts += 1
            out.append(self.lab.start(host, argv, self.logs / f"{host}-{label}-{self.starts}.log", self.env[host]))
        return out

    def start_base(self, sim=None):
        """The base host's processes: the discovery server (with discovery: server) and its nodes."""
        self.starts += 1
        server = ([self.lab.start("base", discovery_server_command(DISCOVERY_PORT, {**os.environ, **self.lab.env()}),
                                  self.logs / f"base-discovery-server-{self.starts}.log")]
                  if self.discovery == "server" else [])
        self.base = server + self.start_nodes("base", self.base_nodes(sim))

    def base_nodes(self, sim=None):
        return base_host_nodes(self.k, self.config, synth={"loss_timeout": LOSS_TIMEOUT}, sim=sim)

    def start_robot(self, i):
        self.robots[i] = self.start_nodes(f"robot_{i}", robot_host_nodes(i, self.k, self.config))

    def start_probe(self, *options):
        self.probe = self.lab.start("base", [PYTHON, str(HERE / "multihost_probe.py"), "--robots", str(self.k),
                                             "--events", str(self.events_path), "--commands", str(self.commands),
                                             *options], self.logs / "base-probe.log", self.env["base"])

    # ---- what the probe saw -------------------------------------------------------------------
    def poll(self):
        if not self.events_path.exists():
            return self.events
        with open(self.events_path) as f:
            f.seek(self._offset)
            chunk = f.read()
        complete = chunk[:chunk.rfind("\n") + 1]
        self._offset += len(complete)
        self.events += [json.loads(line) for line in complete.splitlines() if line]
        return self.events

    def since(self, t, kind):
        return [e for e in self.poll() if e["t"] >= t and e["kind"] == kind]

    def status(self, t, name, hw=None):
        """The newest status of that name (and hardware id) after t, or None."""
        found = [e for e in self.since(t, "diag") if e["name"].startswith(name) and (hw is None or e["hw"] == hw)]
        return found[-1] if found else None

    def goals_after(self, t, count=None):
        found = [e for e in self.since(t, "goals") if count is None or len(e["goals"]) == count]
        return found[0] if found else None

    def formed_after(self, t, threshold=0.95):
        return next((e["t"] for e in self.since(t, "completion") if e["value"] >= threshold), None)

    def poses(self, t):
        snaps = [e["poses"] for e in self.since(t, "poses")]
        return snaps[-1] if snaps else None

    def prompt(self, text):
        with open(self.commands, "a") as f:
            f.write(json.dumps({"prompt": text}) + "\n")
        t = time.time()
        sent = wait(lambda: self.since(t - 1, "prompt"), 10, "the probe publishing the prompt")
        assert sent[-1]["subscribers"] >= 1, sent
        return t

    def alive(self, procs):
        return all(p.poll() is None for p in procs)

    def log_tail(self, procs, chars=1500):
        return "\n".join(f"--- {p.log_path}\n{Path(p.log_path).read_text()[-chars:]}" for p in procs)


def wait(condition, timeout, what):
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            pytest.fail(f"timed out after {timeout:.0f} s waiting for {what}")
        time.sleep(0.2)


def bursty_loss(lab, hosts, loss, burst, until, rng):
    """Switches `loss` on and off on every host's link, each on its own random schedule (each period lasts
    burst[0] to burst[1] s, from rng), until until() is true; the loss is off at the end. Packets dropped."""
    switch = {h: time.time() + rng.uniform(0, burst[1]) for h in hosts}
    lossy, dropped = dict.fromkeys(hosts, False), 0
    try:
        while not until():
            now = time.time()
            for h in hosts:
                if now >= switch[h]:
                    if lossy[h]:
                        dropped += lab.packets_dropped(h)
                    lossy[h] = not lossy[h]
                    lab.set_loss(h, loss if lossy[h] else 0.0)
                    switch[h] = now + rng.uniform(*burst)
            time.sleep(0.1)
    finally:
        for h in hosts:
            if lossy[h]:
                dropped += lab.packets_dropped(h)
                lab.set_loss(h, 0.0)
    return dropped


def collisions_since(swarm, t0):
    """Pair-steps closer than 2R the sim node counted for the goal sets it followed after t0 (its /diagnostics'
    count per goal set, cumulative, summed over the goal sets): a goal set's count includes its first steps,
    so t0 may lie after the goals' arrival (SETTLE: the sim's reports after it are of the new goals)."""
    total, last = 0, 0
    for e in swarm.since(t0, "diag"):
        if e["name"] != "lgpf_sim" or "collisions" not in e["values"]:
            continue
        value = int(e["values"]["collisions"])
        if value < last:        # a new goal set: its count starts again
            total += last
        last = value
    return total + last


def watchdog_halts(proc, robot, since):
    """Wall times of the bridge's watchdog halts of robot (its log lines) after since."""
    pattern = re.compile(r"\[(\d+\.\d+)\] \[[^\]]*\]: robot_%d halted: watchdog: pose stale" % robot)
    return [float(m.group(1)) for m in pattern.finditer(Path(proc.log_path).read_text()) if float(m.group(1)) >= since]


def form(swarm, t0, count=ROBOTS, what="the shape"):
    """Waits for a goal set of count goals published after t0 and its formation; (goals event, formed time)."""
    goals = wait(lambda: swarm.goals_after(t0, count), 30, f"{count} goals on the base")
    formed = wait(lambda: swarm.formed_after(goals["t"] + 1.0), FORM_TIMEOUT, what + " formed")
    return goals, formed


@pytest.fixture(scope="module")
def swarm(tmp_path_factory):
    reason = NetnsLab.unavailable()
    if reason:
        pytest.skip(f"multi-host test needs network namespaces: {reason}")
    hosts = ["base"] + [f"robot_{i}" for i in range(ROBOTS)]
    with NetnsLab(hosts) as lab:
        s = Swarm(lab, tmp_path_factory.mktemp("multihost"))
        t0 = time.time()
        s.start_probe()
        s.start_base()
        for i in range(ROBOTS):
            s.start_robot(i)
        s.t_start = t0
        yield s
        lab.check_isolated()      # still closed off from the machine after every fault


def test_hosts_discover_each_other_and_form_a_chained_prompt(swarm):
    t0 = swarm.t_start
    wait(lambda: all(swarm.status(t0, "lgpf_robot_bridge", f"/robot_{i}/bridge_node")
                     and swarm.status(t0, f"lgpf_policy robot_{i}") for i in range(ROBOTS))
         and swarm.status(t0, "lgpf_pattern_synth") and swarm.status(t0, "lgpf_formation"), 240,
         "every robot host's bridge and policy seen on the base host's /diagnostics")
    discovered = time.time()
    print(f"\n{ROBOTS} robot hosts + base ({swarm.discovery} discovery): every participant seen on the base {discovered - t0:.1f} s after start")
    bridge = swarm.status(t0, "lgpf_robot_bridge", "/robot_4/bridge_node")
    assert bridge["values"]["robot_id"] == "4", bridge
    t = swarm.prompt("the letter L, then a circle")
    first, formed_l = form(swarm, t, what="the letter L")
    second = wait(lambda: [e for e in swarm.since(formed_l, "goals")], 30, "the chain's second shape")[0]
    formed_circle = wait(lambda: swarm.formed_after(second["t"] + 1.0), FORM_TIMEOUT, "the circle formed")
    print(f"no loss: letter L formed in {formed_l - first['t']:.1f} s, then the circle in "
          f"{formed_circle - second['t']:.1f} s")
    assert all(swarm.alive(p) for p in [swarm.base, *swarm.robots.values()])


@pytest.mark.parametrize("loss, prompt", [(0.02, "the letter T"), (0.10, "the letter V")])
def test_formation_with_loss_on_every_robot_link(swarm, loss, prompt):
    reason = NetnsLab.loss_unavailable()
    if reason:
        pytest.skip(reason)
    robots = [f"robot_{i}" for i in range(ROBOTS)]
    for host in robots:
        swarm.lab.set_loss(host, loss)
    try:
        t = swarm.prompt(prompt)
        goals, formed = form(swarm, t, what=f"{prompt} at {loss:.0%} loss")
        dropped = sum(swarm.lab.packets_dropped(h) for h in robots)
    finally:
        for host in robots:
            swarm.lab.set_loss(host, 0.0)
    print(f"\n{loss:.0%} loss on every robot link: {prompt} formed in {formed - goals['t']:.1f} s "
          f"({dropped} packets dropped)")
    assert dropped > 0     # the loss was real


def test_no_contact_under_bursty_loss_on_every_robot_link(swarm):
    reason = NetnsLab.loss_unavailable()
    if reason:
        pytest.skip(reason)
    robots = [f"robot_{i}" for i in range(ROBOTS)]
    t = swarm.prompt("a square")
    goals = wait(lambda: swarm.goals_after(t, ROBOTS), 30, "10 goals")
    deadline = goals["t"] + FORM_TIMEOUT
    dropped = bursty_loss(swarm.lab, robots, 0.30, (2.0, 5.0),
                          lambda: swarm.formed_after(goals["t"] + 1.0) or time.time() > deadline, random.Random(31))
    formed = swarm.formed_after(goals["t"] + 1.0)
    assert formed, f"the square did not form within {FORM_TIMEOUT:.0f} s under bursty loss"
    time.sleep(2.0)             # the sim's count for the last steps reaches the probe (1 Hz diagnostics)
    contacts = collisions_since(swarm, goals["t"] + SETTLE)
    sets = [len(e["goals"]) for e in swarm.since(goals["t"], "goals")]
    print(f"\n30% bursty loss on every robot link: the square formed in {formed - goals['t']:.1f} s, "
          f"{contacts} pair-steps closer than 2R, goal sets {sets} ({dropped} packets dropped)")
    assert dropped > 0 and contacts == 0 and sets == [ROBOTS], (dropped, contacts, sets)


def test_link_cut_halts_the_robot_and_the_others_finish_then_it_rejoins(swarm):
    robot, host = 3, "robot_3"
    procs = swarm.robots[robot]
    pids = [p.pid for p in procs]
    t = swarm.prompt("a circle")
    goals = wait(lambda: swarm.goals_after(t, ROBOTS), 30, "10 goals")
    wait(lambda: swarm.since(goals["t"] + 2.0, "completion"), 30, "the robots under way")
    t_cut = time.time()
    swarm.lab.cut(host)
    try:
        cut_off(swarm, procs, t_cut)
    finally:
        t_restore = time.time()
        swarm.lab.restore(host)
    wait(lambda: (s := swarm.status(t_restore, "lgpf_pattern_synth")) and s["values"]["lost_robots"] == "",
         120, "robot_3 live again on the base")
    rejoined = time.time()
    back, formed_back = form(swarm, t_restore, ROBOTS, "the circle for 10 robots")
    print(f"link restored: robot_3 live again after {rejoined - t_restore:.1f} s, 10-robot circle formed "
          f"{formed_back - t_restore:.1f} s after the restore")
    assert [p.pid for p in procs] == pids and swarm.alive(procs), swarm.log_tail(procs)


def cut_off(swarm, procs, t_cut, robot=3, host="robot_3"):
    """While robot_3's link is cut: its halt, the base's report, the nine forming the re-planned shape."""
    bridge = procs[1]
    halts = wait(lambda: watchdog_halts(bridge, robot, t_cut), 30, "robot_3's bridge halting it")
    halt_latency = halts[0] - t_cut
    lost = wait(lambda: (s := swarm.status(t_cut, "lgpf_pattern_synth")) and s["values"]["lost_robots"] == host and s,
                30, "the base reporting robot_3 lost on /diagnostics")
    assert lost["level"] >= 1 and "re-planned for 9 of 10" in lost["message"], lost
    replanned, formed = form(swarm, t_cut, ROBOTS - 1, "the circle for 9 robots")
    # not driven blind: robot_3 stood where its last target left it while the others formed
    at_halt = np.array(swarm.poses(halts[0] + 0.5)[robot]) if swarm.poses(halts[0] + 0.5) else None
    now = np.array(swarm.poses(time.time() - 1.0)[robot])
    drift = float(np.linalg.norm(now - at_halt))
    print(f"\nlink cut: robot_3 halted {halt_latency:.2f} s after the cut (watchdog {POSE_TIMEOUT} s), "
          f"reported lost {lost['t'] - t_cut:.1f} s after, 9-robot circle formed {formed - t_cut:.1f} s after the cut; "
          f"robot_3 moved {drift:.3f} after its halt")
    assert halt_latency <= POSE_TIMEOUT + HALT_MARGIN, halt_latency
    assert drift < 0.05, drift


def test_base_killed_robots_halt_then_resume_the_latest_goals(swarm):
    t = swarm.prompt("the letter L")
    goals = wait(lambda: swarm.goals_after(t, ROBOTS), 30, "10 goals")
    latest = np.array(goals["goals"])
    wait(lambda: swarm.since(goals["t"] + 2.0, "completion"), 30, "the robots under way")
    t_kill = time.time()
    where = swarm.poses(t_kill - 1.0)
    for proc in swarm.base:          # the base host dies at once: no orderly shutdown
        os.killpg(proc.pid, signal.SIGKILL)
    for proc in swarm.base:
        swarm.lab.stop(proc)
    halted = wait(lambda: all(watchdog_halts(swarm.robots[i][1], i, t_kill) for i in range(ROBOTS)) and
                  [watchdog_halts(swarm.robots[i][1], i, t_kill)[0] for i in range(ROBOTS)], 30,
                  "every robot's bridge halting its robot")
    print(f"\nbase killed: every robot halted within {max(halted) - t_kill:.2f} s")
    assert max(halted) - t_kill <= POSE_TIMEOUT + HALT_MARGIN, halted
    # the base comes back; the simulated robots stand where they were (a real robot would not move)
    where = swarm.poses(t_kill - 0.6) or where
    t_back = time.time()
    swarm.start_base(sim={"start_positions": [float(v) for xy in where for v in xy]})

    def completion_now():
        poses = swarm.poses(time.time() - 1.0)
        if not poses or any(p is None for p in poses):
            return None
        return completion_rate(np.array(poses), latest, RADIUS) >= 0.9 and time.time()
    resumed = wait(completion_now, FORM_TIMEOUT, "the robots resuming the latest goals (completion >= 0.9)")
    print(f"base restarted: the robots covered 0.9 of the latest goals {resumed - t_back:.1f} s after the restart")
    assert all(swarm.alive(p) for p in swarm.robots.values())
