"""How far is the stiffness limit from the integrator's true stability edge?

The step's stiffness limit is `dt = c_stiff sqrt(min_i m_i / K_i)` with `K_i = sum_j c_int |dw/dd|`
(SPEC §3), a scalar Gershgorin bound. Semi-implicit Euler is stable for a linear system while
`omega_max dt < 2`, where `omega_max^2` is the largest eigenvalue of `M^-1/2 H M^-1/2` and `H` the
Hessian of the repulsion's potential. This assembles `H` exactly (each pair's block
`k rr^T - (F / d)(I - rr^T)`, wall particles fixed, the open faces' virtual neighbours as springs
to the face), finds `omega_max` with scipy's Lanczos solver and prints the `c_stiff` at which the
limit would reach the edge, `c* = 2 / (omega_max sqrt(min m / K))`, for the scene's atmosphere
at rest and, with `--at`, at later times of the run.

    python benchmarks/stiffness_spectrum.py fig9a --resolution 0.5 --at 0 1 3
"""

from __future__ import annotations

import argparse
import math

import harness
import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import eigsh
from scipy.spatial import cKDTree

from kazakami import Simulation, load_scene
from kazakami.particles import WALL


def hessian(sim) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray]:
    """(H over the active fluid particles, their masses, their K_i as the pair pass sums it)."""
    p, m = sim.particles, sim.scene.model
    n = p.n
    pos, rad, kind, pending = p.position[:n], p.radius[:n], p.kind[:n], p.pending[:n]
    moving = (kind != WALL) & ~pending
    index = np.full(n, -1)
    index[moving] = np.arange(moving.sum())
    tree = cKDTree(pos)
    pairs = tree.query_pairs(2.0 * rad.max(), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    pairs = pairs[~pending[i] & ~pending[j]]
    i, j = pairs[:, 0], pairs[:, 1]
    dx = pos[i] - pos[j]
    d = np.linalg.norm(dx, axis=1)
    R = rad[i] + rad[j]
    keep = (d < R) & (d > 0)
    i, j, dx, d, R = i[keep], j[keep], dx[keep], d[keep], R[keep]
    if m.weight != "linear":
        raise SystemExit("stiffness_spectrum: only model.weight = 'linear' is assembled")
    k = m.c_int / R                       # radial stiffness |dF/dd|
    t = -m.c_int * (1.0 - d / R) / d      # tangential: -F/d (repulsion softens it)
    rr = (dx / d[:, None])[:, :, None] * (dx / d[:, None])[:, None, :]
    blocks = k[:, None, None] * rr + t[:, None, None] * (np.eye(3) - rr)
    N = int(moving.sum())
    rows, cols, vals = [], [], []

    def add(a, b, B, sign):
        for r_ in range(3):
            for c_ in range(3):
                rows.append(3 * a + r_)
                cols.append(3 * b + c_)
                vals.append(sign * B[:, r_, c_])

    for a, b in ((i, j), (j, i)):
        on = moving[a]
        add(index[a[on]], index[a[on]], blocks[on], 1.0)          # diagonal, walls included
        both = on & moving[b]
        add(index[a[both]], index[b[both]], blocks[both], -1.0)
    K = np.zeros(n)
    np.add.at(K, i, k)
    np.add.at(K, j, k)
    # (periodic faces are not wrapped: a periodic scene's pairs across them are left out)
    # open faces: a spring of stiffness c_int / (2 r) to the face while the virtual push acts
    c_dis = sim.scene.air.spacing_factor
    for face, is_open in enumerate(sim.open_face):
        if not is_open:
            continue
        axis, lower = face // 2, face % 2 == 0
        d_b = pos[:, axis] if lower else sim.box[axis] - pos[:, axis]
        dv = 2 * rad * c_dis + np.maximum(d_b, 0.0)
        on = moving & (dv < 2 * rad)
        ks = m.c_int / (2 * rad[on])
        K[on] += ks
        idx = 3 * index[on] + axis
        rows.append(idx)
        cols.append(idx)
        vals.append(ks)
    H = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(3 * N, 3 * N))
    return H, p.mass[:n][moving], K[moving]


def edge(sim) -> dict:
    H, mass, K = hessian(sim)
    s = 1.0 / np.sqrt(np.repeat(mass, 3))
    A = sp.diags(s) @ H @ sp.diags(s)
    lam = float(eigsh(A, k=1, which="LA", return_eigenvectors=False, tol=1e-4)[0])
    with_k = K > 0
    mk = float(np.min(mass[with_k] / K[with_k]))
    gershgorin = float(np.max(2 * K[with_k] / mass[with_k]))
    return {"n": len(mass), "omega_max": math.sqrt(lam), "dt_edge": 2 / math.sqrt(lam),
            "dt_limit_per_c": math.sqrt(mk), "c_edge": 2 / (math.sqrt(lam) * math.sqrt(mk)),
            "lam_over_bound": lam / gershgorin}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("--resolution", type=float, default=1.0)
    ap.add_argument("--at", nargs="+", type=float, default=[0.0], help="times of the run (s)")
    ap.add_argument("--set", action="append", default=[], help="scene overrides, KEY=VALUE")
    args = ap.parse_args(argv)
    machine = harness.print_header(f"stiffness spectrum: {args.scene} at {args.resolution:g}")
    scene = load_scene(args.scene, overrides=args.set, resolution=args.resolution)
    sim = Simulation(scene, progress=True)
    c_stiff = scene.time.c_stiff
    print("| t (s) | active fluid | omega_max (1/s) | edge dt (ms) | limit at c_stiff = "
          f"{c_stiff:g} (ms) | omega_max dt there | c_stiff at the edge | omega_max^2 / (2K/m)max |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for t in sorted(args.at):
        while sim.time < t - 1e-9:
            sim.step()
        e = edge(sim)
        dt = c_stiff * e["dt_limit_per_c"]
        print(f"| {sim.time:.2f} | {e['n']:,} | {e['omega_max']:.1f} | {1e3 * e['dt_edge']:.2f} | "
              f"{1e3 * dt:.2f} | {e['omega_max'] * dt:.2f} | {e['c_edge']:.2f} | "
              f"{e['lam_over_bound']:.3f} |", flush=True)
    harness.print_footer(machine)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
