"""The graph's options, stated once: what each takes, what it does, and what leaving it out means.

`sim.launch.py` declares its launch arguments from this table, `lgpf-up` its flags (`--rate-factor`
for `rate_factor`), and `GraphPlan` checks the values it is given with the same kinds, so the three
cannot disagree on what a value may be. Each entry is an `lgpf_ros.launch_support.Arg`: a Kind (what it
accepts), its text, its launch default and what an empty value means.
"""
from __future__ import annotations

import argparse

from lgpf_ros.launch_support import ASSIST, Arg, Boolean, Checked, Choice, Either, Integer, Kind, Number
from lgpf_bringup.dds_profile import LARGE_SWARM_FILE, LARGE_SWARM_ROBOTS
from lgpf_policy.checkpoint import CheckpointError, load_actor
from lgpf_policy.policy_node import action_table
from lgpf_sim.node.sim_world import DRIVE_INPUTS, DYNAMICS
from lgpf_sim.world.config import SENSED_OBSERVATIONS, observation_kind

PROCESSES = ("container", "per-robot")
BRIDGE_MODES = DRIVE_INPUTS   # what the bridge sends is what the simulated robots take
ACTIONS = tuple(action_table()["action"].choices)   # the policy node's own parameter
WEB = Either(Boolean(), Integer(1, 65535), hint="a TCP port is 1..65535, and 0 is no 'off' here: false turns the view off")


def checkpoint_world(checkpoint: str | None) -> dict:
    """The observation a named checkpoint reads ({'observation', 'sensing_radius'}), so that the nodes that
    observe compute what its actor was trained on; {} without a checkpoint (the parameter files decide).
    Raises ValueError for a checkpoint that does not exist or declares no known observation."""
    if not checkpoint:
        return {}
    try:
        spec = load_actor(checkpoint).spec
    except CheckpointError as e:
        raise ValueError(str(e)) from None
    kind = observation_kind(spec.get("observation", "paper/1"))
    return {"observation": kind, **({"sensing_radius": float(spec["sensing_radius"])}
                                    if kind in SENSED_OBSERVATIONS else {})}


GRAPH_OPTIONS = {
    "robots": Arg(Integer(1), "K robots", empty="robots in config_dir/swarm.yaml"),
    "dynamics": Arg(Choice(*DYNAMICS), "holonomic (MPE robots) or diff_drive (robots behind the bridge)",
                    default="holonomic", empty=None),
    "processes": Arg(Choice(*PROCESSES), "K policy nodes in one process, or one process each",
                     default="container", empty=None),
    "mode": Arg(Choice(*BRIDGE_MODES), "diff_drive: what the bridge sends the robots", default="target_position",
                empty=None),
    "rate_factor": Arg(Number(0.0, low_open=True), "simulated s per wall s", empty="sim.yaml"),
    "checkpoint": Arg(Checked("a shipped checkpoint name or an .npz path", checkpoint_world),
                      "the actor (its observation goes to every node that observes)", empty="policy.yaml"),
    "action": Arg(Choice(*ACTIONS), "how the policies act (auto: as the checkpoint declares)", empty="policy.yaml"),
    "seed": Arg(Integer(0), "sampled policies: robot i draws from seed + i", empty="policy.yaml"),
    "start_seed": Arg(Integer(0), "seed of the Poisson-disc start positions", empty="swarm.yaml"),
    "half_width": Arg(Number(0.0, low_open=True), "the square arena's half-width in m, on every node",
                      empty="swarm.yaml's, grown beyond 30 robots to the density it has at 30"),
    "shield": Arg(Boolean(), "collision shield on the sim node (holonomic) or the bridge (diff_drive)",
                  default="false", empty=None),
    "assist": Arg(ASSIST.kind, ASSIST.text + ", on the sim node or the bridge",
                  empty="the files: off"),
    "web": Arg(WEB, "the live web view on 127.0.0.1: true (web.yaml's port), false, or a port",
               default="false", empty=None),
    "large_swarm_from": Arg(Integer(1), f"robots from which the swarm-wide processes load the shipped Fast DDS profile "
                                        f"config/{LARGE_SWARM_FILE} (only with Fast DDS, LOCALHOST discovery and no "
                                        f"profile of the user's)", empty=str(LARGE_SWARM_ROBOTS)),
}
FLAGS = {"mode": "--bridge-mode"}   # lgpf-up's flag where it is not --<name with dashes>
PLAN_FIELDS = {"mode": "bridge_mode"}   # GraphPlan's field where it is not the option's name


def flag(name: str) -> str:
    return FLAGS.get(name, "--" + name.replace("_", "-"))


def check(name: str, value) -> None:
    """ValueError naming the option when a GraphPlan value is not one the option takes (None: left out)."""
    if value is None:
        return
    kind = GRAPH_OPTIONS[name].kind
    text = str(value).lower() if isinstance(value, bool) else str(value)
    if isinstance(value, bool) and not _takes_booleans(kind):
        raise ValueError(f"{name} must be {kind.accepts}, got {value!r}")
    try:
        kind.parse(text)
    except ValueError as error:
        raise ValueError(f"{name} {error}, got {value!r}") from None


def _takes_booleans(kind: Kind) -> bool:
    return isinstance(kind, Boolean) or (isinstance(kind, Either) and any(isinstance(k, Boolean) for k in kind.kinds))


def argparse_type(kind: Kind):
    """An argparse type that parses a flag's text as the kind, refusing with its reason."""
    def parse(text: str):
        try:
            return kind.parse(text)
        except ValueError as error:
            raise argparse.ArgumentTypeError(f"{text!r} {error}") from None
    parse.__name__ = kind.accepts   # argparse names the type in its message
    return parse


def argument_type(name: str):
    """The argparse type of the option `name`."""
    return argparse_type(GRAPH_OPTIONS[name].kind)


def add_arguments(parser: argparse.ArgumentParser, names, helps: dict[str, str] | None = None) -> None:
    """lgpf-up's flags for these options, each with the option's kind and text (helps: lgpf-up's own
    wording where a flag's default or spelling differs from the launch argument's)."""
    helps = helps or {}
    for name in names:
        arg = GRAPH_OPTIONS[name]
        default = arg.kind.parse(arg.default) if arg.empty is None and arg.default else None
        text = helps.get(name, f"{arg.text} [{arg.kind.accepts}; default: "
                               f"{arg.empty if arg.empty is not None else arg.default}]")
        parser.add_argument(flag(name), dest=name, type=argument_type(name), default=default, help=text,
                            metavar=name.upper())
