"""The pair forces in blocks: compact the touching list entries, gather them into a
structure-of-arrays block, evaluate the contact law branch-free over the block (LLVM emits SIMD
for that loop), scatter forces and torques back in list order (deterministic).

The law is the one of `demcal.dem.contact` (physics.md):

    F = (k delta - gamma v_n) n + F_t + F_a n  on i, -F on j;
    F_t: spring xi_t (rotated into the tangent plane keeping its length, += v_t dt),
         -k_t xi_t - gamma_t v_t capped at mu_s |F_n|, slip: xi_t = -(F_t + gamma_t v_t)/k_t;
    F_r: the same with xi_r, v_r = -l n x (w_i - w_j), cap mu_r |F_n|, couple T_i = l n x F_r;
    F_a = -F_max (delta >= 0), -(F_max + k_c delta) in the adhesive gap, no springs there.

Springs advance with the half-step velocities v, w; dashpots use the predicted p, q.

Block layout: one flat float64 scratch array, row `ROW` of lane p at `ROW * BLOCK + p`. The rows
and BLOCK are module constants, so every address is a constant offset from one base pointer:
LLVM proves the rows independent without run-time alias checks and vectorises the law loop.
Kernels use `error_model="numpy"` (no ZeroDivisionError branch per division, which would stop the
vectoriser) and only the fast-math flags that keep results within round-off (FASTMATH).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numba.core.compiler import Compiler

from demcal.dem.model import F_MAX, GAMMA, GAMMA_R, GAMMA_T, GAP, K_C, K_R, K_T, MU_R, MU_S, K

#: Fast-math flags of the vectorised kernels: fused multiply-add (`contract`), reciprocal
#: multiplication (`arcp`) and ignoring the sign of zero (`nsz`). Not `nnan`/`ninf` (they would
#: let LLVM assume away the blow-ups the engine must detect) nor `reassoc` (summation order).
FASTMATH = {"nsz"}

#: Lanes per block: the block's ~45 rows x 64 lanes x 8 bytes stay in the L1 cache.
BLOCK = 64

# Input rows (written by the compaction): x_i - x_j, radii.
DX, DY, DZ, RI, RJ = 0, 1, 2, 3, 4
# Output rows: force on i, torque on i, torque on j, new springs, overlap / smaller radius.
FX, FY, FZ, TIX, TIY, TIZ, TJX, TJY, TJZ = 5, 6, 7, 8, 9, 10, 11, 12, 13
HTX, HTY, HTZ, HRX, HRY, HRZ, RATIO = 14, 15, 16, 17, 18, 19, 20
ROWS = 21


def scratch() -> np.ndarray:
    """A block buffer for law_block (kernels allocate their own; this is for tools)."""
    return np.zeros(ROWS * BLOCK)


class NoAliasCompiler(Compiler):
    """numba's pipeline with every array argument marked `noalias` (numba's `noalias` flag,
    which its parfor lowering sets for arrays it proved distinct). The law kernel reads the
    particle arrays through index lanes and writes only the block: without the promise LLVM
    cannot vectorise those gathers (their addresses are unknown until run time)."""

    def define_pipelines(self):
        self.state.flags.noalias = True
        return super().define_pipelines()


@njit(cache=True, error_model="numpy", fastmath=FASTMATH, pipeline_class=NoAliasCompiler)
def law_lanes(buf, m, li, lj, ls, v, w, vp, wp, xt, xr, cp, dt):
    """The contact law for lanes 0..m-1 of the block `buf` (m <= BLOCK), branch-free.

    Lane p is the pair (li[p], lj[p]) of list entry ls[p]; the block holds its x_i - x_j and
    radii; velocities and springs are read here. The arrays must not overlap `buf`.

    Every lane is a pair within reach (d > 0); lanes in the adhesive gap (delta <= 0) get the
    adhesive pull only, zero torques and zero springs.
    """
    k, gamma, k_t, gamma_t = cp[K], cp[GAMMA], cp[K_T], cp[GAMMA_T]
    k_r, gamma_r, mu_s, mu_r = cp[K_R], cp[GAMMA_R], cp[MU_S], cp[MU_R]
    f_max, k_c = cp[F_MAX], cp[K_C]
    use_s = mu_s > 0.0
    use_r = mu_r > 0.0
    inv_kt = 1.0 / k_t
    inv_kr = 1.0 / k_r
    for p in range(m):
        dx = buf[DX * BLOCK + p]
        dy = buf[DY * BLOCK + p]
        dz = buf[DZ * BLOCK + p]
        ri = buf[RI * BLOCK + p]
        rj = buf[RJ * BLOCK + p]
        d2 = dx * dx + dy * dy + dz * dz
        d = math.sqrt(d2)
        inv_d = 1.0 / d
        nx, ny, nz = dx * inv_d, dy * inv_d, dz * inv_d
        rs = ri + rj
        delta = rs - d
        contact = delta > 0.0
        ai = ri - 0.5 * delta
        aj = rj - 0.5 * delta
        # w x n for the four angular velocities (half-step w, predicted q)
        i, j, s = li[p], lj[p], ls[p]
        wix, wiy, wiz = w[i, 0], w[i, 1], w[i, 2]
        wjx, wjy, wjz = w[j, 0], w[j, 1], w[j, 2]
        qix, qiy, qiz = wp[i, 0], wp[i, 1], wp[i, 2]
        qjx, qjy, qjz = wp[j, 0], wp[j, 1], wp[j, 2]
        cpix, cpiy, cpiz = qiy * nz - qiz * ny, qiz * nx - qix * nz, qix * ny - qiy * nx
        cpjx, cpjy, cpjz = qjy * nz - qjz * ny, qjz * nx - qjx * nz, qjx * ny - qjy * nx
        # contact point velocity of i relative to j (predicted): p_i - p_j - a_i q_i x n - ...
        pvx = vp[i, 0] - vp[j, 0] - ai * cpix - aj * cpjx
        pvy = vp[i, 1] - vp[j, 1] - ai * cpiy - aj * cpjy
        pvz = vp[i, 2] - vp[j, 2] - ai * cpiz - aj * cpjz
        pn = pvx * nx + pvy * ny + pvz * nz
        fn = k * delta - gamma * pn
        cap = abs(fn)

        cuix, cuiy, cuiz = wiy * nz - wiz * ny, wiz * nx - wix * nz, wix * ny - wiy * nx
        cujx, cujy, cujz = wjy * nz - wjz * ny, wjz * nx - wjx * nz, wjx * ny - wjy * nx

        # -- sliding spring ------------------------------------------------------------
        hx0, hy0, hz0 = xt[s, 0], xt[s, 1], xt[s, 2]
        hx, hy, hz = hx0, hy0, hz0
        uvx = v[i, 0] - v[j, 0] - ai * cuix - aj * cujx
        uvy = v[i, 1] - v[j, 1] - ai * cuiy - aj * cujy
        uvz = v[i, 2] - v[j, 2] - ai * cuiz - aj * cujz
        un = uvx * nx + uvy * ny + uvz * nz
        utx, uty, utz = uvx - un * nx, uvy - un * ny, uvz - un * nz
        ptx, pty, ptz = pvx - pn * nx, pvy - pn * ny, pvz - pn * nz
        len2 = hx * hx + hy * hy + hz * hz
        hn = hx * nx + hy * ny + hz * nz
        hx, hy, hz = hx - hn * nx, hy - hn * ny, hz - hn * nz
        p2 = hx * hx + hy * hy + hz * hz
        scale = math.sqrt(len2 / p2) if p2 > 0.0 else 0.0
        hx, hy, hz = hx * scale + dt * utx, hy * scale + dt * uty, hz * scale + dt * utz
        ftx = -k_t * hx - gamma_t * ptx
        fty = -k_t * hy - gamma_t * pty
        ftz = -k_t * hz - gamma_t * ptz
        f2 = ftx * ftx + fty * fty + ftz * ftz
        cap_t = mu_s * cap
        slip = f2 > cap_t * cap_t
        c = cap_t / math.sqrt(f2) if slip else 1.0
        ftx, fty, ftz = ftx * c, fty * c, ftz * c
        if slip:
            hx = -(ftx + gamma_t * ptx) * inv_kt
            hy = -(fty + gamma_t * pty) * inv_kt
            hz = -(ftz + gamma_t * ptz) * inv_kt
        on_t = contact and use_s
        if not use_s:
            ftx = fty = ftz = 0.0
        if not on_t:
            hx = hx0 if contact else 0.0
            hy = hy0 if contact else 0.0
            hz = hz0 if contact else 0.0

        # -- rolling spring: v_r = l (w_i x n - w_j x n), applied as the couple l n x F_r --
        lever = 2.0 * ri * rj / rs
        urx, ury, urz = lever * (cuix - cujx), lever * (cuiy - cujy), lever * (cuiz - cujz)
        prx, pry, prz = lever * (cpix - cpjx), lever * (cpiy - cpjy), lever * (cpiz - cpjz)
        gx0, gy0, gz0 = xr[s, 0], xr[s, 1], xr[s, 2]
        gx, gy, gz = gx0, gy0, gz0
        len2 = gx * gx + gy * gy + gz * gz
        gn = gx * nx + gy * ny + gz * nz
        gx, gy, gz = gx - gn * nx, gy - gn * ny, gz - gn * nz
        p2 = gx * gx + gy * gy + gz * gz
        scale = math.sqrt(len2 / p2) if p2 > 0.0 else 0.0
        gx, gy, gz = gx * scale + dt * urx, gy * scale + dt * ury, gz * scale + dt * urz
        frx = -k_r * gx - gamma_r * prx
        fry = -k_r * gy - gamma_r * pry
        frz = -k_r * gz - gamma_r * prz
        f2 = frx * frx + fry * fry + frz * frz
        cap_r = mu_r * cap
        slip = f2 > cap_r * cap_r
        c = cap_r / math.sqrt(f2) if slip else 1.0
        frx, fry, frz = frx * c, fry * c, frz * c
        if slip:
            gx = -(frx + gamma_r * prx) * inv_kr
            gy = -(fry + gamma_r * pry) * inv_kr
            gz = -(frz + gamma_r * prz) * inv_kr
        on_r = contact and use_r
        if not use_r:
            frx = fry = frz = 0.0
        if not on_r:
            gx = gx0 if contact else 0.0
            gy = gy0 if contact else 0.0
            gz = gz0 if contact else 0.0
        cx = lever * (ny * frz - nz * fry)
        cy = lever * (nz * frx - nx * frz)
        cz = lever * (nx * fry - ny * frx)

        # -- force on i and torques ----------------------------------------------------
        fa = fn - f_max if contact else -(f_max + k_c * delta)
        if not contact:
            ftx = fty = ftz = 0.0
        buf[FX * BLOCK + p] = fa * nx + ftx
        buf[FY * BLOCK + p] = fa * ny + fty
        buf[FZ * BLOCK + p] = fa * nz + ftz
        qx = ny * ftz - nz * fty
        qy = nz * ftx - nx * ftz
        qz = nx * fty - ny * ftx
        buf[TIX * BLOCK + p] = cx - ai * qx if contact else 0.0
        buf[TIY * BLOCK + p] = cy - ai * qy if contact else 0.0
        buf[TIZ * BLOCK + p] = cz - ai * qz if contact else 0.0
        buf[TJX * BLOCK + p] = -cx - aj * qx if contact else 0.0
        buf[TJY * BLOCK + p] = -cy - aj * qy if contact else 0.0
        buf[TJZ * BLOCK + p] = -cz - aj * qz if contact else 0.0
        buf[HTX * BLOCK + p] = hx
        buf[HTY * BLOCK + p] = hy
        buf[HTZ * BLOCK + p] = hz
        buf[HRX * BLOCK + p] = gx
        buf[HRY * BLOCK + p] = gy
        buf[HRZ * BLOCK + p] = gz
        buf[RATIO * BLOCK + p] = delta / min(ri, rj) if contact else 0.0


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _scatter(buf, m, li, lj, ls, hi, xt, xr, f, tq, sf, st, worst, spill):
    """Forces and torques of the block onto the particles in lane (= list) order, springs back
    to the list; forces on particles j >= hi go to the spill buffers. Returns (worst, spill)."""
    for p in range(m):
        i, j, s = li[p], lj[p], ls[p]
        fx, fy, fz = buf[FX * BLOCK + p], buf[FY * BLOCK + p], buf[FZ * BLOCK + p]
        f[i, 0] += fx
        f[i, 1] += fy
        f[i, 2] += fz
        tq[i, 0] += buf[TIX * BLOCK + p]
        tq[i, 1] += buf[TIY * BLOCK + p]
        tq[i, 2] += buf[TIZ * BLOCK + p]
        if j < hi:
            f[j, 0] -= fx
            f[j, 1] -= fy
            f[j, 2] -= fz
            tq[j, 0] += buf[TJX * BLOCK + p]
            tq[j, 1] += buf[TJY * BLOCK + p]
            tq[j, 2] += buf[TJZ * BLOCK + p]
        else:
            spill = max(spill, j)
            sf[j, 0] -= fx
            sf[j, 1] -= fy
            sf[j, 2] -= fz
            st[j, 0] += buf[TJX * BLOCK + p]
            st[j, 1] += buf[TJY * BLOCK + p]
            st[j, 2] += buf[TJZ * BLOCK + p]
        xt[s, 0] = buf[HTX * BLOCK + p]
        xt[s, 1] = buf[HTY * BLOCK + p]
        xt[s, 2] = buf[HTZ * BLOCK + p]
        xr[s, 0] = buf[HRX * BLOCK + p]
        xr[s, 1] = buf[HRY * BLOCK + p]
        xr[s, 2] = buf[HRZ * BLOCK + p]
        worst = max(worst, buf[RATIO * BLOCK + p])
    return worst, spill


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def pair_rows(lo, hi, offsets, nbr, x, v, w, vp, wp, r, xt, xr, live, cp, dt, f, tq, sf, st):
    """Pair forces of list rows lo..hi added to f, tq; returns (largest overlap ratio, highest
    particle index spilled). Forces on particles j >= hi go to the spill buffers sf, st
    (threads: each chunk owns the particles of its rows; serial: hi = N, nothing spills).

    live[s] != 0 marks list entries whose springs may be non-zero; a pair found out of reach
    gets its springs cleared once.
    """
    buf = np.empty(ROWS * BLOCK)
    li = np.empty(BLOCK, dtype=np.int64)
    lj = np.empty(BLOCK, dtype=np.int64)
    ls = np.empty(BLOCK, dtype=np.int64)
    gap = cp[GAP]
    worst = 0.0
    spill = -1
    m = 0
    for i in range(lo, hi):
        x0, x1, x2, ri = x[i, 0], x[i, 1], x[i, 2], r[i]
        for s in range(offsets[i], offsets[i + 1]):
            j = nbr[s]
            dx = x0 - x[j, 0]
            dy = x1 - x[j, 1]
            dz = x2 - x[j, 2]
            rj = r[j]
            reach = ri + rj + gap
            d2 = dx * dx + dy * dy + dz * dz
            near = (d2 < reach * reach) & (d2 > 0.0)
            # Branch-free compaction: always write the lane, advance only if within reach.
            buf[DX * BLOCK + m] = dx
            buf[DY * BLOCK + m] = dy
            buf[DZ * BLOCK + m] = dz
            buf[RI * BLOCK + m] = ri
            buf[RJ * BLOCK + m] = rj
            li[m] = i
            lj[m] = j
            ls[m] = s
            k = np.uint8(near)
            if live[s] > k:  # out of reach now: clear the springs once
                xt[s, 0] = xt[s, 1] = xt[s, 2] = 0.0
                xr[s, 0] = xr[s, 1] = xr[s, 2] = 0.0
            live[s] = k
            m += np.int64(k)
            if m == BLOCK:
                law_lanes(buf, m, li, lj, ls, v, w, vp, wp, xt, xr, cp, dt)
                worst, spill = _scatter(buf, m, li, lj, ls, hi, xt, xr, f, tq, sf, st, worst, spill)
                m = 0
    if m > 0:
        law_lanes(buf, m, li, lj, ls, v, w, vp, wp, xt, xr, cp, dt)
        worst, spill = _scatter(buf, m, li, lj, ls, hi, xt, xr, f, tq, sf, st, worst, spill)
    return worst, spill
