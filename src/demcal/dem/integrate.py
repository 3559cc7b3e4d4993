"""Velocity Verlet time loop (translation and rotation) and energies, as numba kernels.

One step:  v += dt/2 F/m, w += dt/2 T/I;  x += dt v;  forces F(x, v_half), T;  v += dt/2 F/m,
w += dt/2 T/I. Springs advance with the half-step velocities, whose integral is exactly the
displacement x(t + dt) - x(t) (the scheme of MercuryDPM and LAMMPS granular).

The loops run many steps per call and return early when the neighbour list must be rebuilt (some
particle moved more than half the skin; the step is then finished after the rebuild) or on a
blow-up. Threaded variants split pair rows into a fixed number of chunks (the `threads` setting),
each writing its own force buffer; buffers are summed in chunk order, so results depend on the
setting only, not on how many threads actually run, and differ from serial only by round-off.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from demcal.dem.contact import pair_force, wall_contact, wall_force
from demcal.dem.model import K_R, K_T, K

DONE, REBUILD, OVERLAP, NONFINITE = 0, 1, 2, 3


@njit(cache=True)
def kick_drift(lo, hi, x, v, w, vp, wp, f, tq, inv_m, inv_i, x0, dt):
    """First half kick and drift of particles lo..hi, and the velocities predicted at the end of
    the step for the dashpots (vp = v_half + dt/2 F/m); returns the largest squared displacement
    since the last neighbour build."""
    h = 0.5 * dt
    md = 0.0
    for i in range(lo, hi):
        d2 = 0.0
        for c in range(3):
            dv = h * f[i, c] * inv_m[i]
            dw = h * tq[i, c] * inv_i[i]
            v[i, c] += dv
            w[i, c] += dw
            vp[i, c] = v[i, c] + dv
            wp[i, c] = w[i, c] + dw
            x[i, c] += dt * v[i, c]
            d2 += (x[i, c] - x0[i, c]) ** 2
        md = max(md, d2)
    return md


@njit(cache=True)
def final_kick(lo, hi, x, v, w, f, tq, inv_m, inv_i, dt):
    """Second half kick; returns the first particle with a non-finite state, or -1."""
    h = 0.5 * dt
    bad = -1
    for i in range(lo, hi):
        s = 0.0
        for c in range(3):
            v[i, c] += h * f[i, c] * inv_m[i]
            w[i, c] += h * tq[i, c] * inv_i[i]
            s += x[i, c] + v[i, c] + w[i, c]
        if bad < 0 and not math.isfinite(s):
            bad = i
    return bad


@njit(cache=True)
def pair_rows(lo, hi, offsets, nbr, x, v, w, vp, wp, r, xt, xr, cp, dt, f, tq):
    """Pair forces of list rows lo..hi into f, tq; returns the largest overlap ratio."""
    worst = 0.0
    for i in range(lo, hi):
        for s in range(offsets[i], offsets[i + 1]):
            worst = max(worst, pair_force(i, nbr[s], s, x, v, w, vp, wp, r, xt, xr, cp, dt, f, tq))
    return worst


@njit(cache=True)
def body_and_walls(lo, hi, x, v, w, vp, wp, r, m, g, ext, kind, geo, mu, wxt, wxr, cp, dt, f, tq):
    """Gravity, external forces and wall contacts of particles lo..hi; largest overlap ratio."""
    worst = 0.0
    for i in range(lo, hi):
        for c in range(3):
            f[i, c] += m[i] * g[c] + ext[i, c]
        for wall in range(kind.shape[0]):
            worst = max(
                worst,
                wall_force(i, wall, x, v, w, vp, wp, r, kind, geo, mu, wxt, wxr, cp, dt, f, tq),
            )
    return worst


@njit(cache=True)
def forces_serial(
    x, v, w, vp, wp, r, m, g, ext, offsets, nbr, xt, xr, cp, kind, geo, mu, wxt, wxr, dt, f, tq
):
    """All forces and torques; dt advances the springs (0 re-evaluates). Returns worst overlap."""
    f[:] = 0.0
    tq[:] = 0.0
    n = x.shape[0]
    a = pair_rows(0, n, offsets, nbr, x, v, w, vp, wp, r, xt, xr, cp, dt, f, tq)
    b = body_and_walls(0, n, x, v, w, vp, wp, r, m, g, ext, kind, geo, mu, wxt, wxr, cp, dt, f, tq)
    return max(a, b)


@njit(cache=True, parallel=True)
def forces_chunked(
    x,
    v,
    w,
    vp,
    wp,
    r,
    m,
    g,
    ext,
    offsets,
    nbr,
    xt,
    xr,
    cp,
    kind,
    geo,
    mu,
    wxt,
    wxr,
    dt,
    f,
    tq,
    rows,
    parts,
    fb,
    tb,
):
    """forces_serial with pair rows split at `rows` into per-chunk buffers fb, tb (C, N, 3),
    summed in chunk order per particle range `parts`."""
    n_chunks = rows.shape[0] - 1
    worst = np.zeros(2 * n_chunks)
    for c in prange(n_chunks):
        fc = fb[c]
        tc = tb[c]
        fc[:] = 0.0
        tc[:] = 0.0
        worst[c] = pair_rows(
            rows[c], rows[c + 1], offsets, nbr, x, v, w, vp, wp, r, xt, xr, cp, dt, fc, tc
        )
    for c in prange(n_chunks):
        for i in range(parts[c], parts[c + 1]):
            for a in range(3):
                sf = 0.0
                st = 0.0
                for k in range(n_chunks):
                    sf += fb[k, i, a]
                    st += tb[k, i, a]
                f[i, a] = sf
                tq[i, a] = st
        worst[n_chunks + c] = body_and_walls(
            parts[c],
            parts[c + 1],
            x,
            v,
            w,
            vp,
            wp,
            r,
            m,
            g,
            ext,
            kind,
            geo,
            mu,
            wxt,
            wxr,
            cp,
            dt,
            f,
            tq,
        )
    return worst.max()


@njit(cache=True)
def run_serial(
    n_steps,
    pending,
    x,
    v,
    w,
    vp,
    wp,
    f,
    tq,
    r,
    m,
    inv_m,
    inv_i,
    g,
    ext,
    x0,
    half_skin2,
    offsets,
    nbr,
    xt,
    xr,
    cp,
    kind,
    geo,
    mu,
    wxt,
    wxr,
    dt,
    max_ratio,
):
    """Up to n_steps steps; `pending` = the first step's drift is done, forces are due.

    Returns (steps completed, code, value): code DONE, REBUILD (drift of the next step done),
    OVERLAP (value = overlap ratio) or NONFINITE (value = particle index).
    """
    n = x.shape[0]
    for s in range(n_steps):
        if not pending:
            if kick_drift(0, n, x, v, w, vp, wp, f, tq, inv_m, inv_i, x0, dt) > half_skin2:
                return s, REBUILD, 0.0
        pending = False
        worst = forces_serial(
            x,
            v,
            w,
            vp,
            wp,
            r,
            m,
            g,
            ext,
            offsets,
            nbr,
            xt,
            xr,
            cp,
            kind,
            geo,
            mu,
            wxt,
            wxr,
            dt,
            f,
            tq,
        )
        bad = final_kick(0, n, x, v, w, f, tq, inv_m, inv_i, dt)
        if bad >= 0:
            return s + 1, NONFINITE, float(bad)
        if worst > max_ratio or not math.isfinite(worst):
            return s + 1, OVERLAP, worst
    return n_steps, DONE, 0.0


@njit(cache=True, parallel=True)
def _kick_drift_chunks(parts, x, v, w, vp, wp, f, tq, inv_m, inv_i, x0, dt):
    n_chunks = parts.shape[0] - 1
    md = np.zeros(n_chunks)
    for c in prange(n_chunks):
        md[c] = kick_drift(parts[c], parts[c + 1], x, v, w, vp, wp, f, tq, inv_m, inv_i, x0, dt)
    return md.max()


@njit(cache=True, parallel=True)
def _final_kick_chunks(parts, x, v, w, f, tq, inv_m, inv_i, dt):
    n_chunks = parts.shape[0] - 1
    bad = np.empty(n_chunks, dtype=np.int64)
    for c in prange(n_chunks):
        bad[c] = final_kick(parts[c], parts[c + 1], x, v, w, f, tq, inv_m, inv_i, dt)
    for c in range(n_chunks):
        if bad[c] >= 0:
            return bad[c]
    return -1


@njit(cache=True)
def run_chunked(
    n_steps,
    pending,
    x,
    v,
    w,
    vp,
    wp,
    f,
    tq,
    r,
    m,
    inv_m,
    inv_i,
    g,
    ext,
    x0,
    half_skin2,
    offsets,
    nbr,
    xt,
    xr,
    cp,
    kind,
    geo,
    mu,
    wxt,
    wxr,
    dt,
    max_ratio,
    rows,
    parts,
    fb,
    tb,
):
    """run_serial over fixed chunks with numba threads (same returns)."""
    for s in range(n_steps):
        if not pending:
            if _kick_drift_chunks(parts, x, v, w, vp, wp, f, tq, inv_m, inv_i, x0, dt) > half_skin2:
                return s, REBUILD, 0.0
        pending = False
        worst = forces_chunked(
            x,
            v,
            w,
            vp,
            wp,
            r,
            m,
            g,
            ext,
            offsets,
            nbr,
            xt,
            xr,
            cp,
            kind,
            geo,
            mu,
            wxt,
            wxr,
            dt,
            f,
            tq,
            rows,
            parts,
            fb,
            tb,
        )
        bad = _final_kick_chunks(parts, x, v, w, f, tq, inv_m, inv_i, dt)
        if bad >= 0:
            return s + 1, NONFINITE, float(bad)
        if worst > max_ratio or not math.isfinite(worst):
            return s + 1, OVERLAP, worst
    return n_steps, DONE, 0.0


@njit(cache=True)
def energies(x, v, w, r, m, inertia, g, offsets, nbr, xt, xr, cp, kind, geo, wxt, wxr):
    """(E_kin, E_rot, E_ela, E_pot): sum m v^2/2, sum I w^2/2,
    sum over contacts k delta^2/2 + k_t |xi_t|^2/2 + k_r |xi_r|^2/2, and -sum m g.x
    (= sum m |g| z for gravity along -z, z from the pedestal top)."""
    e_kin = e_rot = e_ela = e_pot = 0.0
    n = x.shape[0]
    for i in range(n):
        vv = ww = gx = 0.0
        for c in range(3):
            vv += v[i, c] ** 2
            ww += w[i, c] ** 2
            gx += g[c] * x[i, c]
        e_kin += 0.5 * m[i] * vv
        e_rot += 0.5 * inertia[i] * ww
        e_pot -= m[i] * gx
        for s in range(offsets[i], offsets[i + 1]):
            j = nbr[s]
            d = math.sqrt(
                (x[i, 0] - x[j, 0]) ** 2 + (x[i, 1] - x[j, 1]) ** 2 + (x[i, 2] - x[j, 2]) ** 2
            )
            delta = r[i] + r[j] - d
            if delta > 0.0:
                e_ela += 0.5 * (
                    cp[K] * delta**2 + cp[K_T] * (xt[s] ** 2).sum() + cp[K_R] * (xr[s] ** 2).sum()
                )
        for wall in range(kind.shape[0]):
            delta = r[i] - wall_contact(i, x, r, kind[wall], geo[wall])[0]
            if delta > 0.0:
                e_ela += 0.5 * (
                    cp[K] * delta**2
                    + cp[K_T] * (wxt[i, wall] ** 2).sum()
                    + cp[K_R] * (wxr[i, wall] ** 2).sum()
                )
    return e_kin, e_rot, e_ela, e_pot
