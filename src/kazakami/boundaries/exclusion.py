"""Greedy placement with a minimum separation, shared by the inflow rules (§5.3).

Candidates are tried in order; one is accepted when no obstacle and no earlier accepted
candidate lies closer than its exclusion radius. Obstacles are binned in a uniform grid.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..neighbors import counting_sort


@njit(cache=True)
def greedy_accept(cand, excl, cand_source, obstacles, obstacle_row, limit):
    """Accept candidates (m,3) in order, at most `limit`.

    `excl[c]` is candidate c's exclusion radius; `cand_source[c]` an obstacle row to ignore
    (the particle the candidate was traced from, or -1). Returns a bool mask over candidates.
    """
    m = len(cand)
    accepted = np.zeros(m, np.bool_)
    if m == 0 or limit <= 0:
        return accepted
    h = max(excl.max(), 1e-9)
    lo = np.empty(3)
    dims = np.empty(3, np.int64)
    for a in range(3):
        mn = cand[:, a].min()
        lo[a] = mn - 2 * h
        dims[a] = int(math.ceil((cand[:, a].max() - mn + 4 * h) / h)) + 1
    k = len(obstacles)
    keys = np.empty(k, np.int64)
    n_cells = dims[0] * dims[1] * dims[2]
    for o in range(k):
        inside = True
        cc = np.empty(3, np.int64)
        for a in range(3):
            c = int(math.floor((obstacles[o, a] - lo[a]) / h))
            if c < 0 or c >= dims[a]:
                inside = False
            cc[a] = c
        keys[o] = (cc[0] * dims[1] + cc[1]) * dims[2] + cc[2] if inside else n_cells
    order, start = counting_sort(keys, n_cells + 1)
    taken = np.empty((m, 3))
    n_taken = 0
    for c in range(m):
        if n_taken >= limit:
            break
        r2 = excl[c] * excl[c]
        ok = True
        cx = int(math.floor((cand[c, 0] - lo[0]) / h))
        cy = int(math.floor((cand[c, 1] - lo[1]) / h))
        cz = int(math.floor((cand[c, 2] - lo[2]) / h))
        for ax in range(max(cx - 1, 0), min(cx + 1, dims[0] - 1) + 1):
            for ay in range(max(cy - 1, 0), min(cy + 1, dims[1] - 1) + 1):
                for az in range(max(cz - 1, 0), min(cz + 1, dims[2] - 1) + 1):
                    cell = (ax * dims[1] + ay) * dims[2] + az
                    for s in range(start[cell], start[cell + 1]):
                        o = order[s]
                        if obstacle_row[o] == cand_source[c]:
                            continue
                        d2 = 0.0
                        for a in range(3):
                            d2 += (obstacles[o, a] - cand[c, a]) ** 2
                        if d2 < r2:
                            ok = False
                            break
                    if not ok:
                        break
                if not ok:
                    break
            if not ok:
                break
        if ok:
            for t in range(n_taken):
                d2 = 0.0
                for a in range(3):
                    d2 += (taken[t, a] - cand[c, a]) ** 2
                if d2 < r2:
                    ok = False
                    break
        if ok:
            accepted[c] = True
            for a in range(3):
                taken[n_taken, a] = cand[c, a]
            n_taken += 1
    return accepted


def accept(cand, excl, cand_source, obstacles, obstacle_row, limit) -> np.ndarray:
    """Typed wrapper of `greedy_accept` (empty inputs allowed)."""
    return greedy_accept(
        np.ascontiguousarray(cand, np.float64).reshape(-1, 3),
        np.ascontiguousarray(excl, np.float64),
        np.ascontiguousarray(cand_source, np.int64),
        np.ascontiguousarray(obstacles, np.float64).reshape(-1, 3),
        np.ascontiguousarray(obstacle_row, np.int64),
        int(limit),
    )


@njit(cache=True)
def clearest_try(groups, sep, obstacles):
    """For each group of tries (w, t, 3), in order, the first try at least `sep` from every
    obstacle and every earlier choice; when none is, the try whose nearest one is farthest (it
    is taken anyway, with the most room it can have). Obstacles and choices are kept in one
    grid of cells of side >= `sep` (linked lists), so the cost is linear in w t plus the
    obstacles. Returns the choices (w, 3)."""
    w, t = groups.shape[0], groups.shape[1]
    k = len(obstacles)
    chosen = np.empty((w, 3))
    if w == 0:
        return chosen
    lo = np.empty(3)
    hi = np.empty(3)
    for a in range(3):
        lo[a] = groups[:, :, a].min()
        hi[a] = groups[:, :, a].max()
        if k > 0:
            lo[a] = min(lo[a], obstacles[:, a].min())
            hi[a] = max(hi[a], obstacles[:, a].max())
    h = max(sep, 1e-9)
    while True:  # cells of side >= sep; grow them if the grid would be huge
        dims = np.empty(3, np.int64)
        for a in range(3):
            dims[a] = int((hi[a] - lo[a]) / h) + 1
        if dims[0] * dims[1] * dims[2] <= 4_000_000:
            break
        h *= 1.5
    head = np.full(dims[0] * dims[1] * dims[2], -1, np.int64)
    pts = np.empty((k + w, 3))
    nxt = np.empty(k + w, np.int64)
    n = 0
    for o in range(k):
        pts[n] = obstacles[o]
        cell = _cell(pts[n], lo, h, dims)
        nxt[n] = head[cell]
        head[cell] = n
        n += 1
    r2 = sep * sep
    for g in range(w):
        pick = 0
        best = -1.0  # the squared distance from the best try so far to its nearest point
        for c in range(t):
            x = groups[g, c]
            cell = _cell(x, lo, h, dims)
            cz = cell % dims[2]
            cy = (cell // dims[2]) % dims[1]
            cx = cell // (dims[1] * dims[2])
            nearest = r2
            for ax in range(max(cx - 1, 0), min(cx + 1, dims[0] - 1) + 1):
                for ay in range(max(cy - 1, 0), min(cy + 1, dims[1] - 1) + 1):
                    for az in range(max(cz - 1, 0), min(cz + 1, dims[2] - 1) + 1):
                        q = head[(ax * dims[1] + ay) * dims[2] + az]
                        while q >= 0:
                            d2 = ((pts[q, 0] - x[0]) ** 2 + (pts[q, 1] - x[1]) ** 2
                                  + (pts[q, 2] - x[2]) ** 2)
                            nearest = min(nearest, d2)
                            q = nxt[q]
            if nearest > best:
                pick, best = c, nearest
            if nearest >= r2:
                break
        chosen[g] = groups[g, pick]
        pts[n] = chosen[g]
        cell = _cell(pts[n], lo, h, dims)
        nxt[n] = head[cell]
        head[cell] = n
        n += 1
    return chosen


@njit(cache=True)
def _cell(x, lo, h, dims):
    cx = min(int((x[0] - lo[0]) / h), dims[0] - 1)
    cy = min(int((x[1] - lo[1]) / h), dims[1] - 1)
    cz = min(int((x[2] - lo[2]) / h), dims[2] - 1)
    return (cx * dims[1] + cy) * dims[2] + cz
