"""The graph's arena (lgpf_bringup.graph.GraphPlan.arena_half_width): swarm.yaml's up to 30 robots, grown to
that density beyond, or the half_width given; every node of the graph is given the same one."""
import math

import pytest
from helpers import CONFIG

from lgpf_bringup.graph import ARENA_DENSITY_ROBOTS, GraphPlan
from lgpf_ros.parameter_files import SWARM_FILE, read_parameters


def test_the_arena_is_swarm_yamls_up_to_30_robots_and_grows_to_its_density_beyond():
    files = float(read_parameters(CONFIG / SWARM_FILE)["half_width"])
    for k in (1, 10, ARENA_DENSITY_ROBOTS):
        assert GraphPlan(k).arena_half_width(CONFIG) == files
    for k in (31, 100, 1000):
        grown = GraphPlan(k).arena_half_width(CONFIG)
        assert grown == pytest.approx(files * math.sqrt(k / ARENA_DENSITY_ROBOTS))
        assert k / grown ** 2 == pytest.approx(ARENA_DENSITY_ROBOTS / files ** 2)     # the same density


def test_every_node_gets_the_one_arena_and_a_given_half_width_wins():
    for plan in (GraphPlan(1000), GraphPlan(1000, dynamics="diff_drive", web=True), GraphPlan(40, half_width=9.5)):
        nodes = plan.nodes(CONFIG)
        assert {n.parameters["half_width"] for n in nodes} == {plan.arena_half_width(CONFIG)}
    assert GraphPlan(40, half_width=9.5).arena_half_width(CONFIG) == 9.5


@pytest.mark.parametrize("bad", [0, -1.0, "wide"])
def test_a_half_width_that_is_not_a_positive_number_is_refused_by_name(bad):
    with pytest.raises(ValueError, match="half_width"):
        GraphPlan(10, half_width=bad)
