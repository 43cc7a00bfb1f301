"""lgpf_sim.safety.shield.SafetyShield on the MPE double integrator: pairs never closer than 2R, dense
swarms without collisions, safe commands untouched, the decentralized form equal to the batch one,
and both equal to an independent exact solution of each robot's QP."""
import itertools

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from lgpf_sim.world import metrics
from lgpf_sim.world.baselines import arrival_velocity
from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.controllers import Controller, run_episode
from lgpf_sim.world.dynamics import mpe_step, offset_for_velocity
from lgpf_sim.world.sampling import poisson_disc
from lgpf_sim.safety.pipeline import SafetyPipeline
from lgpf_sim.safety.shield import SafetyShield, ShieldError, _exact_qp

CFG = WorldConfig()
R = CFG.radius


def simulate(pos, vel, command, steps, shield=None, cooperative=None):
    """Closed loop of the true MPE dynamics; returns the minimum pair distance seen (incl. start)."""
    pos, vel = np.array(pos, float), np.array(vel, float)
    nearest = metrics.nearest_other_distances(pos[None]).min()
    for t in range(steps):
        u = command(pos, vel, t)
        if shield is not None:
            u = shield.filter(pos, vel, u, cooperative)
        pos, vel = mpe_step(pos, vel, np.clip(u, -1, 1), CFG)
        if cooperative is not None:  # a robot without commands holds still, as the sim node does
            vel[~np.asarray(cooperative)] = 0.0
        nearest = min(nearest, metrics.nearest_other_distances(pos[None]).min())
    return nearest


def toward_each_other(pos, vel, t):
    d = pos[::-1] - pos
    return d / np.abs(d).max(axis=1, keepdims=True)


@pytest.mark.parametrize("lateral", [0.0, 0.05, 0.2])
@pytest.mark.parametrize("speed", [0.0, 2.0])
def test_head_on_pair_never_closer_than_2r(lateral, speed):
    # at terminal speed (2.0 per axis) both push full throttle at each other for 40 steps
    pos = [[-1.2, 0.0], [1.2, lateral]]
    vel = [[speed, 0.0], [-speed, 0.0]]
    unshielded = simulate(pos, vel, toward_each_other, 40)
    assert unshielded < 2 * R, "the scenario must collide without the shield"
    assert simulate(pos, vel, toward_each_other, 40, SafetyShield(CFG)) >= 2 * R


def test_diagonal_full_speed_head_on():
    # the fastest closing speed the dynamics allow: both at terminal speed on the diagonal
    pos, vel = [[-1.5, -1.5], [1.5, 1.5]], [[2.0, 2.0], [-2.0, -2.0]]
    assert simulate(pos, vel, toward_each_other, 40, SafetyShield(CFG)) >= 2 * R


def test_robot_that_holds_still_is_avoided_alone():
    # robot 1 has no fresh command (the sim holds it still): robot 0 takes all of the avoidance
    pos, vel = [[-1.5, 0.0], [0.0, 0.0]], [[2.0, 0.0], [0.0, 0.0]]
    push = lambda p, v, t: np.array([[1.0, 0.0], [0.0, 0.0]])  # noqa: E731
    cooperative = np.array([True, False])
    assert simulate(pos, vel, push, 30, cooperative=cooperative) < 2 * R
    assert simulate(pos, vel, push, 30, SafetyShield(CFG), cooperative) >= 2 * R


class DriveTo(Controller):
    """Every robot drives straight at its own target (targets[i]), shielded or not."""

    def __init__(self, targets, shield=None):
        self.targets, self.shield = np.asarray(targets, float), shield

    def act(self, pos, vel, goals, obs):
        u = offset_for_velocity(vel, arrival_velocity(pos, self.targets, CFG), CFG)
        return u if self.shield is None else self.shield.filter(pos, vel, u)


def test_antipodal_swap_of_a_ring_has_no_collision():
    # 16 robots on a circle each drive through the centre to the opposite point: maximal conflict
    k = 16
    angle = 2 * np.pi * np.arange(k) / k
    starts = 2.5 * np.column_stack([np.cos(angle), np.sin(angle)])
    plain = run_episode(DriveTo(-starts), starts, -starts, CFG, steps=120)
    assert metrics.collisions(plain, R) > 0
    shielded = run_episode(DriveTo(-starts, SafetyShield(CFG)), starts, -starts, CFG, steps=120)
    assert metrics.collisions(shielded, R) == 0
    assert metrics.nearest_other_distances(shielded).min() >= 2 * R


@pytest.mark.parametrize("robots", [20, 40])
def test_dense_swarm_has_zero_collisions(robots):
    # random commands that change every few steps, at the densest start spacing (2.1 R)
    rng = np.random.default_rng(robots)
    pos = poisson_disc(robots, CFG.start_spacing, 2.2, rng)
    vel = np.zeros_like(pos)
    shield = SafetyShield(CFG)
    commands = rng.uniform(-1, 1, (10, robots, 2))
    for t in range(60):
        toward_centre = -pos / np.maximum(np.linalg.norm(pos, axis=1, keepdims=True), 1e-9)
        u = np.clip(commands[t // 8] + 0.5 * toward_centre, -1, 1)
        pos, vel = mpe_step(pos, vel, shield.filter(pos, vel, u), CFG)
        assert metrics.collisions(pos[None], R) == 0, f"collision at step {t}"
    assert shield.stats["robots_changed"] > 0


def test_safe_commands_are_returned_unchanged():
    rng = np.random.default_rng(3)
    shield = SafetyShield(CFG)
    side = shield.sensing_radius + 0.01             # corners of a square: every pair beyond sensing
    pos = np.array([[0.0, 0.0], [side, 0.0], [0.0, side], [side, side]]) - side / 2
    vel = rng.uniform(-2, 2, (4, 2))
    u = rng.uniform(-1, 1, (4, 2))
    assert np.array_equal(shield.filter(pos, vel, u), u)
    # close, but moving apart: inside the sensing radius, still untouched
    pos, vel = np.array([[-0.2, 0.0], [0.2, 0.0]]), np.array([[-1.0, 0.0], [1.0, 0.0]])
    u = np.array([[-0.3, 0.7], [0.5, -0.1]])
    assert np.array_equal(SafetyShield(CFG).filter(pos, vel, u), u)
    assert shield.stats["robots_changed"] == 0


def test_change_is_the_smallest_one():
    # one binding half-plane: the answer is the projection of u onto it (tangential part kept)
    shield = SafetyShield(CFG)
    pos, vel = np.array([[-0.25, 0.0], [0.25, 0.0]]), np.zeros((2, 2))
    u = np.array([[1.0, 0.4], [0.0, 0.0]])
    out = shield.filter(pos, vel, u, cooperative=np.array([True, False]))
    normal, bound = shield.half_planes(pos[0], vel[0], pos[1:], vel[1:], [False])
    assert out[0] @ normal[0] == pytest.approx(bound[0], abs=1e-6)
    assert out[0, 1] == pytest.approx(0.4, abs=1e-6)
    assert np.array_equal(out[1], u[1])


def random_case(seed, robots):
    """Robots 2.05 R apart within radius 1, random velocities and commands (many QPs are infeasible)."""
    rng = np.random.default_rng(seed)
    pos = poisson_disc(robots, 2.05 * R, 1.0, rng)
    return pos, rng.uniform(-2, 2, pos.shape), rng.uniform(-1.5, 1.5, pos.shape)


@settings(max_examples=600, deadline=None, derandomize=True)
@given(st.integers(0, 10_000), st.integers(2, 12))
def test_filter_is_bounded_and_decentralized(seed, robots):
    pos, vel, u = random_case(seed, robots)
    shield = SafetyShield(CFG)
    out = shield.filter(pos, vel, u)
    assert out.shape == u.shape and np.all(np.abs(out) <= 1.0)
    for i in range(robots):
        others = np.arange(robots) != i
        one = shield.filter_one(pos[i], vel[i], u[i], pos[others], vel[others])
        assert np.array_equal(one, out[i])  # the same rows, sorted, through the same elementwise steps
        normal, bound = shield.half_planes(pos[i], vel[i], pos[others], vel[others])
        if np.all(normal @ np.clip(u[i], -1, 1) >= bound):
            assert np.array_equal(out[i], np.clip(u[i], -1, 1))


# ---- the QP solver against an independent exact reference ---------------------------------------------
_BOX_ROWS = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]])


def reference_qp(normal, bound, u_nom, weight, hard=False):
    """min |u - u_nom|^2 / 2 + weight t  s.t.  normal . u + t >= bound, t >= 0 (t = 0 if hard),
    u in [-1, 1]^2, over z = (u, t), by brute-force KKT enumeration: every set of 1-3 constraints taken
    as equalities whose KKT system is regular gives that face's optimum; the best feasible one is the
    QP's optimum."""
    m = len(bound)
    A = np.vstack([np.column_stack([normal, np.ones(m)]), _BOX_ROWS] + ([[[0.0, 0.0, -1.0]]] if hard else []))
    h = np.concatenate([bound, [-1.0, -1.0, -1.0, -1.0, 0.0]] + ([[0.0]] if hard else []))   # A z >= h
    q = np.array([-u_nom[0], -u_nom[1], weight])
    best, best_u = np.inf, None
    for size in (1, 2, 3):
        sets = np.array(list(itertools.combinations(range(len(h)), size)))
        K = np.zeros((len(sets), 3 + size, 3 + size))
        K[:, 0, 0] = K[:, 1, 1] = 1.0
        K[:, :3, 3:] = -A[sets].transpose(0, 2, 1)
        K[:, 3:, :3] = A[sets]
        rhs = np.concatenate([np.broadcast_to(-q, (len(sets), 3)), h[sets]], axis=1)
        regular = np.abs(np.linalg.det(K)) > 1e-12
        if not regular.any():
            continue
        z = np.linalg.solve(K[regular], rhs[regular][..., None])[:, :3, 0]
        z = z[np.all(z @ A.T >= h - 1e-9, axis=1)]
        if len(z):
            value = 0.5 * ((z[:, :2] - u_nom) ** 2).sum(axis=1) + weight * z[:, 2]
            if value.min() < best:
                best, best_u = value.min(), z[value.argmin(), :2]
    return best_u


def shield_reference(normal, bound, u_nom, weight):
    """The shield's answer by the references: the nearest command meeting every row where one exists,
    else the slack problem's minimizer."""
    return reference_qp(normal, bound, u_nom, weight, hard=violation_free_exists(normal, bound))


def violation_free_exists(normal, bound):
    """Whether some u in the box meets every row: the polygon, if not empty, has a vertex where two of
    the lines (rows and box edges) cross."""
    lines = np.vstack([normal, [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]])
    rhs = np.concatenate([bound, [-1.0, -1.0, -1.0, -1.0]])
    i, j = np.array(list(itertools.combinations(range(len(rhs)), 2))).T
    det = lines[i, 0] * lines[j, 1] - lines[i, 1] * lines[j, 0]
    ok = np.abs(det) > 1e-12
    i, j, det = i[ok], j[ok], det[ok]
    points = np.column_stack([(rhs[i] * lines[j, 1] - rhs[j] * lines[i, 1]) / det,
                              (lines[i, 0] * rhs[j] - lines[j, 0] * rhs[i]) / det])
    return bool(np.any(np.all(points @ lines.T >= rhs - 1e-9, axis=1)))


def robot_rows(shield, pos, vel, i):
    """Robot i's rows (neighbours and walls) from the public half-plane methods."""
    others = np.arange(len(pos)) != i
    normal, bound = shield.half_planes(pos[i], vel[i], pos[others], vel[others])
    _, wall_normal, wall_bound = shield.wall_half_planes(pos[i][None], vel[i][None])
    return np.concatenate([normal, wall_normal]), np.concatenate([bound, wall_bound])


def check_against_reference(cases):
    """Batch, single-robot and reference answers for every robot the shield changes in `cases`
    ((seed, robots) pairs of random_case). Returns the largest disagreement, the largest violation
    where a violation-free command exists, and the number of QPs solved."""
    disagreement = violation = 0.0
    solved = 0
    for seed, robots in cases:
        pos, vel, u = random_case(seed, robots)
        shield = SafetyShield(CFG)
        out = shield.filter(pos, vel, u)
        counted, infeasible = shield.stats["infeasible"], 0
        for i in range(robots):
            normal, bound = robot_rows(shield, pos, vel, i)
            u_nom = np.clip(u[i], -1, 1)
            if np.all(normal @ u_nom >= bound):
                continue
            solved += 1
            others = np.arange(robots) != i
            one = shield.filter_one(pos[i], vel[i], u[i], pos[others], vel[others])
            ref = shield_reference(normal, bound, u_nom, shield.slack_weight)
            disagreement = max(disagreement, np.abs(out[i] - ref).max(), np.abs(one - ref).max(),
                               np.abs(out[i] - one).max())
            if violation_free_exists(normal, bound):
                violation = max(violation, float((bound - normal @ out[i]).max()))
            else:
                infeasible += 1
        # 'infeasible' counts the robots whose rows admit no violation-free command, no others
        assert counted == infeasible, (seed, robots)
    return disagreement, violation, solved


@pytest.mark.parametrize("seed, robots", [(6105, 12), (1068, 10), (9275, 12), (2652, 10), (7759, 8)])
def test_cases_an_iterative_solver_left_unfinished(seed, robots):
    """Cases where OSQP stopped at its iteration limit on a single-robot solve (up to 0.11 off the
    batch answer, seed 9275): batch, single and reference now agree."""
    disagreement, violation, _ = check_against_reference([(seed, robots)])
    assert disagreement < 1e-6 and violation < 1e-6


def test_a_command_meeting_every_row_is_returned_even_in_a_thin_wedge():
    """Seed 4926, robot 0: its commands meeting every row form a sliver between one row and the box
    edge u_y = 1 (normals 0.57 degrees apart), so the nearest one, (0.5, 1), has a multiplier of 151 on
    that row; the slack problem's optimum at weight 100 would break the row by 0.005 instead."""
    pos, vel, u = random_case(4926, 9)
    shield = SafetyShield(CFG)
    out = shield.filter(pos, vel, u)
    normal, bound = robot_rows(shield, pos, vel, 0)
    assert np.all(normal @ out[0] >= bound - 1e-12)
    assert np.abs(out[0] - [0.5, 1.0]).max() < 1e-4
    slack_answer = reference_qp(normal, bound, np.clip(u[0], -1, 1), shield.slack_weight)
    assert (bound - normal @ slack_answer).max() > 4e-3
    disagreement, violation, _ = check_against_reference([(4926, 9)])
    assert disagreement < 1e-6 and violation < 1e-6


def test_batch_single_and_reference_agree_on_random_cases():
    rng = np.random.default_rng(20_261_215)
    cases = zip(rng.integers(0, 10_001, 1000).tolist(), rng.integers(2, 13, 1000).tolist())
    disagreement, violation, solved = check_against_reference(cases)
    assert solved > 4000
    assert disagreement < 1e-6
    assert violation < 1e-6   # a command that meets every row, where one exists, is the answer


def test_exact_qp_on_degenerate_rows():
    """The solver alone on rows the dynamics rarely produce: parallel, opposite, duplicated and
    axis-aligned normals, infeasible strips, several slack weights, u_nom on the box."""
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(400):
        m = int(rng.integers(1, 9))
        angle = rng.uniform(0, 2 * np.pi, m)
        if rng.random() < 0.4:
            angle = np.round(angle / (np.pi / 4)) * (np.pi / 4)
        normal = np.column_stack([np.cos(angle), np.sin(angle)])
        bound = rng.uniform(-1.6, 1.0, m)
        if m > 2 and rng.random() < 0.3:
            normal[1], bound[1] = normal[0], bound[0]
        u_nom = np.clip(rng.uniform(-1.3, 1.3, 2), -1, 1)
        weight = float(rng.choice([1.0, 5.0, 100.0, 1000.0]))
        got = _exact_qp(np.zeros(m, int), normal, bound, u_nom[None], weight)[0]
        worst = max(worst, np.abs(got - shield_reference(normal, bound, u_nom, weight)).max())
    assert worst < 1e-6


def test_neighbours_beyond_the_sensing_radius_never_bind():
    # the worst case just outside the default sensing radius (both at terminal speed on the diagonal,
    # head on): the half-plane lies below every command of the box, for both responsibility shares
    shield = SafetyShield(CFG)
    d = shield.sensing_radius / np.sqrt(2) + 1e-9
    for cooperative in (True, False):
        normal, bound = shield.half_planes([0, 0], [2.0, 2.0], [[d, d]], [[-2.0, -2.0]], [cooperative])
        assert bound[0] < -np.abs(normal[0]).sum()


def test_bad_inputs_raise_readable_errors():
    shield = SafetyShield(CFG)
    with pytest.raises(ShieldError, match="non-finite"):
        shield.filter(np.array([[0.0, np.nan], [1.0, 1.0]]), np.zeros((2, 2)), np.zeros((2, 2)))
    with pytest.raises(ShieldError, match=r"\[K, 2\]"):
        shield.filter(np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, 3)))
    with pytest.raises(ShieldError, match="margin"):
        SafetyShield(CFG, margin=-1.0)
    with pytest.raises(ShieldError, match="sensing_radius"):
        SafetyShield(CFG, sensing_radius=0.1)


def test_robots_pressed_into_the_arena_wall_keep_2r():
    """The sim clips robot centres to the wall; a robot stopped by the clip no longer moves as the pair
    rows assume, so the wall must be a row of its own (a soak collided here before it was)."""
    from lgpf_sim.node.sim_world import SimWorld
    hw = CFG.half_width

    def nearest(walls):
        world = SimWorld(CFG, [[0.0, -hw + 0.4], [0.08, -hw + 0.8]], safety=SafetyPipeline(SafetyShield(CFG, walls=walls)))
        world.set_goals([[0.0, -hw]])
        closest = np.inf
        for _ in range(60):
            world.set_offset(0, (-0.3, -1.0))        # into the wall, sliding along it
            world.set_offset(1, (-0.5, -1.0))        # following it down
            world.step()
            closest = min(closest, np.linalg.norm(world.pos[0] - world.pos[1]))
        assert np.all(np.abs(world.pos) <= hw)
        return closest

    assert nearest(walls=False) < 2 * R, "the scenario must collide when the shield ignores the wall"
    assert nearest(walls=True) >= 2 * R
