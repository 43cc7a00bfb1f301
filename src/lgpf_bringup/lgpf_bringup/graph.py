"""The simulated LGPF graph described once (ROS-free): which node processes run, their names and
namespaces, their parameter files and the values set on top. `lgpf-up` turns it into command lines,
`ros2 launch lgpf_bringup sim.launch.py` into launch_ros Node actions, so the two cannot drift.

Every parameter file holds one `/**` section and each node is given the swarm file and its own file,
then the values set here: within `/**` the later file wins and `-p name:=value` wins over all files.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from lgpf_ros.parameter_files import NODE_FILES, SWARM_FILE, read_parameters
from lgpf_sim.world.config import deployed_world
from lgpf_bringup import options

ARENA_DENSITY_ROBOTS = 30
"""Beyond this many robots the arena grows (half-width x sqrt(K / 30)), so that a swarm keeps the density of
the paper's densest (K = 30 in swarm.yaml's arena) and any K has room to start and to form."""

PACKAGES = {"synth_node": "lgpf_pattern_synth", "sim_node": "lgpf_sim", "policy_node": "lgpf_policy",
            "policy_container": "lgpf_policy", "bridge_node": "lgpf_robot_bridge",
            "formation_node": "lgpf_robot_bridge", "pose_relay": "lgpf_robot_bridge", "web_view": "lgpf_sim"}


@dataclass
class GraphNode:
    """One process of the graph."""
    label: str
    """Unique within the graph (log file names): synth_node, sim_node, policy_3, policy_container, ..."""
    executable: str
    namespace: str
    """Relative to the graph's namespace: '' (swarm level) or 'robot_<i>'."""
    files: list[Path]
    parameters: dict

    @property
    def package(self) -> str:
        return PACKAGES[self.executable]


@dataclass
class GraphPlan:
    robots: int
    dynamics: str = "holonomic"
    processes: str = "container"
    rate_factor: float | None = None
    checkpoint: str | None = None
    completion_threshold: float | None = None
    hold_time: float | None = None
    sim_overrides: dict = field(default_factory=dict)
    bridge_mode: str = "target_position"
    lockstep: bool = False
    action: str | None = None
    seed: int | None = None
    """Sampled policies: robot i draws from seed + i (None: the parameter file's)."""
    shield: bool = False
    assist: float | bool | None = None
    """Finishing assist on the sim node or, diff-drive, the bridge: a patience in seconds turns it on,
    False off, None leaves the parameter files' choice (bridge.yaml and sim.yaml: off)."""
    web: int | bool = False
    """The live web view (lgpf_sim.node.web_node): False none, True on web.yaml's port (or the next free one
    of its port_tries), a number that port alone."""
    synth_overrides: dict = field(default_factory=dict)
    """Synth node parameters over synth.yaml's (backend, base_url, model, llm_mode: lgpf-up's flags)."""
    half_width: float | None = None
    """The arena's half-width on every node; None: swarm.yaml's, grown beyond ARENA_DENSITY_ROBOTS robots."""
    world: dict = field(init=False, default_factory=dict)
    """The observation the checkpoint reads (options.checkpoint_world), set on every node that observes."""

    def __post_init__(self):
        """ValueError for a value the option does not take (lgpf_bringup.options, as the launch file and
        lgpf-up check it); then the checkpoint's observation (a checkpoint that does not load is refused)."""
        for name in options.GRAPH_OPTIONS.keys() - {"checkpoint"}:   # checkpoint_world below loads it
            field_name = options.PLAN_FIELDS.get(name, name)
            if hasattr(self, field_name):
                options.check(name, getattr(self, field_name))
        if self.robots is None:
            raise ValueError("robots must be an integer >= 1, got None")
        self.world = options.checkpoint_world(self.checkpoint)

    def arena_half_width(self, config_dir: Path) -> float:
        """The half-width every node is given: half_width, else config_dir/swarm.yaml's grown for K robots."""
        if self.half_width is not None:
            return float(self.half_width)
        files = float(read_parameters(Path(config_dir) / SWARM_FILE).get("half_width", deployed_world().half_width))
        return deployed_world().replace(half_width=files).for_robots(self.robots, ARENA_DENSITY_ROBOTS).half_width

    def nodes(self, config_dir: Path) -> list[GraphNode]:
        """Every process of the graph, with the parameter files of config_dir it reads."""
        config_dir = Path(config_dir)

        def files(executable):
            return [p for p in (config_dir / SWARM_FILE, config_dir / NODE_FILES[executable]) if p.is_file()]

        robots = {"robots": self.robots, "half_width": self.arena_half_width(config_dir)}
        # the sim node publishes the clock: the policies and the view stamp their messages in simulated time
        policy = {**robots, **self.world, "use_sim_time": True}
        for name, value in (("checkpoint", self.checkpoint), ("action", self.action), ("seed", self.seed)):
            if value not in (None, ""):
                policy[name] = value
        sim = {**robots, **self.world, "dynamics": self.dynamics, "diff_drive.drive_input": self.bridge_mode,
               **self.sim_overrides}
        if self.rate_factor is not None:
            sim["rate_factor"] = float(self.rate_factor)
        if self.lockstep:
            sim["lockstep"] = True
        # the shield and the assist act where the velocity offsets are turned into motion
        safety = {"shield": True} if self.shield else {}
        if self.assist is False:
            safety["assist"] = False
        elif self.assist is not None:
            safety.update({"assist": True} if self.assist is True
                          else {"assist": True, "assist_patience": float(self.assist)})
        bridge = {**robots, **self.world, "mode": self.bridge_mode, "use_sim_time": True}
        (bridge if self.dynamics == "diff_drive" else sim).update(safety)
        # the sim node publishes the clock: chain hold times and bridge halts run on simulated time
        # the synth node hears the swarm on the sim node's lgpf/poses and lgpf/answered where the sim node takes the
        # offsets (holonomic), so each robot topic has one reader; the web view reads lgpf/poses
        synth = {**robots, "use_sim_time": True, **({"swarm_streams": True} if self.dynamics == "holonomic" else {}),
                 **self.synth_overrides}
        if self.completion_threshold is not None:
            synth["completion_threshold"] = float(self.completion_threshold)
        if self.hold_time is not None:
            synth["hold_time"] = float(self.hold_time)

        out = [GraphNode("synth_node", "synth_node", "", files("synth_node"), synth),
               GraphNode("sim_node", "sim_node", "", files("sim_node"), sim)]
        if self.processes == "container":
            out.append(GraphNode("policy_container", "policy_container", "", files("policy_container"), policy))
        else:
            out += [GraphNode(f"policy_{i}", "policy_node", f"robot_{i}", files("policy_node"),
                              {**policy, "robot_id": i}) for i in range(self.robots)]
        if self.dynamics == "diff_drive":
            out.append(GraphNode("bridge_node", "bridge_node", "", files("bridge_node"), bridge))
        if self.web is not False:
            out.append(GraphNode("web_view", "web_view", "", files("web_view"),
                                 {**robots, "use_sim_time": True, "swarm_streams": True,
                                  **({} if self.web is True else {"port": int(self.web), "port_tries": 1})}))
        return out

    def required_nodes(self) -> list[str]:
        """Full names (no graph namespace) of the nodes a running graph must show."""
        names = ["/synth_node", "/sim_node"] + (["/bridge_node"] if self.dynamics == "diff_drive" else [])
        names += [f"/robot_{i}/policy" for i in range(self.robots)]
        return names
