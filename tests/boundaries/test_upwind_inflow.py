"""Upwind inflow (§5): candidates, back-trace, exclusion, cap, variants."""

import numpy as np
import pytest
from helpers import R_AIR, context, particles, scene

from kazakami.boundaries.faces import FACE_INDEX, signed_distance
from kazakami.boundaries.upwind_inflow import UpwindInflow, back_trace, scan_shell

UPWIND = {"y-": "wall", **{f: {"type": "outflow", "inflow": "upwind"}
                           for f in ("x-", "x+", "y+", "z-", "z+")}}
X_MINUS = FACE_INDEX["x-"]


def test_candidates_are_exactly_those_meeting_all_three_conditions():
    c_near, c_dens, rho_0, v_min = 3.0, 1.2, 1.2, 1.0
    rng = np.random.default_rng(4)
    rows = []
    for near in (True, False):
        for sparse in (True, False):
            for inward in (True, False):
                for _ in range(5):
                    d_b = (rng.uniform(-0.9, 0.9) * c_near * R_AIR if near
                           else rng.uniform(1.05, 3) * c_near * R_AIR)
                    rho = (rng.uniform(0, 0.99) * c_dens * rho_0 if sparse
                           else rng.uniform(1.01, 2) * c_dens * rho_0)
                    u_n = rng.uniform(1.01, 4) * v_min if inward else rng.uniform(-3, 0.99) * v_min
                    rows.append((d_b, rho, u_n, near and sparse and inward))
    d_b, rho, u_n, want = map(np.array, zip(*rows))
    n = len(rows)
    pos = np.column_stack([d_b, rng.uniform(0, 4, n), rng.uniform(0, 4, n)])
    vel = np.column_stack([u_n, rng.normal(size=n), rng.normal(size=n)])
    kind = np.zeros(n, np.uint8)
    doomed = np.zeros(n, bool)
    pending = np.zeros(n, bool)
    kind[0], doomed[1], pending[2] = 2, True, True  # a wall, deleted, pending: never candidates
    near = np.arange(1, n)  # only the shell is searched: row 0 is outside it
    shell = scan_shell(near, pos, vel, np.full(n, R_AIR), rho, kind, doomed, pending, [X_MINUS],
                       np.array([4.0, 4, 4]), c_near, c_dens, rho_0, v_min, 0.0)
    got = shell.rows
    want[:3] = False
    assert list(got) == list(np.flatnonzero(want)) and len(got) == want.sum() > 0
    assert (shell.face == X_MINUS).all()
    assert np.array_equal(shell.d_b, d_b[got]) and np.array_equal(shell.u_n, u_n[got])
    assert list(shell.pending) == [2]  # pending rows are the paper rule's obstacles


def test_the_shell_obstacles_are_every_live_row_within_reach_of_a_face():
    box = np.array([4.0, 4.0, 4.0])
    pos = np.array([[0.1, 2, 2], [0.5, 2, 2], [2, 2, 3.95], [2, 2, 2], [-0.2, 2, 2], [0.1, 2, 2]])
    n = len(pos)
    doomed = np.zeros(n, bool)
    doomed[5] = True
    kind = np.array([0, 0, 2, 0, 0, 0], np.uint8)  # a wall near z+ is an obstacle too
    shell = scan_shell(np.arange(n), pos, np.zeros((n, 3)), np.full(n, R_AIR), np.zeros(n), kind,
                       doomed, np.zeros(n, bool), [X_MINUS, FACE_INDEX["z+"]], box, 3.0, 1.2,
                       1.0, 1.0, 0.3)
    assert list(shell.close) == [0, 2, 4]


def test_a_row_near_an_edge_is_a_candidate_of_both_faces_in_face_order():
    box = np.array([4.0, 4.0, 4.0])
    x_plus, z_minus = FACE_INDEX["x+"], FACE_INDEX["z-"]
    pos = np.array([[3.95, 2.0, 0.05], [2.0, 2.0, 0.05], [3.95, 2.0, 2.0]])
    vel = np.array([[-2.0, 0.0, 2.0], [0.0, 0.0, 2.0], [-2.0, 0.0, 0.0]])
    shell = scan_shell(np.arange(3), pos, vel, np.full(3, R_AIR), np.zeros(3),
                       np.zeros(3, np.uint8), np.zeros(3, bool), np.zeros(3, bool),
                       [z_minus, x_plus], box, 3.0, 1.2, 1.0, 1.0, 0.0)
    pairs = list(zip(shell.rows, shell.face))
    assert pairs == [(0, z_minus), (1, z_minus), (0, x_plus), (2, x_plus)]
    np.testing.assert_allclose(shell.d_b, [0.05, 0.05, 0.05, 0.05])
    np.testing.assert_allclose(shell.u_n, [2.0, 2.0, 2.0, 2.0])


def test_back_trace_touches_the_face_from_outside():
    x = np.array([[0.3, 2.0, 2.0]])
    u = np.array([[2.0, 0.5, -0.3]])
    r_new = np.array([0.19])
    p = back_trace(x, u, x[:, 0], u[:, 0], np.array([R_AIR]), r_new, 0.8)
    assert signed_distance(p, X_MINUS, [4, 4, 4])[0] == pytest.approx(-0.19, abs=1e-14)
    direction = (x - p) / np.linalg.norm(x - p)
    assert np.allclose(direction, u / np.linalg.norm(u))  # on the back-traced ray


def test_back_trace_keeps_the_minimum_separation():
    x = np.array([[-0.15, 2.0, 2.0]])  # already outside: touching would need s < 2 r c_dis
    u = np.array([[3.0, 0.0, 1.0]])
    p = back_trace(x, u, x[:, 0], u[:, 0], np.array([R_AIR]), np.array([R_AIR]), 0.8)
    assert np.linalg.norm(p - x) == pytest.approx(2 * R_AIR * 0.8, rel=1e-14)
    assert np.allclose((x - p) / np.linalg.norm(x - p), u / np.linalg.norm(u))
    assert signed_distance(p, X_MINUS, [4, 4, 4])[0] < -R_AIR


@pytest.mark.parametrize("variant", ["paper", "smoothed"])
def test_exclusion_keeps_the_faster_of_two_close_candidates(variant):
    s = scene({**UPWIND, "upwind": {"variant": variant}})
    p = particles([[0.1, 2.0, 2.0], [0.1, 2.1, 2.0], [0.1, 3.0, 1.0]],
                  [[2.0, 0.0, 0.0], [2.5, 0.0, 0.0], [1.5, 0.0, 0.0]])
    ctx, _box = context(s, p)
    UpwindInflow([X_MINUS], s, None).apply(ctx)
    new = np.flatnonzero(p.pending)
    assert len(new) == 2
    assert sorted(p.velocity[new, 0]) == [1.5, 2.5]  # the slower of the close pair lost
    assert ctx.events.inflow[X_MINUS] == 2


def test_cap_stops_accepting():
    s = scene(UPWIND)
    p = particles([[0.1, y, 2.0] for y in (0.5, 1.5, 2.5, 3.5)],
                  [[2.0 + y, 0, 0] for y in range(4)])
    ctx, _ = context(s, p, n_air_init=6)  # 4 fluid now: room for 2
    UpwindInflow([X_MINUS], s, None).apply(ctx)
    assert p.pending.sum() == 2 and ctx.n_fluid == 6
    assert sorted(p.velocity[p.pending, 0]) == [4.0, 5.0]  # fastest first


@pytest.mark.parametrize("variant, cap, expected", [("paper", None, 0), ("smoothed", None, 0),
                                                     ("farfield", None, 0), ("smoothed", 1.5, 2),
                                                     ("paper", 1.25, 1)])
def test_cap_is_a_multiple_of_the_initial_air(variant, cap, expected):
    """`cap` N_air_init is the ceiling: 1 for the paper (§5.3), 1.1 for smoothed, 1.05 for
    farfield; here the box is full (4 fluid, N_air_init = 4), so only a cap from 1.25 leaves
    room."""
    s = scene({**UPWIND, "upwind": {"variant": variant, "cap": cap}})
    default = {"paper": 1.0, "smoothed": 1.1, "farfield": 1.05}[variant]
    assert s.boundary.upwind.cap_factor == (cap or default)
    p = particles([[0.1, y, 2.0] for y in (0.5, 1.5, 2.5, 3.5)],
                  [[2.0 + y, 0, 0] for y in range(4)])
    ctx, _ = context(s, p, n_air_init=4)
    UpwindInflow([X_MINUS], s, None).apply(ctx)
    assert p.pending.sum() == expected  # int(cap * 4) - 4
    assert sorted(p.velocity[p.pending, 0]) == [5.0 - k for k in range(expected)][::-1]


def test_paper_uses_own_velocity_smoothed_the_averaged_one():
    pos, vel, avg = [[0.1, 2.0, 2.0]], [[2.0, 0.0, 0.0]], np.array([[0.5, 0.0, 0.0]])
    for variant, expected in (("paper", 1), ("smoothed", 0)):  # averaged speed 0.5 < v_min
        s = scene({**UPWIND, "upwind": {"variant": variant}})
        p = particles(pos, vel)
        ctx, _ = context(s, p, u_avg=avg)
        UpwindInflow([X_MINUS], s, None).apply(ctx)
        assert p.pending.sum() == expected


def test_smoothed_excludes_around_any_particle_paper_only_pending():
    for variant, expected in (("paper", 1), ("smoothed", 0)):
        s = scene({**UPWIND, "upwind": {"variant": variant}})
        # the candidate, and an ordinary fluid particle just where its trace lands
        p = particles([[0.1, 2.0, 2.0], [-0.2, 2.0, 2.0]], [[2.0, 0, 0], [0.0, 0, 0]])
        ctx, _ = context(s, p)
        UpwindInflow([X_MINUS], s, None).apply(ctx)
        assert p.pending.sum() == expected, variant


def test_trace_outside_the_face_rectangle_is_rejected():
    s = scene(UPWIND)
    p = particles([[0.1, 0.05, 2.0]], [[2.0, 3.0, 0.0]])  # traced to y < 0
    ctx, _ = context(s, p)
    UpwindInflow([X_MINUS], s, None).apply(ctx)
    assert p.pending.sum() == 0


@pytest.mark.parametrize("variant", ["paper", "smoothed"])
def test_cap_holds_over_a_whole_run(tmp_path, variant):
    """Inflow never takes `n_air + n_flame + n_pending` above `cap` times the initial air count
    (log.csv; `cap` = 1 for the paper, 1.1 for smoothed).

    Emitted flames are fluid too and are not capped (an explosion adds them to a full box),
    so the count may exceed the cap only by flames, and never in a step with inflow."""
    import json

    from kazakami.cli import main
    from kazakami.io.steplog import read_log
    from kazakami.scene import load_scene

    out = tmp_path / "run"
    assert main(["run", "demo", "-q", "-o", str(out), "--duration", "1.0",
                 "--set", "air.settle=none", "--set", "domain.size=[5.0, 4.0, 5.0]",
                 "--set", "explosion[0].position=[2.5, 1.0, 2.5]",
                 "--set", "explosion[0].count=800", "--set", "explosion[0].duration=0.5",
                 "--set", f"boundary.upwind.variant='{variant}'"]) == 0
    log = read_log(out / "log.csv")
    cap = load_scene(out / "scene.toml").boundary.upwind.cap_factor
    assert cap == {"paper": 1.0, "smoothed": 1.1}[variant]
    ceiling = int(cap * json.loads((out / "summary.json").read_text())["n_air_init"])
    total = np.array(log["n_air"]) + np.array(log["n_flame"]) + np.array(log["n_pending"])
    inflow = sum(np.array(log[f"inflow_{f}"]) for f in ("x-", "x+", "y+", "z-", "z+"))
    outflow = sum(np.array(log[f"outflow_{f}"]) for f in ("x-", "x+", "y+", "z-", "z+"))
    assert outflow.sum() > 100 and inflow.sum() > 100  # the explosion pushed air through
    assert (total[inflow > 0] <= ceiling).all()
    new_flames = np.diff(np.array(log["n_flame"]), prepend=0).clip(min=0)
    previous = np.concatenate([[ceiling], total[:-1]])
    assert (total <= np.maximum(previous, ceiling) + new_flames).all()
    assert total[-1] <= ceiling  # once the flames are out, the cap holds outright
    assert log["n_flame"][-1] > 0

