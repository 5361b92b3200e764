"""Where the settle starts (`[air] packing`): a face-centred cubic crystal, or the §4 lattice.

`"fcc"` (default): the even sites of a simple cubic grid of half the FCC cell, which is a
face-centred cubic crystal, at `FCC_DENSITY` of the §4 lattice's number density. Each axis is
stretched slightly (its length changes by at most half a layer spacing) so that a layer lies on
both faces, as the §4 lattice's does; sites on wall planes are left to the wall particles.

`"disordered"`: the §4 lattice itself (SPEC §4 [choice, settle]), which melts into a
disordered packing during the minimisation.

Why a crystal: the §4 simple cubic lattice is unstable (its planes slide), so FIRE from it first
melts the whole domain and then squeezes a tenth of the air out through the open faces, and
the disordered packing that results keeps rearranging locally for thousands of steps before it
locks (10,768 force evaluations for Fig. 9 (a)). A close-packed crystal of soft repulsive
spheres is a stable minimum: only its faces relax. Measured (`benchmarks/settle_time.py`):
258 evaluations for Fig. 9 (a), 15-18 s on 2 cores (three cold runs).

Why 0.88: a crystal face carries its pressure on `2 / a^2` particles per area, each held by the
open-face support with at most `c_int (1 - c_dis)`. At 0.9 of the lattice density the load per
face particle comes to 0.99 of that (estimated from the virial of the perfect crystal), with
no margin; at 0.88 it is 0.89.

What a steady wind needs from it: the box's air count. The crystal holds less air than the
disordered packing (14,256 against 14,953 in the crossflow box of
`tests/boundaries/test_crossflow.py`; the disordered packing sits at the open-face support's
limit, with particles out to `d_b = -r`), and a wind through the box needs the count at that
limit: the gas is pressed against the downstream face until it leaks, so if the upwind rule may
only refill to the crystal's count, the gas thins upstream and the wind dies. Measured in that
box (8 x 5 x 8, u = (2, 0, 0), 3 s; `python studies/wind_start.py --cap 1.0`): with the
paper's cap (`N_air_init`) the crystal's core wind ended at -0.32 (26 injections on the upstream
face x-, 3,571 on x+); the disordered packing's wind died too when its cap was lowered 2% or 4%
below its own count (0.58 and 0.06). So the smoothed upwind variant may fill the box above
`N_air_init` (its cap, `[boundary.upwind] cap`, is 1.1; docs/history/upwind.md): the crystal's count
rises by 6-7% and stops there by itself, and the wind holds (core wind 1.49-1.68 at 3 s over
three seeds). Denser crystals were no way out (16 x 8 x 16 box): at 0.90 of the lattice the
faces sit at the support's limit and the wind still died (0.53 at 3 s) under the paper's cap; at
0.91 the faces disorder during the settle (1,190 evaluations), and from 0.92 they leak and whole
layers leave (791-2,596 evaluations, ending at 0.876-0.900 of the lattice).
The crystal is as quiet as the disordered packing (`tests/test_settle.py`). It holds a rising
plume back somewhat: in Fig. 8 (resolution 0.4) the flame front at 10 s is 12-22% lower than in
the disordered atmosphere (two seeds each; docs/history/upwind.md).
"""

from __future__ import annotations

import numpy as np

from ..lattice import Lattice

#: Number density of the crystal relative to the §4 lattice (`1 / spacing^3`).
FCC_DENSITY = 0.88


def fcc_cell(spacing: float) -> float:
    """Side `a` of the cubic FCC cell at `FCC_DENSITY` (four particles per cell)."""
    return (4.0 / FCC_DENSITY) ** (1.0 / 3.0) * spacing


def fcc_positions(lattice: Lattice) -> np.ndarray:
    """(N, 3) FCC air positions over `lattice`'s domain (see the module docstring), in x-major
    order of the half-cell grid."""
    half = 0.5 * fcc_cell(lattice.spacing)
    size = np.array(lattice.size, np.float64)
    layers = np.maximum(1, np.rint(size / half)).astype(int)  # layer gaps per axis
    ijk = np.stack(np.meshgrid(*[np.arange(n + 1) for n in layers], indexing="ij"),
                   -1).reshape(-1, 3)
    keep = ijk.sum(axis=1) % 2 == 0
    for face in lattice.walls:
        axis = "xyz".index(face[0])
        keep &= ijk[:, axis] != (0 if face[1] == "-" else layers[axis])
    return ijk[keep] * (size / layers)


def start_positions(packing: str, lattice: Lattice) -> np.ndarray:
    """The air positions the settle starts from, before the seeded perturbation."""
    if packing == "fcc":
        return fcc_positions(lattice)
    if packing == "disordered":
        return lattice.positions()[0]
    raise ValueError(f"air.packing: expected 'fcc' or 'disordered', got {packing!r}")
