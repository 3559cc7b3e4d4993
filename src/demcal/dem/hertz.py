"""The Hertz-Mindlin pair law of LIGGGHTS 3.8 (`model hertz tangential history rolling_friction
epsd2 cohesion sjkr`; docs/contact_laws.md) in blocks, with the block layout, conventions and
scatter of `demcal.dem.pairs`. Its wall law and contact energy are in `demcal.dem.contact`.

Per contact (forces on i, j gets the opposite; R* = r_i r_j/(r_i + r_j), m* = m_i m_j/(m_i + m_j),
walls R* = r_i, m* = m_i; Y*, G*, the damping factor -2 sqrt(5/6) beta from HertzModel.packed):

    sqrtval = sqrt(R* delta), S_n = 2 Y* sqrtval, S_t = k_t = 8 G* sqrtval, k_n = 4/3 Y* sqrtval,
    gamma_{n,t} = -2 sqrt(5/6) beta sqrt(S_{n,t} m*);
    F_n = k_n delta - gamma_n v_n (not clipped at zero);
    shear += v_t dt, minus its normal component (no rescaling); F_t = -k_t shear; if
      |F_t| > mu_s |F_n|: F_t scaled to mu_s |F_n|, shear = -F_t/k_t (no dashpot while slipping),
      else F_t -= gamma_t v_t;
    epsd2: M += k_r dt (w_i - w_j)_t with k_r = k_t R*^2, |M| <= mu_r R* |F_n|; torque -M on i,
      +M on j (no dashpot);
    sjkr (pairs only): F_c = -c A n, A = pi a^2 the contact circle of the overlap lens.

Springs (shear, M) advance with the half-step velocities v, w; dashpots use the predicted p, q,
as in the linear law. The Coulomb and rolling caps use |F_n| of Hertz + dashpot (cohesion does
not raise them). The shear history lives in the engine's xi_t arrays, M in its xi_r arrays.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from demcal.dem.model import H_COHESION, H_DAMP, H_GEFF, H_MU_R, H_MU_S, H_YEFF
from demcal.dem.pairs import (
    _BLOCK,
    _DX,
    _DY,
    _DZ,
    _RI,
    _RJ,
    BLOCK,
    DX,
    DY,
    DZ,
    FASTMATH,
    FX,
    FY,
    FZ,
    HRX,
    HRY,
    HRZ,
    HTX,
    HTY,
    HTZ,
    RATIO,
    RI,
    RJ,
    ROWS,
    TIX,
    TIY,
    TIZ,
    TJX,
    TJY,
    TJZ,
    U1,
    U2,
    U3,
    NoAliasCompiler,
    _scatter,
)


@njit(cache=True, error_model="numpy", fastmath=FASTMATH, pipeline_class=NoAliasCompiler)
def hertz_lanes(buf, m, li, lj, ls, mass, v, w, vp, wp, xt, xr, cp, dt):
    """The Hertz law for lanes 0..m-1 of the block (as `pairs.law_lanes`, plus the particle
    masses `mass`), branch-free. Every lane overlaps (contact detection gap 0) except, by
    round-off, one at delta = 0 exactly: it gets no force, no torques, zero springs.

    The order of the terms matters for speed: each value is computed close to its use and the
    springs are stored as soon as they are final. With the predicted and half-step velocities
    all loaded first and the stores at the end (as law_lanes does), LLVM's cost model judges the
    loop not worth vectorising (too many live values) and it runs scalar, ~2.5x slower."""
    y_eff, g_eff, damp = cp[H_YEFF], cp[H_GEFF], cp[H_DAMP]
    mu_s, mu_r, coh = cp[H_MU_S], cp[H_MU_R], cp[H_COHESION]
    use_s = mu_s > 0.0
    use_r = mu_r > 0.0
    for p in range(m):
        dx = buf[DX * BLOCK + p]
        dy = buf[DY * BLOCK + p]
        dz = buf[DZ * BLOCK + p]
        ri = buf[RI * BLOCK + p]
        rj = buf[RJ * BLOCK + p]
        i, j = li[p], lj[p]
        a, b, s = U3 * i, U3 * j, U3 * ls[p]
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
        mi, mj = mass[i], mass[j]
        r_eff = ri * rj / rs
        m_eff = mi * mj / (mi + mj)
        sqrtval = math.sqrt(r_eff * max(delta, 0.0))
        k_t = 8.0 * g_eff * sqrtval

        # -- normal force, with the predicted contact point velocity of i relative to j -----
        qix, qiy, qiz, qjx, qjy, qjz = wp[a], wp[a1], wp[a2], wp[b], wp[b1], wp[b2]
        sx, sy, sz = ai * qix + aj * qjx, ai * qiy + aj * qjy, ai * qiz + aj * qjz
        pvx = vp[a] - vp[b] - (sy * nz - sz * ny)
        pvy = vp[a1] - vp[b1] - (sz * nx - sx * nz)
        pvz = vp[a2] - vp[b2] - (sx * ny - sy * nx)
        pn = pvx * nx + pvy * ny + pvz * nz
        ptx, pty, ptz = pvx - pn * nx, pvy - pn * ny, pvz - pn * nz
        gamma_n = damp * math.sqrt(2.0 * y_eff * sqrtval * m_eff)
        fn = 4.0 / 3.0 * y_eff * sqrtval * delta - gamma_n * pn
        cap = abs(fn)

        # -- epsd2 rolling torque: M += k_r dt (w_i - w_j) without its torsion part -------
        wix, wiy, wiz, wjx, wjy, wjz = w[a], w[a1], w[a2], w[b], w[b1], w[b2]
        ex, ey, ez = wix - wjx, wiy - wjy, wiz - wjz
        en = ex * nx + ey * ny + ez * nz
        k_r_dt = k_t * r_eff * r_eff * dt
        gx0, gy0, gz0 = xr[s], xr[s1], xr[s2]
        gx = gx0 + k_r_dt * (ex - en * nx)
        gy = gy0 + k_r_dt * (ey - en * ny)
        gz = gz0 + k_r_dt * (ez - en * nz)
        g2 = gx * gx + gy * gy + gz * gz
        cap_r = mu_r * r_eff * cap
        c = cap_r / math.sqrt(g2) if g2 > cap_r * cap_r else 1.0
        on_r = contact and use_r
        gx = gx * c if on_r else (gx0 if contact else 0.0)
        gy = gy * c if on_r else (gy0 if contact else 0.0)
        gz = gz * c if on_r else (gz0 if contact else 0.0)
        buf[HRX * BLOCK + p] = gx
        buf[HRY * BLOCK + p] = gy
        buf[HRZ * BLOCK + p] = gz
        mx = gx if on_r else 0.0
        my = gy if on_r else 0.0
        mz = gz if on_r else 0.0

        # -- shear history: add v_t dt, then drop the normal part (LIGGGHTS' order) ------
        sx, sy, sz = ai * wix + aj * wjx, ai * wiy + aj * wjy, ai * wiz + aj * wjz
        uvx = v[a] - v[b] - (sy * nz - sz * ny)
        uvy = v[a1] - v[b1] - (sz * nx - sx * nz)
        uvz = v[a2] - v[b2] - (sx * ny - sy * nx)
        un = uvx * nx + uvy * ny + uvz * nz
        hx0, hy0, hz0 = xt[s], xt[s1], xt[s2]
        hx = hx0 + dt * (uvx - un * nx)
        hy = hy0 + dt * (uvy - un * ny)
        hz = hz0 + dt * (uvz - un * nz)
        hn = hx * nx + hy * ny + hz * nz
        hx, hy, hz = hx - hn * nx, hy - hn * ny, hz - hn * nz
        h2 = hx * hx + hy * hy + hz * hz
        cap_t = mu_s * cap
        slip = k_t * k_t * h2 > cap_t * cap_t
        # slipping: F_t = -k_t shear scaled to the cap, shear = -F_t/k_t (= shear * c)
        c = cap_t / (k_t * math.sqrt(h2)) if slip else 1.0
        g_t = 0.0 if slip else damp * math.sqrt(k_t * m_eff)
        on_s = contact and use_s
        hx = hx * c if on_s else (hx0 if contact else 0.0)
        hy = hy * c if on_s else (hy0 if contact else 0.0)
        hz = hz * c if on_s else (hz0 if contact else 0.0)
        buf[HTX * BLOCK + p] = hx
        buf[HTY * BLOCK + p] = hy
        buf[HTZ * BLOCK + p] = hz
        ftx = -k_t * hx - g_t * ptx if on_s else 0.0
        fty = -k_t * hy - g_t * pty if on_s else 0.0
        ftz = -k_t * hz - g_t * ptz if on_s else 0.0

        # -- sjkr: the lens's contact circle area (zero at delta = 0); force and torques ----
        area = (
            -0.25
            * math.pi
            * ((d - rs) * (d + ri - rj) * (d - ri + rj) * (d + rs))
            * (inv_d * inv_d)
        )
        fa = fn - coh * area if contact else 0.0
        buf[FX * BLOCK + p] = fa * nx + ftx
        buf[FY * BLOCK + p] = fa * ny + fty
        buf[FZ * BLOCK + p] = fa * nz + ftz
        qx = ny * ftz - nz * fty
        qy = nz * ftx - nx * ftz
        qz = nx * fty - ny * ftx
        buf[TIX * BLOCK + p] = -mx - ai * qx if contact else 0.0
        buf[TIY * BLOCK + p] = -my - ai * qy if contact else 0.0
        buf[TIZ * BLOCK + p] = -mz - ai * qz if contact else 0.0
        buf[TJX * BLOCK + p] = mx - aj * qx if contact else 0.0
        buf[TJY * BLOCK + p] = my - aj * qy if contact else 0.0
        buf[TJZ * BLOCK + p] = mz - aj * qz if contact else 0.0
        buf[RATIO * BLOCK + p] = delta / min(ri, rj) if contact else 0.0


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def hertz_rows(lo, hi, offsets, nbr, x, v, w, vp, wp, r, mass, xt, xr, live, cp, dt, f, tq, sf, st):
    """`pairs.pair_rows` for the Hertz law (masses `mass`, contact detection gap 0): pair forces
    of list rows lo..hi added to f, tq; returns (largest overlap ratio, highest particle index
    spilled). A pair found apart gets its springs cleared once."""
    buf = np.empty(ROWS * BLOCK)
    li = np.empty(BLOCK, dtype=np.uint64)
    lj = np.empty(BLOCK, dtype=np.uint64)
    ls = np.empty(BLOCK, dtype=np.uint64)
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
            reach = ri + rj
            d2 = dx * dx + dy * dy + dz * dz
            near = np.uint8((d2 < reach * reach) & (d2 > 0.0))
            # Branch-free compaction: always write the lane, advance only if overlapping.
            buf[_DX + m] = dx
            buf[_DY + m] = dy
            buf[_DZ + m] = dz
            buf[_RI + m] = ri
            buf[_RJ + m] = rj
            li[m] = i
            lj[m] = j
            ls[m] = s
            if live[s] > near:  # apart now: clear the springs once
                xt[U3 * s] = xt[U3 * s + U1] = xt[U3 * s + U2] = 0.0
                xr[U3 * s] = xr[U3 * s + U1] = xr[U3 * s + U2] = 0.0
            live[s] = near
            m += np.uint64(near)
            if m == _BLOCK:
                hertz_lanes(buf, BLOCK, li, lj, ls, mass, v, w, vp, wp, xt, xr, cp, dt)
                worst, spill = _scatter(
                    buf, BLOCK, li, lj, ls, uhi, xt, xr, f, tq, sf, st, worst, spill
                )
                m = np.uint64(0)
    if m > np.uint64(0):
        hertz_lanes(buf, np.int64(m), li, lj, ls, mass, v, w, vp, wp, xt, xr, cp, dt)
        worst, spill = _scatter(
            buf, np.int64(m), li, lj, ls, uhi, xt, xr, f, tq, sf, st, worst, spill
        )
    return worst, spill
