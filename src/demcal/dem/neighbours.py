"""Linked-cell neighbour search: half list in CSR form and contact history across rebuilds.

The list holds every pair i < j with |x_i - x_j| < r_i + r_j + reach, where reach = adhesion
range + Verlet skin. It stays valid while no particle moves more than skin / 2 from its position
at the build, so it is rebuilt only then. Rows are sorted by j.

The engine sorts the particles in cell order at every build (`cell_sort`, then a permutation of
the state), so that `ordered_half_list` finds each pair once with a half stencil in one pass: the
13 forward cells of a cell (plus the rest of its own) are five runs of consecutive particle
indices, all greater than i, visited in increasing order (rows come out sorted). `carry_history`
moves the springs of the old list to the new one in O(M): each live old pair is looked up in
its short, sorted new row. `half_list` / `half_list_parallel` build the same list for particles
in any order (two passes over the 27 cells; for tests and tools).
"""

from __future__ import annotations

import math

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


@njit(cache=True, inline="always")
def _run(x0, x1, x2, ri, xs, ys, zs, r, reach, a, b, nbr, k):
    """Append the j in a..b-1 within r_i + r_j + reach of (x0, x1, x2) to nbr[k:] (branch-free:
    every candidate is written, k advances only for the near ones). Returns the new k."""
    for j in range(a, b):
        dx = x0 - xs[j]
        dy = x1 - ys[j]
        dz = x2 - zs[j]
        cut = ri + r[j] + reach
        nbr[k] = j
        k += np.int64(dx * dx + dy * dy + dz * dz < cut * cut)
    return k


@njit(cache=True, inline="always")
def _gap(value, low, high):
    """Distance from value to the interval [low, high] (0 inside)."""
    return max(low - value, value - high, 0.0)


@njit(cache=True, error_model="numpy")
def ordered_half_list(x, r, reach, lo, cs, dims, start, capacity):
    """CSR half list (offsets[N + 1], neighbours[M]) of pairs i < j within r_i + r_j + reach for
    particles in cell order (grid of make_grid: origin lo, cell size cs; cell c holds particles
    start[c]..start[c + 1] - 1; see cell_sort).

    One pass, half stencil: with S = ceil((2 max(r) + reach) / cs) cells of reach per direction,
    the forward neighbours of particle i in cell (cx, cy, cz) lie in the rest of its own row of
    cells (cx..cx+S, cy, cz), in the rows (cy+1..cy+S, cz) and in the rows (cy-S..cy+S, cz+1..
    cz+S): each row is a run of consecutive indices, and the runs come in increasing order, so
    rows of the list come out sorted by j. Rows of cells farther than r_i + max(r) + reach from
    particle i are skipped and the runs trimmed to the cells within that distance in x.
    `capacity` is a first guess of M; the output grows as needed.
    """
    n = x.shape[0]
    nx, ny, nz = dims[0], dims[1], dims[2]
    offsets = np.empty(n + 1, dtype=np.int64)
    nbr = np.empty(max(capacity, 16), dtype=np.int64)
    xs = np.ascontiguousarray(x[:, 0])  # contiguous coordinates for the candidate loops
    ys = np.ascontiguousarray(x[:, 1])
    zs = np.ascontiguousarray(x[:, 2])
    r_max = r.max() if n else 0.0
    span = max(1, int(math.ceil((2.0 * r_max + reach) / cs)))
    rows = np.empty((2 * span + 1) * (span + 1), dtype=np.int64)  # row bases of a particle
    k = 0
    for cz in range(nz):
        for cy in range(ny):
            for cx in range(nx):
                c = (cz * ny + cy) * nx + cx
                if start[c] == start[c + 1]:
                    continue
                for i in range(start[c], start[c + 1]):
                    offsets[i] = k
                    px, py, pz, ri = xs[i], ys[i], zs[i], r[i]
                    cut = ri + r_max + reach  # largest cutoff of a pair with i
                    cut2 = cut * cut
                    xa = max(int((px - cut - lo[0]) / cs), cx - span, 0)
                    xb = min(int((px + cut - lo[0]) / cs), cx + span, nx - 1)
                    # the rows within reach, in increasing order of their cells
                    count = 0
                    for zz in range(cz, min(cz + span + 1, nz)):
                        dz = _gap(pz, lo[2] + zz * cs, lo[2] + (zz + 1) * cs)
                        y_first = cy + 1 if zz == cz else max(cy - span, 0)
                        for yy in range(y_first, min(cy + span + 1, ny)):
                            dy = _gap(py, lo[1] + yy * cs, lo[1] + (yy + 1) * cs)
                            if dy * dy + dz * dz < cut2:
                                rows[count] = (zz * ny + yy) * nx
                                count += 1
                    own = (cz * ny + cy) * nx
                    need = k + start[own + max(xb, cx) + 1] - i
                    for q in range(count):
                        need += start[rows[q] + xb + 1] - start[rows[q] + xa]
                    if need > nbr.shape[0]:
                        grown = np.empty(max(2 * nbr.shape[0], need), dtype=np.int64)
                        grown[:k] = nbr[:k]
                        nbr = grown
                    end = start[own + max(xb, cx) + 1]
                    k = _run(px, py, pz, ri, xs, ys, zs, r, reach, i + 1, end, nbr, k)
                    for q in range(count):
                        a, b = start[rows[q] + xa], start[rows[q] + xb + 1]
                        k = _run(px, py, pz, ri, xs, ys, zs, r, reach, a, b, nbr, k)
    offsets[n] = k
    return offsets, nbr[:k].copy()


@njit(cache=True)
def carry_history(old_offsets, old_nbr, old_xt, old_xr, old_live, remap, new_offsets, new_nbr):
    """Springs (and live flags) of the new list from the old one; remap[old index] = new index
    or -1 (deleted). Each live old pair is found by a linear scan of its new row (rows are short
    and sorted by j), so the cost is O(M).

    A pair whose order flips (new i > new j) gets xi_t negated: v_t is antisymmetric in (i, j)
    while v_r = -l n x (w_i - w_j) is symmetric, so xi_r keeps its sign.
    """
    m_new = new_nbr.shape[0]
    new_xt = np.zeros((m_new, 3))
    new_xr = np.zeros((m_new, 3))
    new_live = np.zeros(m_new, dtype=np.uint8)
    for i in range(old_offsets.shape[0] - 1):
        a = remap[i]
        if a < 0:
            continue
        for s in range(old_offsets[i], old_offsets[i + 1]):
            if old_live[s] == 0:
                continue
            b = remap[old_nbr[s]]
            if b < 0:
                continue
            if (
                old_xt[s, 0] == 0.0
                and old_xt[s, 1] == 0.0
                and old_xt[s, 2] == 0.0
                and old_xr[s, 0] == 0.0
                and old_xr[s, 1] == 0.0
                and old_xr[s, 2] == 0.0
            ):
                continue
            row, col, sign = (a, b, 1.0) if a < b else (b, a, -1.0)
            for t in range(new_offsets[row], new_offsets[row + 1]):
                if new_nbr[t] >= col:
                    if new_nbr[t] == col:
                        for c in range(3):
                            new_xt[t, c] = sign * old_xt[s, c]
                            new_xr[t, c] = old_xr[s, c]
                        new_live[t] = 1
                    break
    return new_xt, new_xr, new_live


def balanced_chunks(offsets: np.ndarray, n_chunks: int) -> np.ndarray:
    """Row boundaries (n_chunks + 1) splitting the list into chunks of about equal entries."""
    n = offsets.shape[0] - 1
    targets = np.linspace(0, offsets[-1], n_chunks + 1)
    bounds = np.searchsorted(offsets, targets, side="left").astype(np.int64)
    bounds[0], bounds[-1] = 0, n
    return np.minimum(np.maximum.accumulate(bounds), n)
