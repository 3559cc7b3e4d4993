"""The pair pass over neighbour-list rows, for either contact law: the list entries within reach
are compacted branch-free into blocks of BLOCK lanes, each block goes to the law's lane kernel
(`pairs.law_lanes` for linear, `hertz.hertz_lanes` for hertz) and is scattered in list order
(`pairs._scatter`; deterministic). Conventions: `demcal.dem.pairs`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from demcal.dem.hertz import hertz_lanes
from demcal.dem.model import GAP, LINEAR
from demcal.dem.pairs import (
    _BLOCK,
    _DX,
    _DY,
    _DZ,
    _RI,
    _RJ,
    BLOCK,
    FASTMATH,
    ROWS,
    U1,
    U2,
    U3,
    _scatter,
    law_lanes,
)


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _lanes(law, buf, m, li, lj, ls, mass, v, w, vp, wp, xt, xr, cp, dt):
    if law == LINEAR:
        law_lanes(buf, m, li, lj, ls, v, w, vp, wp, xt, xr, cp, dt)
    else:
        hertz_lanes(buf, m, li, lj, ls, mass, v, w, vp, wp, xt, xr, cp, dt)


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def pair_rows(
    law, lo, hi, offsets, nbr, x, v, w, vp, wp, r, mass, xt, xr, live, cp, dt, f, tq, sf, st
):
    """Pair forces of list rows lo..hi with the law `law` (model.LINEAR or HERTZ; `mass`: the
    particle masses, used by hertz) added to f, tq; returns (largest overlap ratio, highest
    particle index spilled). Forces on particles j >= hi go to the spill buffers sf, st
    (threads: each chunk owns the particles of its rows; serial: hi = N, nothing spills).
    State arrays, springs and buffers are flat (see `demcal.dem.pairs`).

    Reach: linear r_i + r_j + the adhesive gap, hertz r_i + r_j. live[s] != 0 marks list
    entries whose springs may be non-zero; a pair found out of reach gets its springs cleared
    once.
    """
    buf = np.empty(ROWS * BLOCK)
    li = np.empty(BLOCK, dtype=np.uint64)
    lj = np.empty(BLOCK, dtype=np.uint64)
    ls = np.empty(BLOCK, dtype=np.uint64)
    gap = cp[GAP] if law == LINEAR else 0.0  # hertz: contact only when overlapping
    uhi = np.uint64(hi)
    worst = 0.0
    spill = -1
    m = np.uint64(0)
    for t in range(lo, hi):
        i = np.uint64(t)
        x0, x1, x2, ri = x[U3 * i], x[U3 * i + U1], x[U3 * i + U2], r[i]
        for q in range(offsets[i], offsets[i + U1]):
            s = np.uint64(q)
            j = np.uint64(nbr[s])
            b = U3 * j
            dx = x0 - x[b]
            dy = x1 - x[b + U1]
            dz = x2 - x[b + U2]
            rj = r[j]
            reach = ri + rj + gap
            d2 = dx * dx + dy * dy + dz * dz
            near = np.uint8((d2 < reach * reach) & (d2 > 0.0))
            # Branch-free compaction: always write the lane, advance only if within reach.
            buf[_DX + m] = dx
            buf[_DY + m] = dy
            buf[_DZ + m] = dz
            buf[_RI + m] = ri
            buf[_RJ + m] = rj
            li[m] = i
            lj[m] = j
            ls[m] = s
            if live[s] > near:  # out of reach now: clear the springs once
                xt[U3 * s] = xt[U3 * s + U1] = xt[U3 * s + U2] = 0.0
                xr[U3 * s] = xr[U3 * s + U1] = xr[U3 * s + U2] = 0.0
            live[s] = near
            m += np.uint64(near)
            if m == _BLOCK:
                _lanes(law, buf, BLOCK, li, lj, ls, mass, v, w, vp, wp, xt, xr, cp, dt)
                worst, spill = _scatter(
                    buf, BLOCK, li, lj, ls, uhi, xt, xr, f, tq, sf, st, worst, spill
                )
                m = np.uint64(0)
    if m > np.uint64(0):
        _lanes(law, buf, np.int64(m), li, lj, ls, mass, v, w, vp, wp, xt, xr, cp, dt)
        worst, spill = _scatter(
            buf, np.int64(m), li, lj, ls, uhi, xt, xr, f, tq, sf, st, worst, spill
        )
    return worst, spill
