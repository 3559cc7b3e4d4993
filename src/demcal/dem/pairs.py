"""The pair forces in blocks: compact the list entries within reach, evaluate the contact law
over a block of them branch-free in structure-of-arrays form (LLVM emits SIMD with gathers for
that loop), then scatter forces and torques in list order (deterministic).

The law is the one of physics.md (forces on i, j gets the opposite):

    F = (k delta - gamma v_n) n + F_t + F_a n,
    F_t: spring xi_t (rotated into the tangent plane keeping its length, += v_t dt),
         -k_t xi_t - gamma_t v_t capped at mu_s |F_n|, slip: xi_t = -(F_t + gamma_t v_t)/k_t;
    F_r: the same with xi_r, v_r = -l n x (w_i - w_j), cap mu_r |F_n|, couple T_i = l n x F_r;
    F_a = -F_max (delta >= 0), -(F_max + k_c delta) in the adhesive gap, no springs there.

Springs advance with the half-step velocities v, w; dashpots use the predicted p, q.

Conventions of these kernels, all for speed:
- The (N, 3) state arrays and the (M, 3) springs are passed flat (`a.reshape(-1)`, a view) and
  indexed with unsigned integers: numba then emits neither the negative-index wrap-around nor a
  run-time row stride per access (with some twenty arrays those cost more than the arithmetic).
- The block is one flat float64 array, row `ROW` of lane p at `ROW * BLOCK + p`, with module
  constants, so all its addresses are constant offsets from one pointer.
- `error_model="numpy"`: no ZeroDivisionError branch per division (it stops the vectoriser).
- The law kernel is compiled with every array argument `noalias` (NoAliasCompiler): it reads the
  particle arrays through index lanes and writes only the block, and LLVM cannot vectorise such
  gathers without that promise.
- Only value-preserving fast-math (FASTMATH, see there).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numba.core.compiler import Compiler, DefaultPassBuilder
from numba.core.compiler_machinery import register_pass
from numba.core.lowering import Lower
from numba.core.typed_passes import NativeLowering

from demcal.dem.model import F_MAX, GAMMA, GAMMA_R, GAMMA_T, GAP, K_C, K_R, K_T, MU_R, MU_S, K

#: Fast-math flags of the pair kernels: only `nsz` (the sign of a zero may differ). `contract`
#: (fused multiply-add) and `arcp` (reciprocal multiplication) keep results within round-off and
#: pass every analytic test, and are ~7 % faster, but they make the rounding depend on how
#: LLVM inlines a kernel into its caller: a freshly compiled engine and one loaded from numba's
#: cache then give different (chaotically diverging) trajectories. `nnan`/`ninf` would let LLVM
#: assume away the blow-ups the engine must detect.
FASTMATH = {"nsz"}

#: Lanes per block (the block's 21 rows x 64 lanes x 8 bytes stay in the L1 cache).
BLOCK = 64

# Rows written by the compaction: x_i - x_j, radii.
DX, DY, DZ, RI, RJ = 0, 1, 2, 3, 4
# Rows written by the law: force on i, torque on i, torque on j, new springs, overlap ratio.
FX, FY, FZ, TIX, TIY, TIZ, TJX, TJY, TJZ = 5, 6, 7, 8, 9, 10, 11, 12, 13
HTX, HTY, HTZ, HRX, HRY, HRZ, RATIO = 14, 15, 16, 17, 18, 19, 20
ROWS = 21

U1, U2, U3 = np.uint64(1), np.uint64(2), np.uint64(3)
# Unsigned offsets of the compaction rows (its lane counter is unsigned).
_DX, _DY, _DZ = np.uint64(DX * BLOCK), np.uint64(DY * BLOCK), np.uint64(DZ * BLOCK)
_RI, _RJ, _BLOCK = np.uint64(RI * BLOCK), np.uint64(RJ * BLOCK), np.uint64(BLOCK)


class _WideLower(Lower):
    """numba's lowering, plus the LLVM function attributes that let the x86 backend use its
    widest vectors (AVX-512 where the CPU has it; LLVM prefers 256 bits by default on such CPUs,
    and numba offers no per-function switch). Harmless on CPUs without 512-bit vectors."""

    def lower_normal_function(self, fndesc):
        super().lower_normal_function(fndesc)
        for attribute in ('"prefer-vector-width"="512"', '"min-legal-vector-width"="512"'):
            set.add(self.function.attributes, attribute)  # llvmlite validates only known names


@register_pass(mutates_CFG=True, analysis_only=False)
class _WideNativeLowering(NativeLowering):
    _name = "demcal_wide_native_lowering"

    @property
    def lowering_class(self):
        return _WideLower


class NoAliasCompiler(Compiler):
    """numba's nopython pipeline for the vectorised kernels: every array argument `noalias`
    (numba's own flag, which its parfor lowering sets for arrays it proved distinct; only for
    kernels whose callers never pass overlapping arrays that the kernel writes), and the widest
    vectors (_WideLower)."""

    def define_pipelines(self):
        self.state.flags.noalias = True
        pm = DefaultPassBuilder.define_nopython_pipeline(self.state)
        pm.add_pass_after(_WideNativeLowering, NativeLowering)
        pm.passes = [p for p in pm.passes if p[0] is not NativeLowering]
        pm._finalized = False
        pm.finalize()
        return [pm]


@njit(cache=True, error_model="numpy", fastmath=FASTMATH, pipeline_class=NoAliasCompiler)
def law_lanes(buf, m, li, lj, ls, v, w, vp, wp, xt, xr, cp, dt):
    """The contact law for lanes 0..m-1 of the block `buf` (m <= BLOCK), branch-free.

    Lane p is the pair (li[p], lj[p]) of list entry ls[p] (unsigned); the block holds its
    x_i - x_j and radii; velocities (flat) and springs (flat) are read here, results written to
    the block only. Every lane is a pair within reach (d > 0); lanes in the adhesive gap
    (delta <= 0) get the adhesive pull only, zero torques and zero springs.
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
        a, b, s = U3 * li[p], U3 * lj[p], U3 * ls[p]
        a1, a2, b1, b2, s1, s2 = a + U1, a + U2, b + U1, b + U2, s + U1, s + U2
        d2 = dx * dx + dy * dy + dz * dz
        d = math.sqrt(d2)
        inv_d = 1.0 / d
        nx, ny, nz = dx * inv_d, dy * inv_d, dz * inv_d
        rs = ri + rj
        delta = rs - d
        contact = delta > 0.0
        ai = ri - 0.5 * delta
        aj = rj - 0.5 * delta
        # w x n is linear in w: a_i (w_i x n) + a_j (w_j x n) = (a_i w_i + a_j w_j) x n and
        # (w_i x n) - (w_j x n) = (w_i - w_j) x n, for the predicted q and the half-step w.
        qix, qiy, qiz, qjx, qjy, qjz = wp[a], wp[a1], wp[a2], wp[b], wp[b1], wp[b2]
        sx, sy, sz = ai * qix + aj * qjx, ai * qiy + aj * qjy, ai * qiz + aj * qjz
        ex, ey, ez = qix - qjx, qiy - qjy, qiz - qjz
        # contact point velocity of i relative to j (predicted), its normal part, F_n
        pvx = vp[a] - vp[b] - (sy * nz - sz * ny)
        pvy = vp[a1] - vp[b1] - (sz * nx - sx * nz)
        pvz = vp[a2] - vp[b2] - (sx * ny - sy * nx)
        pn = pvx * nx + pvy * ny + pvz * nz
        fn = k * delta - gamma * pn
        cap = abs(fn)
        prx, pry, prz = ey * nz - ez * ny, ez * nx - ex * nz, ex * ny - ey * nx

        wix, wiy, wiz, wjx, wjy, wjz = w[a], w[a1], w[a2], w[b], w[b1], w[b2]
        sx, sy, sz = ai * wix + aj * wjx, ai * wiy + aj * wjy, ai * wiz + aj * wjz
        ex, ey, ez = wix - wjx, wiy - wjy, wiz - wjz
        uvx = v[a] - v[b] - (sy * nz - sz * ny)
        uvy = v[a1] - v[b1] - (sz * nx - sx * nz)
        uvz = v[a2] - v[b2] - (sx * ny - sy * nx)
        urx, ury, urz = ey * nz - ez * ny, ez * nx - ex * nz, ex * ny - ey * nx

        # -- sliding spring ------------------------------------------------------------
        hx0, hy0, hz0 = xt[s], xt[s1], xt[s2]
        un = uvx * nx + uvy * ny + uvz * nz
        utx, uty, utz = uvx - un * nx, uvy - un * ny, uvz - un * nz
        ptx, pty, ptz = pvx - pn * nx, pvy - pn * ny, pvz - pn * nz
        len2 = hx0 * hx0 + hy0 * hy0 + hz0 * hz0
        hn = hx0 * nx + hy0 * ny + hz0 * nz
        hx, hy, hz = hx0 - hn * nx, hy0 - hn * ny, hz0 - hn * nz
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
        if not (contact and use_s):
            ftx = fty = ftz = 0.0
            hx = hx0 if contact else 0.0
            hy = hy0 if contact else 0.0
            hz = hz0 if contact else 0.0

        # -- rolling spring: v_r = l (w_i - w_j) x n, applied as the couple l n x F_r -----
        lever = 2.0 * ri * rj / rs
        urx, ury, urz = lever * urx, lever * ury, lever * urz
        prx, pry, prz = lever * prx, lever * pry, lever * prz
        gx0, gy0, gz0 = xr[s], xr[s1], xr[s2]
        len2 = gx0 * gx0 + gy0 * gy0 + gz0 * gz0
        gn = gx0 * nx + gy0 * ny + gz0 * nz
        gx, gy, gz = gx0 - gn * nx, gy0 - gn * ny, gz0 - gn * nz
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
        if not (contact and use_r):
            frx = fry = frz = 0.0
            gx = gx0 if contact else 0.0
            gy = gy0 if contact else 0.0
            gz = gz0 if contact else 0.0
        cx = lever * (ny * frz - nz * fry)
        cy = lever * (nz * frx - nx * frz)
        cz = lever * (nx * fry - ny * frx)

        # -- force on i and torques ----------------------------------------------------
        fa = fn - f_max if contact else -(f_max + k_c * delta)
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
    to the list; forces on particles j >= hi go to the spill buffers (all flat). Returns
    (worst, spill)."""
    for p in range(m):
        a, b, s = U3 * li[p], U3 * lj[p], U3 * ls[p]
        fx, fy, fz = buf[FX * BLOCK + p], buf[FY * BLOCK + p], buf[FZ * BLOCK + p]
        f[a] += fx
        f[a + U1] += fy
        f[a + U2] += fz
        tq[a] += buf[TIX * BLOCK + p]
        tq[a + U1] += buf[TIY * BLOCK + p]
        tq[a + U2] += buf[TIZ * BLOCK + p]
        if lj[p] < hi:
            f[b] -= fx
            f[b + U1] -= fy
            f[b + U2] -= fz
            tq[b] += buf[TJX * BLOCK + p]
            tq[b + U1] += buf[TJY * BLOCK + p]
            tq[b + U2] += buf[TJZ * BLOCK + p]
        else:
            spill = max(spill, np.int64(lj[p]))
            sf[b] -= fx
            sf[b + U1] -= fy
            sf[b + U2] -= fz
            st[b] += buf[TJX * BLOCK + p]
            st[b + U1] += buf[TJY * BLOCK + p]
            st[b + U2] += buf[TJZ * BLOCK + p]
        xt[s] = buf[HTX * BLOCK + p]
        xt[s + U1] = buf[HTY * BLOCK + p]
        xt[s + U2] = buf[HTZ * BLOCK + p]
        xr[s] = buf[HRX * BLOCK + p]
        xr[s + U1] = buf[HRY * BLOCK + p]
        xr[s + U2] = buf[HRZ * BLOCK + p]
        worst = max(worst, buf[RATIO * BLOCK + p])
    return worst, spill


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def pair_rows(lo, hi, offsets, nbr, x, v, w, vp, wp, r, xt, xr, live, cp, dt, f, tq, sf, st):
    """Pair forces of list rows lo..hi added to f, tq; returns (largest overlap ratio, highest
    particle index spilled). Forces on particles j >= hi go to the spill buffers sf, st
    (threads: each chunk owns the particles of its rows; serial: hi = N, nothing spills).
    State arrays, springs and buffers are flat (see the module docstring).

    live[s] != 0 marks list entries whose springs may be non-zero; a pair found out of reach
    gets its springs cleared once.
    """
    buf = np.empty(ROWS * BLOCK)
    li = np.empty(BLOCK, dtype=np.uint64)
    lj = np.empty(BLOCK, dtype=np.uint64)
    ls = np.empty(BLOCK, dtype=np.uint64)
    gap = cp[GAP]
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
                law_lanes(buf, BLOCK, li, lj, ls, v, w, vp, wp, xt, xr, cp, dt)
                worst, spill = _scatter(
                    buf, BLOCK, li, lj, ls, uhi, xt, xr, f, tq, sf, st, worst, spill
                )
                m = np.uint64(0)
    if m > np.uint64(0):
        law_lanes(buf, np.int64(m), li, lj, ls, v, w, vp, wp, xt, xr, cp, dt)
        worst, spill = _scatter(
            buf, np.int64(m), li, lj, ls, uhi, xt, xr, f, tq, sf, st, worst, spill
        )
    return worst, spill
