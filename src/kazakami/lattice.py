"""Initial placement (§4.2): a simple cubic lattice whose centres lie on every face.

Spacing `s = 2 r_air c_dis`; each requested length is rounded to a whole number of spacings,
`n = round(L / s)`, giving `n + 1` positions per axis. Positions on a wall face hold wall
particles, all others air (open-face positions included). This reproduces Table 1 exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .faces import FACE_NAMES

if TYPE_CHECKING:  # the scene is read, never built, here
    from .scene.schema import Scene



def air_radius(mass: float, temperature: float, k: float) -> float:
    """Radius from temperature (§3, eq. 7–8): `V = k m T`, `r = (3V / 4π)^(1/3)`."""
    return (3.0 * k * mass * temperature / (4.0 * math.pi)) ** (1.0 / 3.0)


@dataclass(frozen=True)
class Lattice:
    """The rounded domain and its lattice; counts follow from the wall faces alone."""

    spacing: float
    r_air: float
    cells: tuple[int, int, int]  # n per axis; positions per axis = n + 1
    walls: tuple[str, ...]

    @property
    def positions_per_axis(self) -> tuple[int, int, int]:
        return tuple(n + 1 for n in self.cells)

    @property
    def size(self) -> tuple[float, float, float]:
        """The rounded domain lengths `n s`."""
        return tuple(n * self.spacing for n in self.cells)

    def wall_mask(self) -> np.ndarray:
        """Boolean (nx+1, ny+1, nz+1): lattice positions on a wall face."""
        shape = self.positions_per_axis
        mask = np.zeros(shape, dtype=bool)
        for face in self.walls:
            axis = "xyz".index(face[0])
            index = 0 if face[1] == "-" else shape[axis] - 1
            sl = [slice(None)] * 3
            sl[axis] = index
            mask[tuple(sl)] = True
        return mask

    def counts(self) -> tuple[int, int]:
        """(air, wall) particle counts of the placement, without placing it: air fills the
        positions off the wall faces, per axis all but one per wall face."""
        total = math.prod(self.positions_per_axis)
        air = math.prod(max(0, m - sum(f[0] == a for f in self.walls))
                        for a, m in zip("xyz", self.positions_per_axis))
        return air, total - air

    def positions(self) -> tuple[np.ndarray, np.ndarray]:
        """Air and wall positions, each (N, 3) float64, in x-major lattice order."""
        axes = [np.arange(m) * self.spacing for m in self.positions_per_axis]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
        mask = self.wall_mask()
        return grid[~mask].reshape(-1, 3), grid[mask].reshape(-1, 3)


def lattice_for(scene: Scene) -> Lattice:
    """The §4.2 lattice of a scene."""
    r = air_radius(scene.air.mass, scene.air.temperature, scene.model.k)
    s = 2.0 * r * scene.air.spacing_factor
    cells = tuple(max(1, round(L / s)) for L in scene.domain.size)
    walls = tuple(f for f, rule in scene.boundary.faces.items() if rule.type == "wall")
    return Lattice(spacing=s, r_air=r, cells=cells,
                   walls=tuple(f for f in FACE_NAMES if f in walls))
