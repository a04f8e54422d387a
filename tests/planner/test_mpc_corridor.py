import math

import numpy as np
import pytest
import scipy.linalg

from planner.config import CorridorConfig, EgoGeometry, MpcConfig, PredictionConfig, SafetyConfig
from planner.corridor import anticipated_bounds, build_corridor, rate_limited_bounds
from planner.mpc import (
    a_sub,
    b_sub,
    condense,
    horizon_bounds,
    influence_indices,
    receding_horizon,
    system_matrices,
)
from planner.obstacles import Prediction, boxes_along_path
from planner.qp import make_backend
from planner.records import Corridor, EgoFrenetState, LaneLayout, ObstacleTrack, RoughPath

GEO = EgoGeometry()
LANES = LaneLayout.uniform(3, 3.5, 0)


def _predicted(obstacles, lanes=LANES):
    return Prediction.of(tuple(obstacles), lanes, PredictionConfig())


def test_eq23_matrices_and_indices():
    A, B = system_matrices(2.0)
    np.testing.assert_allclose(A, [[1, 2, 2], [0, 1, 2], [0, 0, 1]])
    np.testing.assert_allclose(B, [8 / 6, 2, 2])
    f, b = influence_indices(20, 5.0, 2.1, 2.8)  # the paper's rule: clipped to 1..N
    assert f[0] == 2 and f[-1] == 20 and b[0] == 1 and b[4] == 4
    f, b = influence_indices(20, 5.0, 2.1, 2.8, k=3, last=40)  # receding solve 3
    assert f[0] == 5 and f[-1] == 24 and b[0] == 3 and b[4] == 7


def test_eqs_15_16_corridor_update_by_hand():
    stations = 10.0 * np.arange(6)  # 0 .. 50
    ego = EgoFrenetState(s=0.0, l=0.0, dl=0.0, ddl=0.0, speed=20.0)
    obs = (ObstacleTrack("o", s=30.0, l=1.0, length=4.0, width=2.0),)
    rough_left = RoughPath(s=stations, l=np.array([0, 0, 3.5, 3.5, 3.5, 0.0]))
    c = build_corridor(
        stations, rough_left, ego, _predicted(obs), LANES, 0.0, SafetyConfig(0.3, 1.0, 0.0)
    )
    # box s in [27, 33] covers only station 30 (cells of +-5 m); path mean 3.5 >= 1: left,
    # eq. 15: l_min = max(1.75, 1 + 1 + 0.3)
    np.testing.assert_allclose(c.l_min, [-1.75, -1.75, 1.75, 2.3, 1.75, -1.75])
    np.testing.assert_allclose(c.l_max, [1.75, 1.75, 5.25, 5.25, 5.25, 1.75])
    rough_right = RoughPath(s=stations, l=np.array([0, 0, 0.0, -0.5, 0, 0.0]))
    c = build_corridor(
        stations, rough_right, ego, _predicted(obs), LANES, 0.0, SafetyConfig(0.3, 1.0, 0.0)
    )
    assert c.l_max[3] == pytest.approx(-0.3)  # eq. 16: min(1.75, 1 - 1 - 0.3)
    assert c.l_min[3] == -1.75


def test_corridor_never_intersects_the_box():
    rng = np.random.default_rng(3)
    stations = 100.0 + 5.0 * np.arange(41)
    ego = EgoFrenetState(s=100.0, l=0.0, dl=0.0, ddl=0.0, speed=30.0)
    for _ in range(20):
        obs = (
            ObstacleTrack(
                "o",
                s=float(rng.uniform(110, 250)),
                l=float(rng.choice([0, 3.5])),
                length=4.7,
                width=1.85,
                vs=float(rng.uniform(0, 30)),
                vl=float(rng.uniform(-0.3, 0.3)),
            ),
        )
        rough = RoughPath(s=stations, l=rng.choice([0.0, 3.5, 7.0], size=41))
        window = CorridorConfig().window(ego.speed)
        c = build_corridor(stations, rough, ego, _predicted(obs), LANES, window, SafetyConfig())
        box = boxes_along_path(_predicted(obs), stations, ego, 1.0, 0.3)
        hit = (stations + 2.5 > box.s_min[0]) & (stations - 2.5 < box.s_max[0])
        overlap = (c.l_min < box.l_max[0]) & (c.l_max > box.l_min[0])
        assert not np.any(hit & overlap)


def test_eight_rows_equal_the_two_sided_rows():
    rng = np.random.default_rng(0)
    A8 = a_sub(2.1, 2.8)
    for _ in range(200):
        lmin_f, lmin_b = rng.uniform(-2, 0, 2)
        lmax_f, lmax_b = rng.uniform(0, 2, 2) + 1.9
        x = np.array([rng.uniform(-2, 4), rng.uniform(-0.3, 0.3), 0.0])
        eight = bool(np.all(A8 @ x <= b_sub(lmin_f, lmax_f, lmin_b, lmax_b, 1.868)))
        front, rear = x[0] + 2.1 * x[1], x[0] - 2.8 * x[1]
        two = (lmin_f + 0.934 <= front <= lmax_f - 0.934) and (
            lmin_b + 0.934 <= rear <= lmax_b - 0.934
        )
        assert eight == two


def test_one_mpc_step_equals_kkt_solve_without_active_inequalities():
    cfg, ds = MpcConfig(horizon=6), 5.0
    mpc = condense(cfg, GEO, ds)
    n = cfg.horizon
    A, B = system_matrices(ds)
    x0 = np.array([0.3, 0.01, 0.0])
    l_ref = np.full(n, 0.0)
    # direct equality-constrained QP in (x_1..x_N, u_0..u_{N-1}): KKT system, with the
    # weights read at Δs0 = 0.5 m and scaled to the step: w_l'' (5/0.5)², w_u (5/0.5)⁴
    Q = np.diag([cfg.w_l, cfg.w_dl, cfg.w_ddl * 100.0])
    Hx = scipy.linalg.block_diag(*([Q] * (n - 1)), cfg.w_end * np.eye(3))
    H = scipy.linalg.block_diag(2 * Hx, 2 * cfg.w_u * 1e4 * np.eye(n))
    g = np.zeros(4 * n)
    Aeq = np.zeros((3 * n, 4 * n))
    beq = np.zeros(3 * n)
    for k in range(n):
        Aeq[3 * k : 3 * k + 3, 3 * k : 3 * k + 3] = np.eye(3)
        if k > 0:
            Aeq[3 * k : 3 * k + 3, 3 * (k - 1) : 3 * k] = -A
        else:
            beq[0:3] = A @ x0
        Aeq[3 * k : 3 * k + 3, 3 * n + k] = -B
    kkt = np.block([[H, Aeq.T], [Aeq, np.zeros((3 * n, 3 * n))]])
    sol = np.linalg.solve(kkt, np.concatenate([-g, beq]))
    u_kkt = sol[3 * n : 4 * n]
    wide = Corridor(
        s=ds * np.arange(2 * n + 1), l_min=np.full(2 * n + 1, -50.0), l_max=np.full(2 * n + 1, 50.0)
    )
    bounds = horizon_bounds(mpc, wide, (np.full(2 * n + 1, -np.inf), np.full(2 * n + 1, np.inf)))
    for solver in ("daqp", "osqp"):
        backend = make_backend(solver, mpc.H, mpc.M, cfg.u_max, cfg.osqp_eps)
        shift = mpc.Mx @ x0
        res = backend.solve(
            mpc.Fx @ x0 - mpc.Fr @ l_ref, bounds.lower[0], bounds.upper[0], shift
        )
        assert np.max(np.abs(u_kkt)) < cfg.u_max  # no inequality active
        np.testing.assert_allclose(res.x, u_kkt, atol=1e-8)


@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_refined_path_satisfies_every_constraint(solver):
    cfg, ds = MpcConfig(solver=solver), 5.0
    mpc = condense(cfg, GEO, ds)
    backend = make_backend(solver, mpc.H, mpc.M, cfg.u_max, cfg.osqp_eps)
    n = cfg.horizon
    st = ds * np.arange(2 * n + 1)
    lmin = np.full(st.size, -1.75)
    lmax = np.full(st.size, 1.75)
    lmax[10:] = 5.25
    lmin[16:30] = 1.3
    corridor = Corridor(s=st, l_min=lmin, l_max=lmax)
    res = receding_horizon(mpc, backend, np.array([0.1, 0.0, 0.0]), corridor)
    p = res.path
    assert p is not None and res.solves == n and p.s.size == n + 1
    A, B = system_matrices(ds)
    x = np.stack([p.l, p.dl, p.ddl], axis=1)
    for k in range(n):
        np.testing.assert_allclose(x[k + 1], A @ x[k] + B * p.dddl[k], rtol=0, atol=1e-12)
    tol = 1e-6
    assert np.all(np.abs(p.dddl) <= cfg.u_max + tol)
    assert np.all(np.abs(np.diff(p.dl)) <= cfg.delta_dl_max + tol)
    assert np.all(np.abs(np.diff(p.ddl)) <= cfg.delta_ddl_max + tol)
    # executed state x_i is step 1 of receding solve i - 1; its rows: stations
    # min(i + ceil(d1/ds), last) and max(i - ceil(d2/ds), 1)
    for i in range(1, n + 1):
        f, b = influence_indices(n, ds, GEO.d_front, GEO.d_rear, i - 1, st.size - 1)
        fi, bi = f[0], b[0]
        assert fi == min(i + math.ceil(GEO.d_front / ds), st.size - 1)
        assert bi == max(i - math.ceil(GEO.d_rear / ds), 1)
        rows = a_sub(GEO.d_front, GEO.d_rear) @ x[i]
        rhs = b_sub(lmin[fi], lmax[fi], lmin[bi], lmax[bi], GEO.width)
        assert np.all(rows <= rhs + tol)
    assert p.l[-1] > 1.75 + 0.934  # the lane change happened


def test_rate_limited_bounds_by_hand():
    st = 10.0 * np.arange(5)
    target_lo = np.array([-1.75, -1.75, 1.75, 1.75, -1.75])
    target_hi = np.array([5.25, 1.75, 1.75, 5.25, 1.75])
    # inward by at most 1 m per 10 m, outward at once
    lo, hi = rate_limited_bounds(st, target_lo, target_hi, (-1.75, 5.25), 0.1, False)
    np.testing.assert_allclose(hi, [5.25, 4.25, 3.25, 5.25, 4.25])
    np.testing.assert_allclose(lo, [-1.75, -1.75, -0.75, 0.25, -1.75])
    # outward limited too: from (0, 1) the upper bound climbs 1 m per station
    lo, hi = rate_limited_bounds(st, target_lo, target_hi, (0.0, 1.0), 0.1, True)
    np.testing.assert_allclose(hi, [1.0, 1.75, 1.75, 2.75, 1.75])
    np.testing.assert_allclose(lo, [0.0, -1.0, 0.0, 1.0, 0.0])


def test_anticipated_bounds_by_hand():
    # a cut lifting l_min to 2 m at 40-50 m and a lane closing (l_max 1.75) at 30 m: read
    # backwards each inward step is reached at 1 m per 10 m station
    st = 10.0 * np.arange(9)
    lo, hi = anticipated_bounds(st, np.array([-1.75] * 4 + [2.0] * 2 + [-1.75] * 3),
                                np.array([5.25] * 3 + [1.75] + [5.25] * 5), 0.1)
    np.testing.assert_allclose(lo, [-1.75, -1.0, 0.0, 1.0, 2.0, 2.0, -1.75, -1.75, -1.75])
    np.testing.assert_allclose(hi, [4.75, 3.75, 2.75, 1.75] + [5.25] * 5)


LANES2 = LaneLayout.uniform(2, 3.5, 0)
FREE2 = _predicted((), LANES2)  # no targets
WINDOW = 35.0  # per 10 m station: reference bounds move 2 m, constraint bounds 1 m inward


def test_return_releases_the_lane_the_ego_leaves_at_the_limited_rate():
    # the ego straddles the lane line (centre 1.9 m, half width 0.934 m: 0.966 .. 2.834 m)
    # on its way back to lane 0, where the rough path already is
    stations = 10.0 * np.arange(9)
    ego = EgoFrenetState(s=0.0, l=1.9, dl=0.0, ddl=0.0, speed=20.0)
    rough = RoughPath(s=stations, l=np.zeros(9))
    c = build_corridor(stations, rough, ego, FREE2, LANES2, WINDOW, SafetyConfig(), 1.868)
    # constraint: lane 0 plus the ego at its station, then lane 0 (inward 1 m per station)
    np.testing.assert_allclose(c.l_max[:3], [2.834, 1.834, 1.75])
    np.testing.assert_allclose(c.l_min, -1.75)
    # reference corridor: (0.966, 2.834) -> (-1.034, 1.75) -> lane 0; centres 1.9, 0.358, 0
    np.testing.assert_allclose(c.l_ref[:4], [1.9, 0.358, 0.0, 0.0])
    # a car drifted inside its lane: the reference starts at it and is the lane centre after
    drifted = EgoFrenetState(s=0.0, l=0.6, dl=0.0, ddl=0.0, speed=20.0)
    c = build_corridor(stations, rough, drifted, FREE2, LANES2, WINDOW, SafetyConfig(), 1.868)
    np.testing.assert_allclose(c.l_max, 1.75)
    np.testing.assert_allclose(c.l_ref, [0.6] + [0.0] * 8)


def test_departure_widens_the_constraint_at_once_and_the_reference_gradually():
    # rough path in lane 0 up to 30 m, in lane 1 from 40 m on; window 35 m
    stations = 10.0 * np.arange(9)
    ego = EgoFrenetState(s=0.0, l=0.0, dl=0.0, ddl=0.0, speed=20.0)
    rough = RoughPath(s=stations, l=np.where(stations >= 40.0, 3.5, 0.0))
    c = build_corridor(stations, rough, ego, FREE2, LANES2, WINDOW, SafetyConfig(), 1.868)
    # station 0 sees lane 1 only beyond 35 m: one lane; from station 1 on both lanes at once
    np.testing.assert_allclose(c.l_max, [1.75] + [5.25] * 8)
    # lower bound leaves lane 0 once the path is in lane 1 (40 m), 1 m per station
    np.testing.assert_allclose(c.l_min, [-1.75] * 4 + [-0.75, 0.25, 1.25, 1.75, 1.75])
    # reference corridor from the footprint (-0.934, 0.934), 2 m per station: upper bound
    # 2.934, 4.934, 5.25; lower bound -1.75 until it rises to 0.25, 1.75 from 40 m on
    np.testing.assert_allclose(c.l_ref, [0.0, 0.592, 1.592, 1.75, 2.75, 3.5, 3.5, 3.5, 3.5])
