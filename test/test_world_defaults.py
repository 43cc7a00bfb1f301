"""One source of each world default: lgpf_sim.world.config. The parameter files and the packages that
cannot import lgpf_sim (the synthesizer sits below it) must say the same; this test is what holds them."""
import dataclasses
from pathlib import Path

from lgpf_pattern_synth import SynthConfig
from lgpf_robot_bridge.core import BridgeConfig
from lgpf_ros.parameter_files import read_parameters
from lgpf_sim.world.config import ROBOTS, WorldConfig, deployed_world

CONFIG = Path(__file__).resolve().parents[1] / "config"
WORLD = deployed_world()


def test_swarm_yaml_holds_the_world_defaults():
    swarm = read_parameters(CONFIG / "swarm.yaml")
    assert swarm["robots"] == ROBOTS
    world = {f.name for f in dataclasses.fields(WorldConfig)}
    shared = {k: v for k, v in swarm.items() if k in world}
    assert set(shared) >= {"half_width", "radius", "k_nearest", "dt", "damping", "mass", "sensitivity"}
    assert shared == {k: getattr(WORLD, k) for k in shared}


def test_the_synthesizer_and_the_bridge_default_to_the_same_arena():
    synth = SynthConfig()
    assert (synth.half_width, synth.radius) == (WORLD.half_width, WORLD.radius)
    bridge = BridgeConfig()
    assert (bridge.robots, bridge.half_width, bridge.radius, bridge.k_nearest) == (
        ROBOTS, WORLD.half_width, WORLD.radius, WORLD.k_nearest)
