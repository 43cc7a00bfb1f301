"""One source of each world default and range: lgpf_sim.world.config.WorldConfig, which the swarm parameter
table (lgpf_sim.node.swarm_parameters) derives every node's world parameters from. What can still drift is
held here: config/swarm.yaml (a copy of the defaults), the table's ranges against what WorldConfig accepts,
a node declaring a swarm name its own way, and SynthConfig's arena (the offline synthesizer's defaults)."""
import dataclasses
from pathlib import Path

import pytest

from lgpf_pattern_synth import SynthConfig
from lgpf_ros.node_params import field_docs
from lgpf_ros.parameter_files import read_parameters
from lgpf_sim.node import swarm_parameters
from lgpf_sim.node.swarm_parameters import (RANGES, SHIPPED_DEFAULTS, SWARM, TRAINING_FIELDS, UNDOCUMENTED,
                                           world_config)
from lgpf_sim.world.config import (OBSERVATIONS, ROBOTS, SHIPPED_FOR_ROBOTS, SHIPPED_OBSERVATIONS, SHIPPED_SENSING,
                                   WorldConfig, deployed_world, shipped_observation)

CONFIG = Path(__file__).resolve().parents[1] / "config"
WORLD = deployed_world()


def node_tables():
    """Every node's parameter table, by node."""
    from lgpf_pattern_synth import synth_node
    from lgpf_policy import policy_node
    from lgpf_robot_bridge import formation_node, parameters, pose_relay_node
    from lgpf_sim.node import sim_node, web_node
    return {"sim_node": sim_node.parameter_table(), "web_view": web_node.parameter_table(),
            "policy": {**policy_node.action_table(), **policy_node.world_and_checkpoint_table()},
            "bridge_node": parameters.parameter_table(), "formation_node": formation_node.parameter_table(),
            "pose_relay": pose_relay_node.parameter_table(),
            "synth_node": synth_node.parameter_table()}


def test_swarm_yaml_holds_every_swarm_parameter_at_its_default():
    swarm = read_parameters(CONFIG / "swarm.yaml")
    assert {name: swarm.get(name) for name in SWARM} == {name: p.default for name, p in SWARM.items()}


def test_each_world_field_is_a_swarm_parameter_or_the_trainings_alone():
    fields = [f.name for f in dataclasses.fields(WorldConfig)]
    assert not set(RANGES) & set(TRAINING_FIELDS)
    assert sorted(fields) == sorted([*RANGES, *TRAINING_FIELDS]), "a new WorldConfig field: is it a swarm parameter?"
    assert list(SWARM) == ["robots", *(name for name in fields if name in RANGES)]


def test_each_world_parameter_is_its_fields_kind_default_and_docstring():
    docs = field_docs(WorldConfig)
    for name in RANGES:
        param = SWARM[name]
        assert not param.dynamic, name   # the world is fixed while a node runs
        if name in SHIPPED_DEFAULTS:   # '' / 0: the shipped actor's for the node's robots, resolved by world_config
            shipped, words = SHIPPED_DEFAULTS[name]
            assert param.default == shipped and param.description == words + docs[name]
            assert type(param.default) is type(getattr(WORLD, name)), name
            continue
        assert param.default == getattr(WORLD, name) and type(param.default) is type(getattr(WORLD, name)), name
        if name in UNDOCUMENTED:
            assert name not in docs, f"WorldConfig.{name} has a docstring now: drop it from UNDOCUMENTED"
            assert param.description == UNDOCUMENTED[name]
        else:
            assert param.description == docs[name], name


PROBES = {float: [-1.0, 0.0, 1e-9, 0.25, 1.0, 2.0, 100.0], int: [-1, 0, 1, 5], bool: [False, True],
          str: [*OBSERVATIONS, "lidar", ""]}
# the one value a parameter range cannot refuse: an open upper bound (WorldConfig refuses it at start-up, with
# its reason, through world_config)
OPEN_ABOVE = {("damping", 1.0)}
RESOLVED = {("observation", SHIPPED_FOR_ROBOTS), ("sensing_radius", SHIPPED_SENSING)}
"""Values a parameter takes that world_config turns into one WorldConfig takes."""


def accepted_by_world(name, value) -> bool:
    room = dict(half_width=1e3, radius=1e-12)   # an arena that fits any radius probed, and any arena a robot
    try:
        WorldConfig(**{**room, name: value})
    except ValueError:
        return False
    return True


def accepted_by_parameter(name, value) -> bool:
    try:
        SWARM[name].check(name, value)
    except ValueError:
        return False
    return True


@pytest.mark.parametrize("name", sorted(RANGES))
def test_each_world_parameter_takes_what_worldconfig_takes(name):
    for value in PROBES[type(SWARM[name].default)]:
        if (name, value) in OPEN_ABOVE:
            assert accepted_by_parameter(name, value) and not accepted_by_world(name, value)
            continue
        if (name, value) in RESOLVED:
            assert accepted_by_parameter(name, value) and world_config({name: value}) == WORLD
            continue
        assert accepted_by_parameter(name, value) == accepted_by_world(name, value), (name, value)


def test_every_node_declares_a_swarm_name_as_the_swarm_table_does():
    for node, table in node_tables().items():
        for name in set(table) & set(SWARM):
            declared, swarm = table[name], SWARM[name]
            if node == "synth_node":
                if name == "robots":   # its own: 0 = the running swarm's K, as the sim node or bridge reports it
                    assert declared.default == 0 and declared.low == 0
                    continue
                swarm = dataclasses.replace(swarm, dynamic=True)   # the synth node reads the arena at each prompt
            assert declared == swarm, f"{node} declares {name} its own way"
    tables = node_tables()
    assert set(SWARM) <= set(tables["sim_node"])
    assert {"robots", *swarm_parameters.OBSERVATION_WORLD} <= set(tables["policy"]) & set(tables["bridge_node"])


def test_the_shipped_observation_is_chosen_by_robots_over_every_k():
    covered = [k for low, high, _, _ in SHIPPED_OBSERVATIONS for k in range(low, (high or 1000) + 1)]
    assert covered == list(range(1, 1001)), "SHIPPED_OBSERVATIONS must name one observation for each K, in order"
    assert WORLD == deployed_world(ROBOTS)
    for robots in (1, 5, 7, 8, 10, 30, 50, 51, 100, 101, 1000):
        kind = shipped_observation(robots)["observation"]
        assert kind == ("sensed_assigned" if robots <= 100 else "sensed_claims"), robots
        assert world_config({"robots": robots}) == deployed_world(robots)
        assert world_config({"robots": robots, "observation": ""}).observation == kind
        assert world_config({"robots": robots, "observation": "paper"}).observation == "paper"
        # a sensing radius of 0 is the shipped actors' of the observation, whichever K
        assert world_config({"robots": robots, "sensing_radius": 0.0}).sensing_radius == (8.0 if robots <= 100 else 4.0)
        for kind, sensing in (("sensed_assigned", 8.0), ("sensed_claims", 4.0), ("sensed_memory", 4.0)):
            assert world_config({"robots": robots, "observation": kind, "sensing_radius": 0.0}).sensing_radius == sensing
        assert world_config({"robots": robots, "sensing_radius": 2.5}).sensing_radius == 2.5
    for bad in (0, -3, 2.5, True):
        with pytest.raises(ValueError, match="robots must be an integer"):
            shipped_observation(bad)


def test_a_nodes_world_is_the_deployed_world_with_its_values_and_checked_once():
    assert world_config({}) == WORLD
    assert world_config({"radius": 0.2, "frame_id": "map"}) == WorldConfig(
        radius=0.2, observation=WORLD.observation, sensing_radius=WORLD.sensing_radius)
    with pytest.raises(ValueError, match="room"):
        world_config({"radius": 5.0})
    from lgpf_robot_bridge.parameters import bridge_config, parameter_table
    values = {name: param.default for name, param in parameter_table().items()}
    assert bridge_config(values).world == WORLD
    with pytest.raises(ValueError, match="WorldConfig.radius 5.0 leaves no room"):
        bridge_config({**values, "radius": 5.0})


def test_the_synthesizers_default_arena_is_the_worlds():
    synth = SynthConfig()
    assert (synth.half_width, synth.radius) == (WORLD.half_width, WORLD.radius)
