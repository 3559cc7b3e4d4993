"""The contact law as pure functions of 3-tuples (no arrays: no reference counting in loops):
the wall contacts, and `evaluate_pairs` (tests, tools) over the engine's pair kernel. The pair
law itself is evaluated in blocks by `demcal.dem.pairs`.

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
`consts` is the tuple of ContactModel.packed() (slots named in demcal.dem.model).

The Hertz law (`demcal.dem.hertz`, docs/contact_laws.md) has its wall law `hertz_wall_law`, its
contact energy `hertz_energy` and `evaluate_hertz_pairs` here; it reads HertzModel.packed()
as an array.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from demcal.dem.hertz import hertz_rows
from demcal.dem.model import GAMMA, GAMMA_R, GAMMA_T, H_DAMP, H_GEFF, H_YEFF, K_R, K_T, K
from demcal.dem.pairs import pair_rows
from demcal.dem.walls import CASING, DRUM, PLANE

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
    hn = _dot(h, n)
    if hn != 0.0:  # else h is in the plane already and the rescaling would be exactly 1
        len2 = _dot(h, h)
        h = _axpy(-hn, n, h)
        p2 = _dot(h, h)
        scale = math.sqrt(len2 / p2) if p2 > 0.0 else 0.0
        h = (h[0] * scale, h[1] * scale, h[2] * scale)
    h = _axpy(dt, u, h)
    f = (-kk * h[0] - gg * p[0], -kk * h[1] - gg * p[1], -kk * h[2] - gg * p[2])
    f2 = _dot(f, f)
    if f2 > cap * cap:
        c = cap / math.sqrt(f2)
        f = (f[0] * c, f[1] * c, f[2] * c)
        inv = 1.0 / kk
        h = (-(f[0] + gg * p[0]) * inv, -(f[1] + gg * p[1]) * inv, -(f[2] + gg * p[2]) * inv)
    return f, h


@njit(cache=True, inline="always")
def wall_contact(px, py, pz, kind, g0, g1, g2, g3, g4, g5):
    """Distance from the centre (px, py, pz) to the nearest point of a wall, and the unit
    normal n from that point to the centre. Plane: point (g0, g1, g2), normal (g3, g4, g5);
    pedestal / casing: radius g0; drum: radius g0, axis parallel to y through (x, z) = (g1, g2)."""
    if kind == PLANE:
        return (px - g0) * g3 + (py - g1) * g4 + (pz - g2) * g5, (g3, g4, g5)
    if kind == DRUM:
        sx, sz = px - g1, pz - g2
        rho = math.sqrt(sx * sx + sz * sz)
        ex, ez = (sx / rho, sz / rho) if rho > 0.0 else (1.0, 0.0)
        return g0 - rho, (-ex, 0.0, -ez)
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
    """Particle against a resting wall at `dist` along n. Returns (touching, force, torque,
    new xi_t, new xi_r, delta / r)."""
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
def hertz_wall_law(dist, n, ri, mi, vi, wi, pi, qi, ht, hr, cp, mu_s, mu_r, dt):
    """The Hertz law (demcal.dem.hertz) of a particle against a resting wall at `dist` along n:
    R* = r_i, m* = m_i, lever arm dist, no cohesion. Returns (touching, force, torque, new
    shear, new rolling torque M, delta / r)."""
    delta = ri - dist
    if delta <= 0.0:
        return False, ZERO3, ZERO3, ZERO3, ZERO3, 0.0
    sqrtval = math.sqrt(ri * delta)
    k_t = 8.0 * cp[H_GEFF] * sqrtval
    cp_ = _cross(qi, n)
    pv = (pi[0] - dist * cp_[0], pi[1] - dist * cp_[1], pi[2] - dist * cp_[2])
    pn = _dot(pv, n)
    gamma_n = cp[H_DAMP] * math.sqrt(2.0 * cp[H_YEFF] * sqrtval * mi)
    fn = 4.0 / 3.0 * cp[H_YEFF] * sqrtval * delta - gamma_n * pn
    cap = abs(fn)
    ft = ZERO3
    torque = ZERO3
    if mu_s > 0.0:
        cu = _cross(wi, n)
        uv = (vi[0] - dist * cu[0], vi[1] - dist * cu[1], vi[2] - dist * cu[2])
        ht = _tangential(_axpy(dt, _tangential(uv, n), ht), n)
        h2 = _dot(ht, ht)
        if k_t * k_t * h2 > (mu_s * cap) ** 2:  # slip: no dashpot, shear = -F_t / k_t
            c = mu_s * cap / (k_t * math.sqrt(h2))
            ht = (ht[0] * c, ht[1] * c, ht[2] * c)
            ft = (-k_t * ht[0], -k_t * ht[1], -k_t * ht[2])
        else:
            gamma_t = cp[H_DAMP] * math.sqrt(k_t * mi)
            ft = _axpy(-gamma_t, _tangential(pv, n), (-k_t * ht[0], -k_t * ht[1], -k_t * ht[2]))
        q = _cross(n, ft)
        torque = (-dist * q[0], -dist * q[1], -dist * q[2])
    if mu_r > 0.0:
        hr = _axpy(k_t * ri * ri * dt, _tangential(wi, n), hr)
        m2 = _dot(hr, hr)
        cap_r = mu_r * ri * cap
        if m2 > cap_r * cap_r:
            c = cap_r / math.sqrt(m2)
            hr = (hr[0] * c, hr[1] * c, hr[2] * c)
        torque = (torque[0] - hr[0], torque[1] - hr[1], torque[2] - hr[2])
    return True, _axpy(fn, n, ft), torque, ht, hr, delta / ri


@njit(cache=True, inline="always")
def hertz_energy(delta, r_eff, ht2, hr2, cp):
    """Elastic energy of a Hertz contact (delta > 0) whose shear and rolling torque have the
    squared lengths ht2, hr2: 2/5 k_n delta^2 = 8/15 Y* sqrt(R*) delta^(5/2) (the integral of
    the Hertz force), k_t |shear|^2 / 2 and |M|^2 / (2 k_r) with k_t, k_r of the current
    overlap. The sjkr cohesion's work is not included."""
    sqrtval = math.sqrt(r_eff * delta)
    k_t = 8.0 * cp[H_GEFF] * sqrtval
    e = 8.0 / 15.0 * cp[H_YEFF] * sqrtval * delta * delta + 0.5 * k_t * ht2
    return e + 0.5 * hr2 / (k_t * r_eff * r_eff) if hr2 > 0.0 else e


@njit(cache=True, inline="always")
def consts(cp):
    """The packed model vector as a tuple (kept in registers by the kernels)."""
    return (cp[0], cp[1], cp[2], cp[3], cp[4], cp[5], cp[6], cp[7], cp[8], cp[9], cp[10])


def _pair_arrays(xi, xj, vi, vj, wi, wj, ri, rj, xt, xr):
    """The engine's flat arrays for P independent pairs: particle p against particle P + p."""
    n = xi.shape[0]
    state = [
        np.ascontiguousarray(np.concatenate(pair), dtype=np.float64)
        for pair in ((xi, xj), (vi, vj), (wi, wj), (ri, rj))
    ]
    offsets = np.concatenate([np.arange(n + 1), np.full(n, n)]).astype(np.int64)
    nbr = np.arange(n, 2 * n, dtype=np.int64)
    springs = [np.ascontiguousarray(h, dtype=np.float64) for h in (xt, xr)]
    return state, offsets, nbr, springs


def _evaluate(kernel, extra, xi, xj, vi, vj, wi, wj, ri, rj, xt, xr, cp, dt):
    (x, v, w, r), offsets, nbr, (springs_t, springs_r) = _pair_arrays(
        xi, xj, vi, vj, wi, wj, ri, rj, xt, xr
    )
    n = xi.shape[0]
    f = np.zeros((2 * n, 3))
    tq = np.zeros((2 * n, 3))
    flat_f, flat_tq = f.reshape(-1), tq.reshape(-1)
    kernel(
        0,
        2 * n,
        offsets,
        nbr,
        x.reshape(-1),
        v.reshape(-1),
        w.reshape(-1),
        v.reshape(-1).copy(),  # the dashpots' velocities: the same, in their own arrays
        w.reshape(-1).copy(),
        r,
        *extra,
        springs_t.reshape(-1),
        springs_r.reshape(-1),
        np.ones(n, dtype=np.uint8),
        np.asarray(cp, dtype=np.float64),
        dt,
        flat_f,
        flat_tq,
        flat_f,
        flat_tq,
    )
    xt[...] = springs_t
    xr[...] = springs_r
    return f[:n].copy(), tq[:n].copy(), tq[n:].copy()


def evaluate_pairs(xi, xj, vi, vj, wi, wj, ri, rj, xt, xr, cp, dt):
    """Evaluate P independent pairs (arrays of shape (P, 3) / (P,)) with the engine's pair
    kernel (`demcal.dem.pairs.pair_rows`); for tests and tools.

    One velocity serves springs and dashpots, as between steps. Returns (force on i, torque on
    i, torque on j) as (P, 3) arrays; xt, xr are updated in place.
    """
    return _evaluate(pair_rows, (), xi, xj, vi, vj, wi, wj, ri, rj, xt, xr, cp, dt)


def evaluate_hertz_pairs(xi, xj, vi, vj, wi, wj, ri, rj, mi, mj, xt, xr, cp, dt):
    """`evaluate_pairs` for the Hertz law (`demcal.dem.hertz.hertz_rows`; masses mi, mj of
    shape (P,), cp = HertzModel.packed()): xt holds the shear histories, xr the rolling
    torques M."""
    mass = np.ascontiguousarray(np.concatenate([mi, mj]), dtype=np.float64)
    return _evaluate(hertz_rows, (mass,), xi, xj, vi, vj, wi, wj, ri, rj, xt, xr, cp, dt)
