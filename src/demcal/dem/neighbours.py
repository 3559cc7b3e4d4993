"""Linked-cell neighbour search: half list in CSR form and contact history across rebuilds.

The list holds every pair i < j with |x_i - x_j| < r_i + r_j + reach, where reach = adhesion
range + Verlet skin. It stays valid while no particle moves more than skin / 2 from its position
at the build, so it is rebuilt only then. Rows are sorted by j, so an old and a new list (both
sorted by (i, j) after mapping old indices to new ones) are merged to carry xi_t and xi_r over.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True)
def make_grid(x, cell_size, max_cells):
    """Grid over the bounding box of x: (origin[3], cell size, dims[3]).

    The cell size grows beyond `cell_size` only if the grid would exceed `max_cells` cells.
    """
    lo = np.empty(3)
    hi = np.empty(3)
    for a in range(3):
        lo[a] = x[:, a].min() if x.shape[0] else 0.0
        hi[a] = x[:, a].max() if x.shape[0] else 0.0
    cs = cell_size
    dims = np.empty(3, dtype=np.int64)
    while True:
        for a in range(3):
            dims[a] = int((hi[a] - lo[a]) / cs) + 1
        if dims[0] * dims[1] * dims[2] <= max_cells:
            return lo, cs, dims
        cs *= 1.25


@njit(cache=True)
def cell_sort(x, lo, cs, dims):
    """Counting sort of particles by cell: (cell of each particle, cell start offsets, order)."""
    n = x.shape[0]
    n_cells = dims[0] * dims[1] * dims[2]
    cell = np.empty(n, dtype=np.int64)
    start = np.zeros(n_cells + 1, dtype=np.int64)
    for i in range(n):
        cx = min(int((x[i, 0] - lo[0]) / cs), dims[0] - 1)
        cy = min(int((x[i, 1] - lo[1]) / cs), dims[1] - 1)
        cz = min(int((x[i, 2] - lo[2]) / cs), dims[2] - 1)
        c = (cz * dims[1] + cy) * dims[0] + cx
        cell[i] = c
        start[c + 1] += 1
    for c in range(n_cells):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        order[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return cell, start, order


@njit(cache=True, inline="always")
def _scan(i, x, r, reach, cell, start, order, dims, out, offset):
    """Count (out is None-like: offset < 0) or store the neighbours j > i of particle i."""
    c = cell[i]
    cx = c % dims[0]
    cy = (c // dims[0]) % dims[1]
    cz = c // (dims[0] * dims[1])
    count = 0
    for zz in range(max(cz - 1, 0), min(cz + 2, dims[2])):
        for yy in range(max(cy - 1, 0), min(cy + 2, dims[1])):
            base = (zz * dims[1] + yy) * dims[0]
            for xx in range(max(cx - 1, 0), min(cx + 2, dims[0])):
                cc = base + xx
                for k in range(start[cc], start[cc + 1]):
                    j = order[k]
                    if j <= i:
                        continue
                    dx = x[i, 0] - x[j, 0]
                    dy = x[i, 1] - x[j, 1]
                    dz = x[i, 2] - x[j, 2]
                    cut = r[i] + r[j] + reach
                    if dx * dx + dy * dy + dz * dz < cut * cut:
                        if offset >= 0:
                            out[offset + count] = j
                        count += 1
    return count


@njit(cache=True, inline="always")
def _sort_row(a, lo, hi):
    for s in range(lo + 1, hi):
        key = a[s]
        t = s - 1
        while t >= lo and a[t] > key:
            a[t + 1] = a[t]
            t -= 1
        a[t + 1] = key


@njit(cache=True)
def half_list(x, r, reach, cell, start, order, dims):
    """CSR half list (offsets[N + 1], neighbours[M]) of pairs i < j within r_i + r_j + reach."""
    n = x.shape[0]
    counts = np.zeros(n + 1, dtype=np.int64)
    dummy = np.empty(0, dtype=np.int64)
    for i in range(n):
        counts[i + 1] = _scan(i, x, r, reach, cell, start, order, dims, dummy, -1)
    offsets = np.cumsum(counts)
    nbr = np.empty(offsets[n], dtype=np.int64)
    for i in range(n):
        _scan(i, x, r, reach, cell, start, order, dims, nbr, offsets[i])
        _sort_row(nbr, offsets[i], offsets[i + 1])
    return offsets, nbr


@njit(cache=True, parallel=True)
def half_list_parallel(x, r, reach, cell, start, order, dims):
    """half_list with rows built in parallel (identical output)."""
    n = x.shape[0]
    counts = np.zeros(n + 1, dtype=np.int64)
    dummy = np.empty(0, dtype=np.int64)
    for i in prange(n):
        counts[i + 1] = _scan(i, x, r, reach, cell, start, order, dims, dummy, -1)
    offsets = np.cumsum(counts)
    nbr = np.empty(offsets[n], dtype=np.int64)
    for i in prange(n):
        _scan(i, x, r, reach, cell, start, order, dims, nbr, offsets[i])
        _sort_row(nbr, offsets[i], offsets[i + 1])
    return offsets, nbr


@njit(cache=True)
def transfer_history(old_offsets, old_nbr, old_xt, old_xr, remap, new_offsets, new_nbr):
    """Springs of the new list from the old one; remap[old index] = new index or -1 (deleted).

    A pair whose order flips (new i > new j) gets xi_t negated: v_t is antisymmetric in (i, j)
    while v_r = -l n x (w_i - w_j) is symmetric, so xi_r keeps its sign.
    """
    n_new = new_offsets.shape[0] - 1
    m_old = old_nbr.shape[0]
    keys = np.empty(m_old, dtype=np.int64)
    src = np.empty(m_old, dtype=np.int64)
    sign = np.empty(m_old)
    count = 0
    for i in range(old_offsets.shape[0] - 1):
        a = remap[i]
        if a < 0:
            continue
        for s in range(old_offsets[i], old_offsets[i + 1]):
            b = remap[old_nbr[s]]
            if b < 0:
                continue
            live = False
            for c in range(3):
                if old_xt[s, c] != 0.0 or old_xr[s, c] != 0.0:
                    live = True
            if not live:
                continue
            keys[count] = a * n_new + b if a < b else b * n_new + a
            sign[count] = 1.0 if a < b else -1.0
            src[count] = s
            count += 1
    keys = keys[:count]
    rank = np.argsort(keys)
    new_xt = np.zeros((new_nbr.shape[0], 3))
    new_xr = np.zeros((new_nbr.shape[0], 3))
    p = 0
    for i in range(n_new):
        if p >= count:
            break
        for s in range(new_offsets[i], new_offsets[i + 1]):
            key = i * n_new + new_nbr[s]
            while p < count and keys[rank[p]] < key:
                p += 1
            if p < count and keys[rank[p]] == key:
                q = src[rank[p]]
                for c in range(3):
                    new_xt[s, c] = sign[rank[p]] * old_xt[q, c]
                    new_xr[s, c] = old_xr[q, c]
    return new_xt, new_xr


def balanced_chunks(offsets: np.ndarray, n_chunks: int) -> np.ndarray:
    """Row boundaries (n_chunks + 1) splitting the list into chunks of about equal entries."""
    n = offsets.shape[0] - 1
    targets = np.linspace(0, offsets[-1], n_chunks + 1)
    bounds = np.searchsorted(offsets, targets, side="left").astype(np.int64)
    bounds[0], bounds[-1] = 0, n
    return np.minimum(np.maximum.accumulate(bounds), n)
