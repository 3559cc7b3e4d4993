"""The contact law as pure functions of 3-tuples (no arrays: no reference counting in loops).

Forces act on i (j gets the opposite), n = (x_i - x_j)/|x_i - x_j|, overlap delta = r_i + r_j - d:

    F = (k delta - gamma v_n) n + F_t + F_a n
    F_t: spring xi_t (rotated into the tangent plane, xi_t += v_t dt),
         F_t = -k_t xi_t - gamma_t v_t, capped at mu_s |F_n| with slip reset
         xi_t = -(F_t + gamma_t v_t)/k_t
    F_r: same with xi_r, v_r = -l n x (w_i - w_j), l = 2 r_i r_j/(r_i + r_j), cap mu_r |F_n|,
         applied as the pure couple T_i = l n x F_r
    F_a = -F_max (delta >= 0), -(F_max + k_c delta) (-F_max/k_c <= delta < 0), else 0.

Springs advance with the half-step velocities v, w (their integral is the displacement); dashpots
use the velocities p, q predicted at the force time (second-order restitution). Walls use the
distance to the nearest wall point as lever arm a, l = r_i and no adhesion.
`consts` is the tuple of ModelContact.packed() (slots named in demcal.dem.model).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from demcal.dem.model import F_MAX, GAMMA, GAMMA_R, GAMMA_T, GAP, K_C, K_R, K_T, MU_R, MU_S, K
from demcal.dem.walls import CASING, PLANE

ZERO3 = (0.0, 0.0, 0.0)


@njit(cache=True, inline="always")
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True, inline="always")
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True, inline="always")
def _axpy(s, a, b):
    """s a + b."""
    return (s * a[0] + b[0], s * a[1] + b[1], s * a[2] + b[2])


@njit(cache=True, inline="always")
def _tangential(a, n):
    return _axpy(-_dot(a, n), n, a)


@njit(cache=True, inline="always")
def spring(h, n, u, p, kk, gg, cap, dt):
    """Rotate spring h into the plane normal to n keeping its length, add u dt; force
    -kk h - gg p capped at `cap` with slip reset. Returns (force, new spring)."""
    len2 = _dot(h, h)
    if len2 > 0.0:
        h = _tangential(h, n)
        p2 = _dot(h, h)
        scale = math.sqrt(len2 / p2) if p2 > 0.0 else 0.0
        h = (h[0] * scale, h[1] * scale, h[2] * scale)
    h = _axpy(dt, u, h)
    f = (-kk * h[0] - gg * p[0], -kk * h[1] - gg * p[1], -kk * h[2] - gg * p[2])
    f2 = _dot(f, f)
    if f2 > cap * cap:
        c = cap / math.sqrt(f2)
        f = (f[0] * c, f[1] * c, f[2] * c)
        h = (-(f[0] + gg * p[0]) / kk, -(f[1] + gg * p[1]) / kk, -(f[2] + gg * p[2]) / kk)
    return f, h


@njit(cache=True, inline="always")
def pair_law(dx, ri, rj, vi, vj, wi, wj, pi, pj, qi, qj, ht, hr, c, dt):
    """Pair (i, j) with x_i - x_j = dx and springs ht, hr.

    Returns (touching, force on i, torque on i, torque on j, new ht, new hr, delta/min(r)).
    Outside the overlap the springs are zero; beyond the adhesion range the force is zero.
    """
    d2 = _dot(dx, dx)
    rs = ri + rj
    reach = rs + c[GAP]
    if d2 >= reach * reach or d2 == 0.0:
        return False, ZERO3, ZERO3, ZERO3, ZERO3, ZERO3, 0.0
    d = math.sqrt(d2)
    n = (dx[0] / d, dx[1] / d, dx[2] / d)
    delta = rs - d
    if delta <= 0.0:  # adhesive gap: attraction only, no spring history
        fa = -(c[F_MAX] + c[K_C] * delta)
        return False, (fa * n[0], fa * n[1], fa * n[2]), ZERO3, ZERO3, ZERO3, ZERO3, 0.0
    ai = ri - 0.5 * delta
    aj = rj - 0.5 * delta
    # Contact point velocity of i relative to j: v_i - a_i (w_i x n) - v_j - a_j (w_j x n).
    cpi, cpj = _cross(qi, n), _cross(qj, n)
    pv = (
        pi[0] - ai * cpi[0] - pj[0] - aj * cpj[0],
        pi[1] - ai * cpi[1] - pj[1] - aj * cpj[1],
        pi[2] - ai * cpi[2] - pj[2] - aj * cpj[2],
    )
    pn = _dot(pv, n)
    fn = c[K] * delta - c[GAMMA] * pn
    cap = abs(fn)
    ft = ZERO3
    couple = ZERO3
    if c[MU_S] > 0.0 or c[MU_R] > 0.0:
        cui, cuj = _cross(wi, n), _cross(wj, n)
        if c[MU_S] > 0.0:
            uv = (
                vi[0] - ai * cui[0] - vj[0] - aj * cuj[0],
                vi[1] - ai * cui[1] - vj[1] - aj * cuj[1],
                vi[2] - ai * cui[2] - vj[2] - aj * cuj[2],
            )
            ft, ht = spring(
                ht, n, _tangential(uv, n), _tangential(pv, n), c[K_T], c[GAMMA_T], c[MU_S] * cap, dt
            )
        if c[MU_R] > 0.0:
            # v_r = -l n x (w_i - w_j) = l ((w_i x n) - (w_j x n))
            lever = 2.0 * ri * rj / rs
            ur = (lever * (cui[0] - cuj[0]), lever * (cui[1] - cuj[1]), lever * (cui[2] - cuj[2]))
            pr = (lever * (cpi[0] - cpj[0]), lever * (cpi[1] - cpj[1]), lever * (cpi[2] - cpj[2]))
            fr, hr = spring(hr, n, ur, pr, c[K_R], c[GAMMA_R], c[MU_R] * cap, dt)
            t = _cross(n, fr)
            couple = (lever * t[0], lever * t[1], lever * t[2])
    force = _axpy(fn - c[F_MAX], n, ft)
    # Sliding torques: contact point of i at -a_i n, of j at +a_j n: T = -a (n x F_t) on both.
    q = _cross(n, ft)
    ti = (couple[0] - ai * q[0], couple[1] - ai * q[1], couple[2] - ai * q[2])
    tj = (-couple[0] - aj * q[0], -couple[1] - aj * q[1], -couple[2] - aj * q[2])
    return True, force, ti, tj, ht, hr, delta / min(ri, rj)


@njit(cache=True, inline="always")
def wall_contact(px, py, pz, kind, g0, g1, g2, g3, g4, g5):
    """Distance from the centre (px, py, pz) to the nearest point of a wall, and the unit
    normal n from that point to the centre. Plane: point (g0, g1, g2), normal (g3, g4, g5);
    pedestal / casing: radius g0."""
    if kind == PLANE:
        return (px - g0) * g3 + (py - g1) * g4 + (pz - g2) * g5, (g3, g4, g5)
    rho = math.sqrt(px * px + py * py)
    ex, ey = (px / rho, py / rho) if rho > 0.0 else (1.0, 0.0)
    if kind == CASING:
        return g0 - rho, (-ex, -ey, 0.0)
    # Pedestal: nearest point of the solid cylinder (top face, rim edge or side).
    if rho <= g0:
        if pz >= 0.0 or pz > rho - g0:
            return pz, (0.0, 0.0, 1.0)  # above the top face, or inside nearer to it
        return rho - g0, (ex, ey, 0.0)  # inside, nearer to the side
    out = rho - g0
    if pz < 0.0:
        return out, (ex, ey, 0.0)
    dist = math.sqrt(out * out + pz * pz)
    return dist, (ex * out / dist, ey * out / dist, pz / dist)


@njit(cache=True, inline="always")
def wall_law(dist, n, ri, vi, wi, pi, qi, ht, hr, c, mu_s, mu_r, dt):
    """Particle against a resting wall at `dist` along n (same returns as pair_law, without
    the torque on j)."""
    delta = ri - dist
    if delta <= 0.0:
        return False, ZERO3, ZERO3, ZERO3, ZERO3, 0.0
    cp = _cross(qi, n)
    pv = (pi[0] - dist * cp[0], pi[1] - dist * cp[1], pi[2] - dist * cp[2])
    pn = _dot(pv, n)
    fn = c[K] * delta - c[GAMMA] * pn
    cap = abs(fn)
    ft = ZERO3
    couple = ZERO3
    if mu_s > 0.0 or mu_r > 0.0:
        cu = _cross(wi, n)
        if mu_s > 0.0:
            uv = (vi[0] - dist * cu[0], vi[1] - dist * cu[1], vi[2] - dist * cu[2])
            ft, ht = spring(
                ht, n, _tangential(uv, n), _tangential(pv, n), c[K_T], c[GAMMA_T], mu_s * cap, dt
            )
        if mu_r > 0.0:
            ur = (ri * cu[0], ri * cu[1], ri * cu[2])
            pr = (ri * cp[0], ri * cp[1], ri * cp[2])
            fr, hr = spring(hr, n, ur, pr, c[K_R], c[GAMMA_R], mu_r * cap, dt)
            t = _cross(n, fr)
            couple = (ri * t[0], ri * t[1], ri * t[2])
    q = _cross(n, ft)
    ti = (couple[0] - dist * q[0], couple[1] - dist * q[1], couple[2] - dist * q[2])
    return True, _axpy(fn, n, ft), ti, ht, hr, delta / ri


@njit(cache=True, inline="always")
def consts(cp):
    """The packed model vector as a tuple (kept in registers by the kernels)."""
    return (cp[0], cp[1], cp[2], cp[3], cp[4], cp[5], cp[6], cp[7], cp[8], cp[9], cp[10])


@njit(cache=True)
def evaluate_pairs(xi, xj, vi, vj, wi, wj, ri, rj, xt, xr, cp, dt):
    """Evaluate P independent pairs (arrays of shape (P, 3) / (P,)); for tests and tools.

    One velocity serves springs and dashpots, as between steps. Returns (force on i, torque on
    i, torque on j) as (P, 3) arrays; xt, xr are updated in place.
    """
    c = consts(cp)
    n = xi.shape[0]
    force = np.zeros((n, 3))
    ti = np.zeros((n, 3))
    tj = np.zeros((n, 3))
    for p in range(n):
        dx = (xi[p, 0] - xj[p, 0], xi[p, 1] - xj[p, 1], xi[p, 2] - xj[p, 2])
        a = (vi[p, 0], vi[p, 1], vi[p, 2])
        b = (vj[p, 0], vj[p, 1], vj[p, 2])
        wa = (wi[p, 0], wi[p, 1], wi[p, 2])
        wb = (wj[p, 0], wj[p, 1], wj[p, 2])
        ht = (xt[p, 0], xt[p, 1], xt[p, 2])
        hr = (xr[p, 0], xr[p, 1], xr[p, 2])
        _, f, t1, t2, ht, hr, _ = pair_law(
            dx, ri[p], rj[p], a, b, wa, wb, a, b, wa, wb, ht, hr, c, dt
        )
        for k in range(3):
            force[p, k], ti[p, k], tj[p, k] = f[k], t1[k], t2[k]
            xt[p, k], xr[p, k] = ht[k], hr[k]
    return force, ti, tj
