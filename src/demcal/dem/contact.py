"""Numba kernels of the contact law: one particle pair, one particle-wall contact.

Forces act on i (j gets the opposite), n = (x_i - x_j)/|x_i - x_j|, overlap delta = r_i + r_j - d:

    F = (k delta - gamma v_n) n + F_t + F_a n
    F_t: spring xi_t (rotated into the tangent plane, xi_t += v_t dt),
         F_t = -k_t xi_t - gamma_t v_t, capped at mu_s |F_n| with slip reset
         xi_t = -(F_t + gamma_t v_t)/k_t
    F_r: same with xi_r, v_r = -l n x (w_i - w_j), l = 2 r_i r_j/(r_i + r_j), cap mu_r |F_n|,
         applied as the pure couple T_i = l n x F_r
    F_a = -F_max (delta >= 0), -(F_max + k_c delta) (-F_max/k_c <= delta < 0), else 0.

Walls use a = distance to the nearest wall point as lever arm, l = r_i and no adhesion.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from demcal.dem.model import F_MAX, GAMMA, GAMMA_R, GAMMA_T, GAP, K_C, K_R, K_T, MU_R, MU_S, K
from demcal.dem.walls import CASING, PLANE


@njit(cache=True, inline="always")
def _spring(h, s, nx, ny, nz, ux, uy, uz, px, py, pz, kk, gg, cap, dt):
    """Advance the spring h[s] by u dt, damp with p; return the capped force (fx, fy, fz)."""
    hx, hy, hz = h[s, 0], h[s, 1], h[s, 2]
    len2 = hx * hx + hy * hy + hz * hz
    if len2 > 0.0:
        # Rotate into the current tangent plane keeping the length (frame rotation of the pair).
        hn = hx * nx + hy * ny + hz * nz
        hx -= hn * nx
        hy -= hn * ny
        hz -= hn * nz
        p2 = hx * hx + hy * hy + hz * hz
        scale = math.sqrt(len2 / p2) if p2 > 0.0 else 0.0
        hx *= scale
        hy *= scale
        hz *= scale
    hx += ux * dt
    hy += uy * dt
    hz += uz * dt
    fx = -kk * hx - gg * px
    fy = -kk * hy - gg * py
    fz = -kk * hz - gg * pz
    f2 = fx * fx + fy * fy + fz * fz
    if f2 > cap * cap:
        c = cap / math.sqrt(f2)
        fx *= c
        fy *= c
        fz *= c
        hx = -(fx + gg * px) / kk
        hy = -(fy + gg * py) / kk
        hz = -(fz + gg * pz) / kk
    h[s, 0], h[s, 1], h[s, 2] = hx, hy, hz
    return fx, fy, fz


@njit(cache=True, inline="always")
def _clear(h, s):
    h[s, 0] = 0.0
    h[s, 1] = 0.0
    h[s, 2] = 0.0


@njit(cache=True, inline="always")
def _forget(xt, xr, s):
    """End a contact's history; reads first, since most listed pairs are not touching and a
    write on every step would dirty their cache lines."""
    if xt[s, 0] != 0.0 or xt[s, 1] != 0.0 or xt[s, 2] != 0.0:
        _clear(xt, s)
    if xr[s, 0] != 0.0 or xr[s, 1] != 0.0 or xr[s, 2] != 0.0:
        _clear(xr, s)


@njit(cache=True, inline="always")
def _relative(i, j, ai, aj, nx, ny, nz, v, w):
    """Contact velocity v_i - a_i (w_i x n) - v_j - a_j (w_j x n) and l-free rolling part
    (w_i x n) - (w_j x n)."""
    cix = w[i, 1] * nz - w[i, 2] * ny
    ciy = w[i, 2] * nx - w[i, 0] * nz
    ciz = w[i, 0] * ny - w[i, 1] * nx
    cjx = w[j, 1] * nz - w[j, 2] * ny
    cjy = w[j, 2] * nx - w[j, 0] * nz
    cjz = w[j, 0] * ny - w[j, 1] * nx
    vx = v[i, 0] - ai * cix - v[j, 0] - aj * cjx
    vy = v[i, 1] - ai * ciy - v[j, 1] - aj * cjy
    vz = v[i, 2] - ai * ciz - v[j, 2] - aj * cjz
    return vx, vy, vz, cix - cjx, ciy - cjy, ciz - cjz


@njit(cache=True, inline="always")
def pair_force(i, j, s, x, v, w, vp, wp, r, xt, xr, cp, dt, f, tq):
    """Add the force and torques of pair (i, j), list entry s, to f and tq.

    Springs xt[s], xr[s] advance by the velocities v, w (half step: their integral is the
    displacement) times dt (dt = 0 re-evaluates without advancing); dashpots use vp, wp (the
    velocity predicted at the force time, which keeps the restitution second-order in dt).
    Returns delta / min(r_i, r_j) (0 when not overlapping) for the blow-up check.
    """
    dx = x[i, 0] - x[j, 0]
    dy = x[i, 1] - x[j, 1]
    dz = x[i, 2] - x[j, 2]
    d2 = dx * dx + dy * dy + dz * dz
    rs = r[i] + r[j]
    reach = rs + cp[GAP]
    if d2 >= reach * reach or d2 == 0.0:
        _forget(xt, xr, s)
        return 0.0
    d = math.sqrt(d2)
    nx, ny, nz = dx / d, dy / d, dz / d
    delta = rs - d
    if delta <= 0.0:
        # Adhesive gap: attraction only, no spring history.
        _forget(xt, xr, s)
        fa = -(cp[F_MAX] + cp[K_C] * delta)
        f[i, 0] += fa * nx
        f[i, 1] += fa * ny
        f[i, 2] += fa * nz
        f[j, 0] -= fa * nx
        f[j, 1] -= fa * ny
        f[j, 2] -= fa * nz
        return 0.0
    ai = r[i] - 0.5 * delta
    aj = r[j] - 0.5 * delta
    px, py, pz, qrx, qry, qrz = _relative(i, j, ai, aj, nx, ny, nz, vp, wp)
    pn = px * nx + py * ny + pz * nz
    fn = cp[K] * delta - cp[GAMMA] * pn
    fabs = abs(fn)
    ftx = fty = ftz = 0.0
    tx = ty = tz = 0.0
    if cp[MU_S] > 0.0 or cp[MU_R] > 0.0:
        ux, uy, uz, crx, cry, crz = _relative(i, j, ai, aj, nx, ny, nz, v, w)
        if cp[MU_S] > 0.0:
            un = ux * nx + uy * ny + uz * nz
            ftx, fty, ftz = _spring(
                xt,
                s,
                nx,
                ny,
                nz,
                ux - un * nx,
                uy - un * ny,
                uz - un * nz,
                px - pn * nx,
                py - pn * ny,
                pz - pn * nz,
                cp[K_T],
                cp[GAMMA_T],
                cp[MU_S] * fabs,
                dt,
            )
        if cp[MU_R] > 0.0:
            # v_r = -l n x (w_i - w_j) = l ((w_i x n) - (w_j x n))
            lever = 2.0 * r[i] * r[j] / rs
            frx, fry, frz = _spring(
                xr,
                s,
                nx,
                ny,
                nz,
                lever * crx,
                lever * cry,
                lever * crz,
                lever * qrx,
                lever * qry,
                lever * qrz,
                cp[K_R],
                cp[GAMMA_R],
                cp[MU_R] * fabs,
                dt,
            )
            tx = lever * (ny * frz - nz * fry)
            ty = lever * (nz * frx - nx * frz)
            tz = lever * (nx * fry - ny * frx)
    ftot = fn - cp[F_MAX]
    fx = ftot * nx + ftx
    fy = ftot * ny + fty
    fz = ftot * nz + ftz
    f[i, 0] += fx
    f[i, 1] += fy
    f[i, 2] += fz
    f[j, 0] -= fx
    f[j, 1] -= fy
    f[j, 2] -= fz
    # Sliding torques: contact point of i at -a_i n, of j at +a_j n: T = -a (n x F_t) on both.
    qx = ny * ftz - nz * fty
    qy = nz * ftx - nx * ftz
    qz = nx * fty - ny * ftx
    tq[i, 0] += tx - ai * qx
    tq[i, 1] += ty - ai * qy
    tq[i, 2] += tz - ai * qz
    tq[j, 0] += -tx - aj * qx
    tq[j, 1] += -ty - aj * qy
    tq[j, 2] += -tz - aj * qz
    return delta / min(r[i], r[j])


@njit(cache=True, inline="always")
def wall_contact(i, x, r, kind, geo):
    """Distance from the centre of i to the nearest point of a wall and the unit normal.

    Returns (distance, nx, ny, nz) with n pointing from the wall point to the centre.
    """
    px, py, pz = x[i, 0], x[i, 1], x[i, 2]
    if kind == PLANE:
        nx, ny, nz = geo[3], geo[4], geo[5]
        return (px - geo[0]) * nx + (py - geo[1]) * ny + (pz - geo[2]) * nz, nx, ny, nz
    rho = math.sqrt(px * px + py * py)
    radius = geo[0]
    ex, ey = (px / rho, py / rho) if rho > 0.0 else (1.0, 0.0)
    if kind == CASING:
        return radius - rho, -ex, -ey, 0.0
    # Pedestal: nearest point of the solid cylinder (top face, rim edge or side).
    if rho <= radius:
        if pz >= 0.0 or pz > rho - radius:
            return pz, 0.0, 0.0, 1.0  # above the top face, or inside nearer to it
        return rho - radius, ex, ey, 0.0  # inside, nearer to the side
    if pz < 0.0:
        return rho - radius, ex, ey, 0.0
    out = rho - radius
    dist = math.sqrt(out * out + pz * pz)
    return dist, ex * out / dist, ey * out / dist, pz / dist


@njit(cache=True, inline="always")
def _wall_relative(i, a, nx, ny, nz, v, w):
    """Contact velocity v_i - a (w_i x n) against a resting wall, and w_i x n."""
    cx = w[i, 1] * nz - w[i, 2] * ny
    cy = w[i, 2] * nx - w[i, 0] * nz
    cz = w[i, 0] * ny - w[i, 1] * nx
    return v[i, 0] - a * cx, v[i, 1] - a * cy, v[i, 2] - a * cz, cx, cy, cz


@njit(cache=True, inline="always")
def wall_force(i, wall, x, v, w, vp, wp, r, kind, geo, mu, hxt, hxr, cp, dt, f, tq):
    """Add the force of wall `wall` on particle i; springs in hxt[i, wall], hxr[i, wall].

    Velocities as in pair_force. Returns delta / r_i (0 when not touching).
    """
    dist, nx, ny, nz = wall_contact(i, x, r, kind[wall], geo[wall])
    delta = r[i] - dist
    ht = hxt[i]
    hr = hxr[i]
    if delta <= 0.0:
        _clear(ht, wall)
        _clear(hr, wall)
        return 0.0
    a = dist
    px, py, pz, qx, qy, qz = _wall_relative(i, a, nx, ny, nz, vp, wp)
    pn = px * nx + py * ny + pz * nz
    fn = cp[K] * delta - cp[GAMMA] * pn
    fabs = abs(fn)
    ftx = fty = ftz = 0.0
    tx = ty = tz = 0.0
    if mu[wall, 0] > 0.0 or mu[wall, 1] > 0.0:
        ux, uy, uz, cx, cy, cz = _wall_relative(i, a, nx, ny, nz, v, w)
        if mu[wall, 0] > 0.0:
            un = ux * nx + uy * ny + uz * nz
            ftx, fty, ftz = _spring(
                ht,
                wall,
                nx,
                ny,
                nz,
                ux - un * nx,
                uy - un * ny,
                uz - un * nz,
                px - pn * nx,
                py - pn * ny,
                pz - pn * nz,
                cp[K_T],
                cp[GAMMA_T],
                mu[wall, 0] * fabs,
                dt,
            )
        if mu[wall, 1] > 0.0:
            lever = r[i]
            frx, fry, frz = _spring(
                hr,
                wall,
                nx,
                ny,
                nz,
                lever * cx,
                lever * cy,
                lever * cz,
                lever * qx,
                lever * qy,
                lever * qz,
                cp[K_R],
                cp[GAMMA_R],
                mu[wall, 1] * fabs,
                dt,
            )
            tx = lever * (ny * frz - nz * fry)
            ty = lever * (nz * frx - nx * frz)
            tz = lever * (nx * fry - ny * frx)
    f[i, 0] += fn * nx + ftx
    f[i, 1] += fn * ny + fty
    f[i, 2] += fn * nz + ftz
    tq[i, 0] += tx - a * (ny * ftz - nz * fty)
    tq[i, 1] += ty - a * (nz * ftx - nx * ftz)
    tq[i, 2] += tz - a * (nx * fty - ny * ftx)
    return delta / r[i]


@njit(cache=True)
def evaluate_pairs(xi, xj, vi, vj, wi, wj, ri, rj, xt, xr, cp, dt):
    """Evaluate P independent pairs (arrays of shape (P, 3) / (P,)); for tests and tools.

    One velocity serves springs and dashpots (vp = v), as between steps.

    Returns (force on i, torque on i, torque on j) as (P, 3) arrays; xt, xr are updated in place.
    """
    n = xi.shape[0]
    x = np.empty((2, 3))
    v = np.empty((2, 3))
    w = np.empty((2, 3))
    r = np.empty(2)
    f = np.empty((2, 3))
    tq = np.empty((2, 3))
    force = np.empty((n, 3))
    ti = np.empty((n, 3))
    tj = np.empty((n, 3))
    for p in range(n):
        x[0], x[1], v[0], v[1], w[0], w[1] = xi[p], xj[p], vi[p], vj[p], wi[p], wj[p]
        r[0], r[1] = ri[p], rj[p]
        f[:] = 0.0
        tq[:] = 0.0
        pair_force(0, 1, p, x, v, w, v, w, r, xt, xr, cp, dt, f, tq)
        force[p], ti[p], tj[p] = f[0], tq[0], tq[1]
    return force, ti, tj
