"""Where the settle starts (`[air] packing`): the §4 lattice, or a face-centred cubic crystal.

`"disordered"` (default): the §4 lattice itself (SPEC §4 [choice, settle]), which melts into a
disordered packing during the minimisation.

`"fcc"`: the even sites of a simple cubic grid of half the FCC cell, which is a
face-centred cubic crystal, at `FCC_DENSITY` of the §4 lattice's number density. Each axis is
stretched slightly (its length changes by at most half a layer spacing) so that a layer lies on
both faces, as the §4 lattice's does; sites on wall planes are left to the wall particles.

Why a crystal: the §4 simple cubic lattice is unstable (its planes slide), so FIRE from it first
melts the whole domain and then squeezes a tenth of the air out through the open faces, and
the disordered packing that results keeps rearranging locally for thousands of steps before it
locks (10,768 force evaluations for Fig. 9 (a)). A close-packed crystal of soft repulsive
spheres is a stable minimum: only its faces relax. Measured (`benchmarks/settle_time.py
--packing fcc`): 258 evaluations for Fig. 9 (a), 16-18 s on 2 cores.

Why 0.88: a crystal face carries its pressure on `2 / a^2` particles per area, each held by the
open-face support with at most `c_int (1 - c_dis)`. At 0.9 of the lattice density the load per
face particle comes to 0.99 of that (estimated from the virial of the perfect crystal), with
no margin; at 0.88 it is 0.89.

Why it is not the default: the rest of kazakami was tuned on the disordered atmosphere, and the
upwind rule does not keep a steady wind through the crystal. In the box of
`tests/boundaries/test_crossflow.py` (8 x 5 x 8, u = (2, 0, 0), 3 s) the core wind ended at
-0.32 instead of 1.51, with 26 injections on the upstream face x- and 3,571 on x+
(`python benchmarks/wind_start.py --packing fcc --duration 3`). Why, measured in that box:
- the crystal's outer layers sit just inside the faces, so the first particle leaves through x+
  only at t = 0.081 s, and until then the cap leaves the upwind rule no room;
- meanwhile the x- layers, no longer held by the support once the crystal moves off it, are
  pushed back by the crystal's pressure: their median inward speed is 1.39 at t = 0.040 s and
  0.16 at 0.081 s, below `v_min`, so they are never candidates again;
- from the disordered packing, which has particles out to `d_b = -r`, the first outflow and the
  first x- inflow both come in the first step (t = 0.006 s).
The crystal itself is as quiet as the disordered packing (`tests/test_settle.py`).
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
