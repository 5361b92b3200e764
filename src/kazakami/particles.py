"""The particle state: one struct of numpy arrays with spare capacity (DESIGN "The state").

Air, flame and wall particles share the arrays so that the pair pass treats walls as
neighbours like any other. Rows `[0, n)` are live. Adding appends into spare rows (growing by a
factor when needed, up to a hard limit that raises `CapacityError`); deleting compacts in
order, so runs stay deterministic. Ids come from a counter and are never reused.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

AIR, FLAME, WALL = 0, 1, 2
KIND_NAMES = {AIR: "air", FLAME: "flame", WALL: "wall"}
NO_FACE = -1

# name -> (dtype, trailing shape); the order is the checkpoint's order too, and `_compact`'s
FIELDS = {
    "position": (np.float64, (3,)),
    "velocity": (np.float64, (3,)),
    "temperature": (np.float64, ()),
    "mass": (np.float64, ()),
    "radius": (np.float64, ()),
    "kind": (np.uint8, ()),
    "id": (np.int64, ()),
    "pending": (np.bool_, ()),
    "inflow_face": (np.int8, ()),  # face a pending inflow particle enters through
    "heat_rate": (np.float64, ()),  # K/s of an igniting flame still heating up (0: none)
    "heat_target": (np.float64, ()),  # the temperature it heats up to
}


# Fields by dtype and shape, in FIELDS order: `permute` gathers the k-th field of every group
# in its k-th parallel loop, into the array that the (k-1)-th left free (the first into the
# group's one scratch buffer), so that it needs no copy back and no second set of fields.
GROUPS: dict[tuple, list[str]] = {}
for _name, (_dtype, _shape) in FIELDS.items():
    GROUPS.setdefault((np.dtype(_dtype).str, _shape), []).append(_name)


@njit(parallel=True, cache=True)
def _permute(order, position, velocity, temperature, mass, radius, kind, id_, pending,
             inflow_face, heat_rate, heat_target, s_vec, s_scalar, s_kind, s_id, s_pending,
             s_face):
    """Row `i` of each field's new array is row `order[i]` of its old one (`GROUPS`): position
    -> s_vec, velocity -> position's; temperature -> s_scalar, mass -> temperature's, radius ->
    mass's, heat_rate -> radius's, heat_target -> heat_rate's; the byte and integer fields
    each into their own scratch. Five parallel loops instead of two per field."""
    n = len(order)
    for i in prange(n):
        k = order[i]
        for a in range(3):
            s_vec[i, a] = position[k, a]
        s_scalar[i] = temperature[k]
        s_kind[i] = kind[k]
        s_id[i] = id_[k]
        s_pending[i] = pending[k]
        s_face[i] = inflow_face[k]
    for i in prange(n):
        k = order[i]
        for a in range(3):
            position[i, a] = velocity[k, a]
        temperature[i] = mass[k]
    for i in prange(n):
        mass[i] = radius[order[i]]
    for i in prange(n):
        radius[i] = heat_rate[order[i]]
    for i in prange(n):
        heat_rate[i] = heat_target[order[i]]


@njit(cache=True)
def _compact(position, velocity, temperature, mass, radius, kind, id_, pending, inflow_face,
             heat_rate, heat_target, keep, first):
    """Row `first + i` becomes row `first + keep[i]` of every field (`keep` ascending), in
    place: one serial pass, rows are read before they are overwritten. Measured 4x faster than
    a parallel gather per field, which reads and writes every array twice."""
    for i in range(len(keep)):
        src = first + keep[i]
        dst = first + i
        if src == dst:
            continue
        for a in range(3):
            position[dst, a] = position[src, a]
            velocity[dst, a] = velocity[src, a]
        temperature[dst] = temperature[src]
        mass[dst] = mass[src]
        radius[dst] = radius[src]
        kind[dst] = kind[src]
        id_[dst] = id_[src]
        pending[dst] = pending[src]
        inflow_face[dst] = inflow_face[src]
        heat_rate[dst] = heat_rate[src]
        heat_target[dst] = heat_target[src]


@njit(cache=True)
def _census(kind, pending, velocity, mass, n):
    air = flame = wall = n_pending = 0
    v2_max = 0.0
    energy = 0.0
    for i in range(n):
        k = kind[i]
        if k == WALL:
            wall += 1
            continue
        if pending[i]:
            n_pending += 1
        elif k == AIR:
            air += 1
        else:
            flame += 1
        v2 = velocity[i, 0] ** 2 + velocity[i, 1] ** 2 + velocity[i, 2] ** 2
        v2_max = max(v2_max, v2)
        energy += 0.5 * mass[i] * v2
    return air, flame, wall, n_pending, v2_max**0.5, energy


class CapacityError(RuntimeError):
    """More particles than the configured hard limit."""


class Particles:
    """Struct-of-arrays particle storage. Field views (`p.position`, ...) cover live rows only."""

    def __init__(self, capacity: int = 1024, max_capacity: int = 200_000_000, growth: float = 1.5):
        self.max_capacity = int(max_capacity)
        self.growth = float(growth)
        self.n = 0
        self.next_id = 0
        self._data = {
            name: np.zeros((int(capacity), *shape), dtype)
            for name, (dtype, shape) in FIELDS.items()
        }
        self._data["inflow_face"][:] = NO_FACE
        self._buffers: dict = {}

    # -- access -------------------------------------------------------------------------
    @property
    def capacity(self) -> int:
        return len(self._data["id"])

    def __len__(self) -> int:
        return self.n

    def __getattr__(self, name):
        data = self.__dict__.get("_data")
        if data is not None and name in data:
            return data[name][: self.n]
        raise AttributeError(name)

    def arrays(self) -> dict[str, np.ndarray]:
        """Live views of every field."""
        return {name: a[: self.n] for name, a in self._data.items()}

    def census(self) -> tuple[dict[str, int], float, float]:
        """Counts (`n_air` excludes pending inflow, which is always air), largest fluid
        speed and fluid kinetic energy, in one pass."""
        air, flame, wall, pending, v_max, energy = _census(self.kind, self.pending,
                                                           self.velocity, self.mass, self.n)
        return {"n_air": air, "n_flame": flame, "n_wall": wall, "n_pending": pending}, v_max, energy

    def count(self, kind: int, pending: bool | None = None) -> int:
        sel = self.kind == kind
        if pending is not None:
            sel &= self.pending == pending
        return int(np.count_nonzero(sel))

    # -- changes --------------------------------------------------------------------------
    def reserve(self, capacity: int) -> None:
        """Make room for at least `capacity` particles (raises `CapacityError` past the limit)."""
        if capacity <= self.capacity:
            return
        if capacity > self.max_capacity:
            raise CapacityError(
                f"{capacity:,} particles requested but the limit is {self.max_capacity:,}; "
                "raise Particles.max_capacity or make the scene smaller"
            )
        new = min(self.max_capacity, max(capacity, int(self.capacity * self.growth) + 1))
        for name, a in self._data.items():
            grown = np.zeros((new, *a.shape[1:]), a.dtype)
            grown[: self.n] = a[: self.n]
            if name == "inflow_face":
                grown[self.n:] = NO_FACE
            self._data[name] = grown

    def add(self, position, velocity=0.0, temperature=288.0, mass=0.025, radius=0.0,
            kind=AIR, pending=False, inflow_face=NO_FACE) -> slice:
        """Append particles (scalars broadcast); returns the slice of the new rows."""
        position = np.asarray(position, dtype=np.float64).reshape(-1, 3)
        m = len(position)
        self.reserve(self.n + m)
        rows = slice(self.n, self.n + m)
        values = dict(position=position, velocity=velocity, temperature=temperature, mass=mass,
                      radius=radius, kind=kind, pending=pending, inflow_face=inflow_face,
                      heat_rate=0.0, heat_target=0.0)
        for name, v in values.items():
            self._data[name][rows] = v
        self._data["id"][rows] = np.arange(self.next_id, self.next_id + m)
        self.next_id += m
        self.n += m
        return rows

    def remove(self, doomed: np.ndarray) -> int:
        """Delete the live rows where `doomed` is True, keeping the others' order."""
        doomed = np.asarray(doomed, dtype=bool)
        k = int(np.count_nonzero(doomed))
        if k == 0:
            return 0
        # rows before the first deleted one stay; the rest is compacted in one pass
        first = int(np.argmax(doomed))
        keep = np.flatnonzero(~doomed[first:])
        _compact(*(self._data[name] for name in FIELDS), keep, first)
        self.n = first + len(keep)
        self._data["inflow_face"][self.n: self.n + k] = NO_FACE
        return k

    def permute(self, order: np.ndarray) -> None:
        """Reorder live rows: row i becomes old row `order[i]` (cell sorting). The fields'
        arrays rotate through one scratch buffer per dtype and shape (`_permute`): rows past
        `n` hold stale values afterwards (`add` writes every field of the rows it appends)."""
        d = self._data
        scratch = {key: self._scratch(key) for key in GROUPS}
        _permute(order, *(d[name] for name in FIELDS), *scratch.values())
        for key, names in GROUPS.items():
            free = scratch[key]
            for name in names:
                d[name], free = free, d[name]
            self._buffers[key] = free

    def _scratch(self, key: tuple) -> np.ndarray:
        """The reusable buffer of dtype and trailing shape `key`, as long as the fields."""
        buf = self._buffers.get(key)
        if buf is None or len(buf) != self.capacity:
            buf = self._buffers[key] = np.empty((self.capacity, *key[1]), np.dtype(key[0]))
        return buf

    # -- checkpoints ----------------------------------------------------------------------
    def state(self) -> dict[str, np.ndarray]:
        """Full-precision copy of the live state, for checkpoints."""
        out = {name: a[: self.n].copy() for name, a in self._data.items()}
        out["next_id"] = np.int64(self.next_id)
        return out

    @classmethod
    def from_state(cls, state: dict, max_capacity: int = 200_000_000) -> Particles:
        n = len(state["id"])
        p = cls(capacity=max(1024, int(n * 1.25)), max_capacity=max_capacity)
        for name in FIELDS:
            if name in state:  # checkpoints older than a field hold none of it: zeros
                p._data[name][:n] = state[name]
        p.n = n
        p.next_id = int(state["next_id"])
        return p
