"""The swarm's ROS parameters: K (robots) and the world's, one table that the parameter table of every
node extends (sim node, web view, policy nodes, bridge, formation node, synth node), so that a name of
config/swarm.yaml has one default, one description and one range wherever it is declared.

Each world parameter is a WorldConfig field: its kind and default are the deployed world's
(lgpf_sim.world.config.deployed_world, what config/swarm.yaml holds), its description is the field's
docstring, and its range is what WorldConfig accepts (RANGES). The observation's default is ''
(SHIPPED_FOR_ROBOTS) and the sensing radius's 0 (SHIPPED_SENSING): the ones the shipped actor for `robots` reads,
resolved when the world is built.
world_config() builds the WorldConfig of a node's values, the one check of the world they describe.
"""
from __future__ import annotations

import dataclasses

from lgpf_ros.node_params import Param, field_docs
from lgpf_sim.world.config import (OBSERVATIONS, ROBOTS, SHIPPED_FOR_ROBOTS, SHIPPED_OBSERVATIONS, SHIPPED_SENSING,
                                   WorldConfig, deployed_world, shipped_sensing_radius)

MAX_ROBOTS = 1000
POSITIVE = dict(low=0.0, low_open=True)
RANGES = {
    "half_width": POSITIVE, "radius": POSITIVE, "dt": POSITIVE,
    "damping": dict(low=0.0, low_open=True, high=1.0),   # WorldConfig also refuses 1 (no decay), with its reason
    "mass": POSITIVE, "sensitivity": POSITIVE, "k_nearest": dict(low=1),
    "observation": dict(choices=(SHIPPED_FOR_ROBOTS, *OBSERVATIONS)),
    "sensing_radius": dict(low=SHIPPED_SENSING), "contact_force": {},
}
"""The WorldConfig fields a running swarm has as parameters, each with the values WorldConfig accepts."""
TRAINING_FIELDS = ("episode_steps", "contact_stiffness", "contact_margin", "alpha", "goal_spacing", "start_spacing")
"""The WorldConfig fields no node reads: the training episode, its reward and sampling, MPE's contact constants."""
OBSERVATION_WORLD = ("half_width", "radius", "k_nearest", "observation", "sensing_radius")
"""The world parameters an observation is computed from: the bridge computes it with them, a policy checks its
actor against them (lgpf_policy.checkpoint.NumpyActor.check_compatible)."""
UNDOCUMENTED = {"mass": "robot mass of the MPE dynamics"}
"""Descriptions of the world parameters whose WorldConfig field has no docstring."""
SHIPPED_WORDS = "'' (the default): the observation of the shipped actor for robots (" + ", ".join(
    f"K = {low}{'+' if high is None else f'-{high}'}: {kind}" for low, high, kind, _ in SHIPPED_OBSERVATIONS) + "); "
"""The start of the observation parameter's description: what its default, '', stands for at each K."""
SHIPPED_SENSING_WORDS = ("0 (the default): the sensing radius of the shipped actors reading the observation ("
                         + ", ".join(f"{kind}: {r:g}" for _, _, kind, r in SHIPPED_OBSERVATIONS) + "); ")
"""The start of the sensing_radius parameter's description: what its default, 0, stands for."""
SHIPPED_DEFAULTS = {"observation": (SHIPPED_FOR_ROBOTS, SHIPPED_WORDS), "sensing_radius": (SHIPPED_SENSING,
                                                                                        SHIPPED_SENSING_WORDS)}
"""The world parameters whose default is the shipped actor's for `robots`: (the value that says so, the start of the
description)."""


def _table() -> dict[str, Param]:
    world, doc = deployed_world(), field_docs(WorldConfig)
    table = {"robots": Param(ROBOTS, "K: robots robot_0 .. robot_<K-1> (config/swarm.yaml)", low=1, high=MAX_ROBOTS)}
    for f in dataclasses.fields(WorldConfig):
        if f.name in RANGES:
            description = UNDOCUMENTED[f.name] if f.name in UNDOCUMENTED else doc[f.name]
            default = getattr(world, f.name)
            if f.name in SHIPPED_DEFAULTS:
                default, words = SHIPPED_DEFAULTS[f.name]
                description = words + description
            table[f.name] = Param(default, description, **RANGES[f.name])
    return table


SWARM = _table()
"""robots, then the world parameters in WorldConfig's order: name -> Param (read-only: fixed at start)."""


def swarm_table(*names: str) -> dict[str, Param]:
    """The swarm parameters named, in that order (none named: all of SWARM), for a node's table to extend."""
    unknown = [name for name in names if name not in SWARM]
    if unknown:
        raise KeyError(f"{', '.join(unknown)}: not a swarm parameter; the swarm's are {', '.join(SWARM)}")
    return {name: SWARM[name] for name in names or SWARM}


def world_config(values: dict) -> WorldConfig:
    """The WorldConfig of a node's parameter values: the world parameters among them, the deployed world's for
    `robots` (default ROBOTS) for the others and for an observation of '' (SHIPPED_FOR_ROBOTS); a sensing radius of 0
    (SHIPPED_SENSING) is the one the shipped actors of that observation sense (shipped_sensing_radius). ValueError
    (WorldConfig's reason) when they describe no world."""
    deployed = deployed_world(values.get("robots", ROBOTS))
    given = {name: values[name] for name in RANGES if name in values}
    if given.get("observation") == SHIPPED_FOR_ROBOTS:
        del given["observation"]
    if given.get("sensing_radius") == SHIPPED_SENSING:
        given["sensing_radius"] = shipped_sensing_radius(given.get("observation", deployed.observation))
    return WorldConfig(**{name: given.get(name, getattr(deployed, name)) for name in RANGES})
