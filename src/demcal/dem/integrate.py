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

from demcal.dem.contact import consts, pair_law, wall_contact, wall_law
from demcal.dem.model import GAP, K_R, K_T, K
from demcal.dem.walls import CASING, PEDESTAL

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
def pair_rows(lo, hi, offsets, nbr, x, v, w, vp, wp, r, xt, xr, cp, dt, f, tq, sf, st):
    """Pair forces of list rows lo..hi into f, tq; returns (largest overlap ratio, highest
    particle index spilled). Forces on particles j >= hi go to the spill buffers sf, st instead
    (threads: each chunk owns the particles of its rows; serial: hi = N, nothing spills).

    Array access stays in this loop; the law is a function of tuples, so numba emits no
    reference counting per pair.
    """
    c = consts(cp)
    worst = 0.0
    spill = -1
    for i in range(lo, hi):
        xi, vi, wi, pi, qi, ri = (
            (x[i, 0], x[i, 1], x[i, 2]),
            (v[i, 0], v[i, 1], v[i, 2]),
            (w[i, 0], w[i, 1], w[i, 2]),
            (vp[i, 0], vp[i, 1], vp[i, 2]),
            (wp[i, 0], wp[i, 1], wp[i, 2]),
            r[i],
        )
        fx = fy = fz = tx = ty = tz = 0.0
        for s in range(offsets[i], offsets[i + 1]):
            j = nbr[s]
            dx = (xi[0] - x[j, 0], xi[1] - x[j, 1], xi[2] - x[j, 2])
            reach = ri + r[j] + c[GAP]
            if dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2] >= reach * reach:
                # Reads first: most listed pairs are apart and their springs already zero.
                if xt[s, 0] != 0.0 or xt[s, 1] != 0.0 or xt[s, 2] != 0.0:
                    xt[s, 0] = xt[s, 1] = xt[s, 2] = 0.0
                if xr[s, 0] != 0.0 or xr[s, 1] != 0.0 or xr[s, 2] != 0.0:
                    xr[s, 0] = xr[s, 1] = xr[s, 2] = 0.0
                continue
            _, force, ti, tj, ht, hr, ratio = pair_law(
                dx,
                ri,
                r[j],
                vi,
                (v[j, 0], v[j, 1], v[j, 2]),
                wi,
                (w[j, 0], w[j, 1], w[j, 2]),
                pi,
                (vp[j, 0], vp[j, 1], vp[j, 2]),
                qi,
                (wp[j, 0], wp[j, 1], wp[j, 2]),
                (xt[s, 0], xt[s, 1], xt[s, 2]),
                (xr[s, 0], xr[s, 1], xr[s, 2]),
                c,
                dt,
            )
            for k in range(3):
                xt[s, k] = ht[k]
                xr[s, k] = hr[k]
            if j < hi:
                for k in range(3):
                    f[j, k] -= force[k]
                    tq[j, k] += tj[k]
            else:
                spill = max(spill, j)
                for k in range(3):
                    sf[j, k] -= force[k]
                    st[j, k] += tj[k]
            fx += force[0]
            fy += force[1]
            fz += force[2]
            tx += ti[0]
            ty += ti[1]
            tz += ti[2]
            worst = max(worst, ratio)
        f[i, 0] += fx
        f[i, 1] += fy
        f[i, 2] += fz
        tq[i, 0] += tx
        tq[i, 1] += ty
        tq[i, 2] += tz
    return worst, spill


@njit(cache=True, inline="always")
def _surely_apart(px, py, pz, ri, kind, radius):
    """Cheap test that a particle cannot touch a pedestal (centre at least r above the top face)
    or the casing (centre at least r inside), before the square roots of wall_contact."""
    if kind == PEDESTAL:
        return pz >= ri
    if kind == CASING:
        inner = radius - ri
        return inner > 0.0 and px * px + py * py <= inner * inner
    return False


@njit(cache=True)
def body_and_walls(lo, hi, x, v, w, vp, wp, r, m, g, ext, kind, geo, mu, wxt, wxr, cp, dt, f, tq):
    """Gravity, external forces and wall contacts of particles lo..hi; largest overlap ratio."""
    c = consts(cp)
    worst = 0.0
    for i in range(lo, hi):
        for k in range(3):
            f[i, k] += m[i] * g[k] + ext[i, k]
        for wall in range(kind.shape[0]):
            if _surely_apart(x[i, 0], x[i, 1], x[i, 2], r[i], kind[wall], geo[wall, 0]):
                for k in range(3):
                    if wxt[i, wall, k] != 0.0:  # read first: most walls are not touched
                        wxt[i, wall, k] = 0.0
                    if wxr[i, wall, k] != 0.0:
                        wxr[i, wall, k] = 0.0
                continue
            dist, n = wall_contact(
                x[i, 0],
                x[i, 1],
                x[i, 2],
                kind[wall],
                geo[wall, 0],
                geo[wall, 1],
                geo[wall, 2],
                geo[wall, 3],
                geo[wall, 4],
                geo[wall, 5],
            )
            if dist >= r[i]:
                for k in range(3):
                    if wxt[i, wall, k] != 0.0:  # read first: most walls are not touched
                        wxt[i, wall, k] = 0.0
                    if wxr[i, wall, k] != 0.0:
                        wxr[i, wall, k] = 0.0
                continue
            ht = (wxt[i, wall, 0], wxt[i, wall, 1], wxt[i, wall, 2])
            hr = (wxr[i, wall, 0], wxr[i, wall, 1], wxr[i, wall, 2])
            _, force, ti, ht, hr, ratio = wall_law(
                dist,
                n,
                r[i],
                (v[i, 0], v[i, 1], v[i, 2]),
                (w[i, 0], w[i, 1], w[i, 2]),
                (vp[i, 0], vp[i, 1], vp[i, 2]),
                (wp[i, 0], wp[i, 1], wp[i, 2]),
                ht,
                hr,
                c,
                mu[wall, 0],
                mu[wall, 1],
                dt,
            )
            for k in range(3):
                wxt[i, wall, k] = ht[k]
                wxr[i, wall, k] = hr[k]
                f[i, k] += force[k]
                tq[i, k] += ti[k]
            worst = max(worst, ratio)
    return worst


@njit(cache=True)
def forces_serial(
    x, v, w, vp, wp, r, m, g, ext, offsets, nbr, xt, xr, cp, kind, geo, mu, wxt, wxr, dt, f, tq
):
    """All forces and torques; dt advances the springs (0 re-evaluates). Returns worst overlap."""
    f[:] = 0.0
    tq[:] = 0.0
    n = x.shape[0]
    a, _ = pair_rows(0, n, offsets, nbr, x, v, w, vp, wp, r, xt, xr, cp, dt, f, tq, f, tq)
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
    fb,
    tb,
):
    """forces_serial over the chunks rows[c]..rows[c + 1], one per thread.

    Chunk c owns the forces of its particles; forces on later particles go to its spill buffers
    fb[c], tb[c] (zero outside the spilled range), which are added to the owners' forces in chunk
    order 0..c-1 and cleared again. Particles are in cell order, so spills stay near the chunk
    boundary and the buffers cost little traffic.
    """
    n_chunks = rows.shape[0] - 1
    worst = np.zeros(2 * n_chunks)
    spill = np.empty(n_chunks, dtype=np.int64)
    for c in prange(n_chunks):
        lo, hi = rows[c], rows[c + 1]
        f[lo:hi] = 0.0
        tq[lo:hi] = 0.0
        worst[c], spill[c] = pair_rows(
            lo, hi, offsets, nbr, x, v, w, vp, wp, r, xt, xr, cp, dt, f, tq, fb[c], tb[c]
        )
    for c in prange(n_chunks):
        lo, hi = rows[c], rows[c + 1]
        for k in range(c):
            for i in range(lo, min(hi, spill[k] + 1)):
                for a in range(3):
                    f[i, a] += fb[k, i, a]
                    tq[i, a] += tb[k, i, a]
                    fb[k, i, a] = 0.0
                    tb[k, i, a] = 0.0
        worst[n_chunks + c] = body_and_walls(
            lo, hi, x, v, w, vp, wp, r, m, g, ext, kind, geo, mu, wxt, wxr, cp, dt, f, tq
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
def _kick_drift_chunks(rows, x, v, w, vp, wp, f, tq, inv_m, inv_i, x0, dt):
    n_chunks = rows.shape[0] - 1
    md = np.zeros(n_chunks)
    for c in prange(n_chunks):
        md[c] = kick_drift(rows[c], rows[c + 1], x, v, w, vp, wp, f, tq, inv_m, inv_i, x0, dt)
    return md.max()


@njit(cache=True, parallel=True)
def _final_kick_chunks(rows, x, v, w, f, tq, inv_m, inv_i, dt):
    n_chunks = rows.shape[0] - 1
    bad = np.empty(n_chunks, dtype=np.int64)
    for c in prange(n_chunks):
        bad[c] = final_kick(rows[c], rows[c + 1], x, v, w, f, tq, inv_m, inv_i, dt)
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
    fb,
    tb,
):
    """run_serial over fixed chunks with numba threads (same returns)."""
    for s in range(n_steps):
        if not pending:
            if _kick_drift_chunks(rows, x, v, w, vp, wp, f, tq, inv_m, inv_i, x0, dt) > half_skin2:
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
            fb,
            tb,
        )
        bad = _final_kick_chunks(rows, x, v, w, f, tq, inv_m, inv_i, dt)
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
            dist, _ = wall_contact(
                x[i, 0],
                x[i, 1],
                x[i, 2],
                kind[wall],
                geo[wall, 0],
                geo[wall, 1],
                geo[wall, 2],
                geo[wall, 3],
                geo[wall, 4],
                geo[wall, 5],
            )
            delta = r[i] - dist
            if delta > 0.0:
                e_ela += 0.5 * (
                    cp[K] * delta**2
                    + cp[K_T] * (wxt[i, wall] ** 2).sum()
                    + cp[K_R] * (wxr[i, wall] ** 2).sum()
                )
    return e_kin, e_rot, e_ela, e_pot
