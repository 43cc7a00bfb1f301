"""lgpf_sim.safety.assist.FinishingAssist: robots off every goal for the patience are pulled to the uncovered
goals; everything else keeps the policy's offsets; in the sim world, the bridge core and lgpf-eval."""
import numpy as np
import pytest

from lgpf_robot_bridge.core import BridgeConfig, BridgeCore
from lgpf_sim.safety.assist import FinishingAssist
from lgpf_sim.safety.pipeline import SafetyPipeline
from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.controllers import Controller, run_episode
from lgpf_sim.world.metrics import completion_rate
from lgpf_sim.node.sim_world import SimWorld

CFG = WorldConfig()
R = CFG.radius


class Hover(Controller):
    """A policy that never moves: the worst case of a stranded robot."""

    def __init__(self, assist=None):
        self.assist, self.t = assist, 0.0

    def reset(self, starts, goals):
        self.t = 0.0
        if self.assist:
            self.assist.reset(0.0)

    def act(self, pos, vel, goals, obs):
        u = np.zeros_like(pos)
        if self.assist:
            u = self.assist.apply(pos, vel, goals, u, self.t)
        self.t += CFG.dt
        return u


def test_offsets_untouched_on_goals_and_within_the_patience():
    assist = FinishingAssist(CFG, patience=2.0)
    goals = np.array([[0.0, 0.0], [1.5, 0.0]])
    pos = np.array([[0.05, 0.0], [-1.5, 1.0]])       # robot 0 on a goal, robot 1 off every goal
    u = np.array([[0.3, -0.2], [0.1, 0.7]])
    for t in np.arange(0.0, 2.0, 0.1):
        out = assist.apply(pos, np.zeros_like(pos), goals, u, t)
        assert np.array_equal(out, u)
    out = assist.apply(pos, np.zeros_like(pos), goals, u, 2.0)
    assert np.array_equal(out[0], u[0])              # on its goal: the policy's own offset
    assert out[1, 0] == 1.0 and out[1, 1] < 0        # stranded: pulled towards the free goal (1.5, 0)
    assert assist.target[1] == 1 and assist.stats["assigned_now"] == 1


def test_stranded_robots_fill_every_goal_after_the_patience():
    rng = np.random.default_rng(3)
    goals = rng.uniform(-2.5, 2.5, (8, 2))
    starts = rng.uniform(-2.5, 2.5, (8, 2))
    assert completion_rate(starts, goals, R) < 0.5
    alone = run_episode(Hover(), starts, goals, CFG, steps=200)
    assert completion_rate(alone[-1], goals, R) == completion_rate(starts, goals, R)
    helped = run_episode(Hover(FinishingAssist(CFG, patience=3.0)), starts, goals, CFG, steps=200)
    assert np.allclose(helped[:29], starts)           # nothing moves within the 3 s patience
    assert completion_rate(helped[-1], goals, R) == 1.0


def test_silent_robots_are_not_assisted_and_a_new_goal_set_restarts_the_patience():
    assist = FinishingAssist(CFG, patience=1.0)
    goals = np.array([[1.0, 1.0], [-1.0, -1.0]])
    pos = np.array([[0.0, 0.0], [2.0, -2.0]])
    zero = np.zeros((2, 2))
    assist.reset(0.0)
    out = assist.apply(pos, zero, goals, zero, 1.5, active=np.array([True, False]))
    assert np.any(out[0] != 0) and np.array_equal(out[1], [0.0, 0.0])
    moved = goals + 0.5                                   # another goal set: patience from now
    out = assist.apply(pos, zero, moved, zero, 1.6)
    assert np.array_equal(out, zero)
    assert np.any(assist.apply(pos, zero, moved, zero, 2.6) != 0)


def test_assignment_ends_when_another_robot_covers_the_goal():
    assist = FinishingAssist(CFG, patience=0.0)
    goals = np.array([[0.0, 0.0], [2.0, 2.0]])
    pos = np.array([[0.0, 0.0], [-2.0, -2.0], [1.0, 1.0]])
    zero = np.zeros((3, 2))
    assist.apply(pos, zero, goals, zero, 0.0)
    holder = int(np.flatnonzero(assist.target == 1)[0])
    assert holder == 2                                    # the nearer stranded robot takes (2, 2)
    pos[1] = goals[1]                                     # the other one gets there first
    out = assist.apply(pos, zero, goals, zero, 0.1)
    assert assist.target[holder] == -1 and np.array_equal(out[holder], [0.0, 0.0])


@pytest.mark.parametrize("kwargs", [dict(patience=-1.0), dict(gain=0.0), dict(damping_gain=float("nan")),
                                    dict(dense_cells=-1), dict(neighbours=0), dict(free_edges=2.5)])
def test_bad_settings_raise(kwargs):
    with pytest.raises(ValueError, match="FinishingAssist"):
        FinishingAssist(CFG, **kwargs)


def test_sim_world_assists_fresh_robots_and_holds_silent_ones():
    world = SimWorld(CFG, [[-2.0, 0.0], [2.0, 0.0]], safety=SafetyPipeline(assist=FinishingAssist(CFG, patience=0.5)))
    world.set_goals([[0.0, 1.0], [0.0, -1.0]])
    for _ in range(80):
        world.set_offset(0, (0.0, 0.0))                   # robot 0's policy answers "stay"; robot 1 is silent
        world.step()
    assert np.linalg.norm(world.pos[0] - [0.0, 1.0]) < R or np.linalg.norm(world.pos[0] - [0.0, -1.0]) < R
    assert np.allclose(world.pos[1], [2.0, 0.0])


def test_bridge_core_pulls_a_stranded_robot_towards_the_free_goal():
    core = BridgeCore(BridgeConfig(robots=2, assist=True, assist_patience=1.0, gain=0.2))
    core.set_goals([[0.0, 0.0], [-1.0, 1.0]])
    core.on_pose(0, 0.0, 0.0, 0.0)
    core.on_pose(1, 0.0, -1.0, 0.0)
    (cmd,) = core.on_offset(1, 0.5, 0.0, 0.0)
    assert (cmd.x, cmd.y) == (-1.0, 0.0)     # the patience runs from the first offset after the goals
    core.on_pose(0, 1.6, 0.0, 0.0)
    core.on_pose(1, 1.6, -1.0, 0.0)
    core.on_offset(0, 1.6, 0.0, 0.0)
    (cmd,) = core.on_offset(1, 1.6, 0.0, 0.0)
    assert cmd.y > 0.0 and cmd.x == pytest.approx(-1.0)  # towards (-1, 1), the goal robot 0 does not cover
    assert core.status(1.6)["assist_assigned_now"] == 1
    with pytest.raises(ValueError, match="assist_patience"):
        BridgeConfig(assist_patience=-1.0)


def test_lgpf_eval_assist_flag(tmp_path, capsys):
    from lgpf_policy import evaluate
    assert evaluate.main(["--robots", "6", "--episodes", "2", "--controllers", "greedy", "--assist", "2",
                          "--world", "episode_steps=120", "--out", str(tmp_path), "--gif-shape", ""]) == 0
    out = capsys.readouterr().out
    assert "assist after 2 s" in out and "| greedy+assist |" in out


def test_an_assisted_robot_blocked_by_a_seated_row_goes_around_it():
    """Seated robots 3.6 R apart leave no gap to pass; the shield would stop a straight pull in front of
    them, the detour takes the robot round the end of the row."""
    from lgpf_sim.safety.shield import SafetyShield
    row = [[x, 0.0] for x in np.linspace(-1.08, 1.08, 5)]
    world = SimWorld(CFG, row + [[0.05, -1.0]], safety=SafetyPipeline(SafetyShield(CFG),
                                                                 FinishingAssist(CFG, patience=0.5)))
    world.set_goals(row + [[0.0, 1.0]])
    closest = np.inf
    for _ in range(400):
        world.set_offset(5, (0.0, 0.0))      # only the stranded robot's policy speaks; the row holds still
        world.step()
        d = np.linalg.norm(world.pos[:5] - world.pos[5], axis=1).min()
        closest = min(closest, d)
    assert closest >= 2 * R
    assert np.linalg.norm(world.pos[5] - [0.0, 1.0]) < R, (world.pos[5], world.safety.assist.stats)
    assert world.safety.assist.stats["detours"] >= 1


@pytest.mark.parametrize("dense_cells", [2_000_000, 0])
@pytest.mark.parametrize("blocker_cost, fills", [(2.0, True), (0.0, False)])
def test_a_free_goal_inside_a_block_against_the_wall_is_filled_by_a_shift_chain(blocker_cost, fills, dense_cells):
    """A 2 x 5 block of goals 3.6 R apart against the bottom wall, the free goal in the middle of the
    wall row: no robot can get in (gaps of 3.6 R, the wall behind), so the block's robots slide one goal
    along the row and the stranded robot takes the goal freed at the block's end. Priced by distance
    alone (blocker_cost 0), the stranded robot is sent straight at the goal and never gets there."""
    from lgpf_sim.safety.shield import SafetyShield
    xs = np.linspace(-1.08, 1.08, 5)
    wall_row = [[x, -2.85] for x in xs]
    inner_row = [[x, -2.31] for x in xs]
    goals = wall_row + inner_row
    seated = [g for n, g in enumerate(goals) if n != 2]                  # (0, -2.85) is free
    world = SimWorld(CFG, seated + [[0.0, -1.0]], safety=SafetyPipeline(
        SafetyShield(CFG), FinishingAssist(CFG, patience=0.5, blocker_cost=blocker_cost, dense_cells=dense_cells,
                                           neighbours=4)))
    world.set_goals(goals)
    closest = np.inf
    for _ in range(300):
        for i in range(len(goals)):
            world.set_offset(i, (0.0, 0.0))   # every policy answers "stay": all may be moved
        world.step()
        closest = min(closest, min(np.linalg.norm(world.pos[i] - world.pos[j])
                                   for i in range(10) for j in range(i)))
    assert closest >= 2 * R
    assert (completion_rate(world.pos, np.array(goals), R) == 1.0) == fills, world.safety.assist.stats


def _grid_scene(seed, goals=40, robots=40, stranded=8):
    """Goals on a jittered grid 3.6 R apart, a robot on each but `stranded` of them (those stand anywhere)."""
    rng = np.random.default_rng(seed)
    side = int(np.ceil(np.sqrt(goals)))
    g = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2)[:goals] * 3.6 * R
    g = g - g.mean(axis=0) + rng.normal(0, 0.2 * R, (goals, 2))
    pos = np.concatenate([g, rng.uniform(-2.5, 2.5, (max(robots - goals, 0), 2))])[:robots]
    pos = pos + rng.normal(0, 0.3 * R, pos.shape)
    pos[rng.choice(robots, stranded, replace=False)] = rng.uniform(-2.5, 2.5, (stranded, 2))
    return pos, g


@pytest.mark.parametrize("goals, robots", [(40, 40), (30, 36), (40, 32)])
def test_the_sparse_matching_on_every_edge_assigns_as_the_dense_one(goals, robots):
    """With every goal a neighbour of every row the sparse graph is the dense one: the same assignment, scene
    for scene, also with more robots than goals (rows left unmatched), fewer, and silent robots."""
    for seed in range(12):
        pos, g = _grid_scene(seed, goals, robots)
        active = np.random.default_rng(seed).random(robots) > 0.1
        targets = []
        for kwargs in (dict(), dict(dense_cells=0, neighbours=goals, free_edges=10 ** 6)):
            assist = FinishingAssist(CFG, patience=0.0, **kwargs)
            assist.apply(pos, np.zeros_like(pos), g, np.zeros_like(pos), 0.0, active=active)
            targets.append(assist.target.copy())
        assert (targets[0] >= 0).any()
        assert np.array_equal(targets[0], targets[1]), seed


def test_above_dense_cells_no_dense_blocker_array_is_built(monkeypatch):
    """K = 200: rows x goals x seated robots is 10^6 and more; with dense_cells below it the [rows, goals,
    seated] arrays are never made, and every stranded robot is still sent to a free goal."""
    pos, g = _grid_scene(5, 200, 200, stranded=20)
    def dense(*args, **kwargs):
        raise AssertionError("the dense blocker array was built")
    assist = FinishingAssist(CFG, patience=0.0, dense_cells=10 ** 5)
    monkeypatch.setattr(assist, "_blockers", dense)
    assist.apply(pos, np.zeros_like(pos), g, np.zeros_like(pos), 0.0)
    off = np.linalg.norm(pos[:, None] - g[None], axis=2).min(axis=1) >= R
    assert off.sum() >= 10 and (assist.target[off] >= 0).all()
    covered_after = set(assist.target[assist.target >= 0]) | set(np.flatnonzero(
        (np.linalg.norm(pos[:, None] - g[None], axis=2) < R).any(axis=0)))
    assert len(covered_after) == len(g)                    # each empty goal is someone's target
