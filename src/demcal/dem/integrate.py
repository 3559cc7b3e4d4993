"""Velocity Verlet time loop (translation and rotation) and energies, as numba kernels.

One step:  v += dt/2 F/m, w += dt/2 T/I;  x += dt v;  forces F(x, v_half), T;  v += dt/2 F/m,
w += dt/2 T/I. Springs advance with the half-step velocities, whose integral is exactly the
displacement x(t + dt) - x(t) (the scheme of MercuryDPM and LAMMPS granular); dashpots use the
velocities predicted at the force time, vp = v_half + dt/2 F(t)/m.

Two sweeps per step. `particle_pass` does everything that needs one particle only: the second
half kick of the previous step (with its non-finite check), the first half kick and the drift of
this step, the predicted velocities, the largest displacement since the neighbour build, the
force reset to gravity and external force, and the wall contacts. `pairs.pair_rows` then adds the
pair forces. The loops run many steps per call and return early when the neighbour list must be
rebuilt (some particle moved more than half the skin; the step is then finished after the
rebuild: its drift and wall forces are done, the pair forces are due) or on a blow-up.

Threaded variants split the particles (rows of the half list) into a fixed number of chunks (the
`threads` setting), each writing its own spill buffer for forces on later chunks' particles;
buffers are added in chunk order, so results depend on the setting only, not on how many threads
actually run, and differ from serial only by round-off.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from demcal.dem.contact import consts, wall_contact, wall_law
from demcal.dem.model import K_R, K_T, K
from demcal.dem.pairs import pair_rows
from demcal.dem.walls import CASING, PEDESTAL

DONE, REBUILD, OVERLAP, NONFINITE = 0, 1, 2, 3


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


@njit(cache=True, inline="always")
def _walls_of(i, x, v, w, vp, wp, r, kind, geo, mu, wxt, wxr, c, dt, f, tq):
    """Wall contacts of particle i added to f[i], tq[i]; returns its largest overlap ratio."""
    worst = 0.0
    for wall in range(kind.shape[0]):
        px, py, pz, ri = x[i, 0], x[i, 1], x[i, 2], r[i]
        touching = False
        dist, n = 0.0, (0.0, 0.0, 1.0)
        if not _surely_apart(px, py, pz, ri, kind[wall], geo[wall, 0]):
            dist, n = wall_contact(
                px,
                py,
                pz,
                kind[wall],
                geo[wall, 0],
                geo[wall, 1],
                geo[wall, 2],
                geo[wall, 3],
                geo[wall, 4],
                geo[wall, 5],
            )
            touching = dist < ri
        if not touching:
            for k in range(3):
                if wxt[i, wall, k] != 0.0:  # read first: most walls are not touched
                    wxt[i, wall, k] = 0.0
                if wxr[i, wall, k] != 0.0:
                    wxr[i, wall, k] = 0.0
            continue
        _, force, ti, ht, hr, ratio = wall_law(
            dist,
            n,
            ri,
            (v[i, 0], v[i, 1], v[i, 2]),
            (w[i, 0], w[i, 1], w[i, 2]),
            (vp[i, 0], vp[i, 1], vp[i, 2]),
            (wp[i, 0], wp[i, 1], wp[i, 2]),
            (wxt[i, wall, 0], wxt[i, wall, 1], wxt[i, wall, 2]),
            (wxr[i, wall, 0], wxr[i, wall, 1], wxr[i, wall, 2]),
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


@njit(cache=True, error_model="numpy")
def particle_pass(
    lo,
    hi,
    finish,
    start,
    x,
    v,
    w,
    vp,
    wp,
    f,
    tq,
    m,
    inv_m,
    inv_i,
    g,
    ext,
    x0,
    r,
    kind,
    geo,
    mu,
    wxt,
    wxr,
    cp,
    dt,
):
    """One sweep over particles lo..hi.

    finish: second half kick of the step whose forces f, tq are done; start: first half kick
    and drift of the next step, with the predicted velocities vp = v + dt/2 F/m (wp alike).
    Then f = m g + ext, tq = 0 and the wall contacts at the new positions (springs advance by
    dt; dt = 0 re-evaluates). Returns (largest squared displacement since the neighbour build,
    largest wall overlap ratio, first particle with a non-finite state after `finish` or -1).
    """
    c = consts(cp)
    h = 0.5 * dt
    md = 0.0
    worst = 0.0
    bad = -1
    for i in range(lo, hi):
        im, ii = inv_m[i], inv_i[i]
        if finish:
            s = 0.0
            for k in range(3):
                v[i, k] += h * f[i, k] * im
                w[i, k] += h * tq[i, k] * ii
                s += x[i, k] + v[i, k] + w[i, k]
            if bad < 0 and not math.isfinite(s):
                bad = i
        if start:
            d2 = 0.0
            for k in range(3):
                dv = h * f[i, k] * im
                dw = h * tq[i, k] * ii
                v[i, k] += dv
                w[i, k] += dw
                vp[i, k] = v[i, k] + dv
                wp[i, k] = w[i, k] + dw
                x[i, k] += dt * v[i, k]
                d2 += (x[i, k] - x0[i, k]) ** 2
            md = max(md, d2)
        for k in range(3):
            f[i, k] = m[i] * g[k] + ext[i, k]
            tq[i, k] = 0.0
        worst = max(worst, _walls_of(i, x, v, w, vp, wp, r, kind, geo, mu, wxt, wxr, c, dt, f, tq))
    return md, worst, bad


@njit(cache=True, error_model="numpy")
def final_kick(lo, hi, x, v, w, f, tq, inv_m, inv_i, dt):
    """Second half kick alone (the end of a run); returns the first particle with a non-finite
    state, or -1."""
    h = 0.5 * dt
    bad = -1
    for i in range(lo, hi):
        s = 0.0
        for k in range(3):
            v[i, k] += h * f[i, k] * inv_m[i]
            w[i, k] += h * tq[i, k] * inv_i[i]
            s += x[i, k] + v[i, k] + w[i, k]
        if bad < 0 and not math.isfinite(s):
            bad = i
    return bad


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
    live,
    cp,
    kind,
    geo,
    mu,
    wxt,
    wxr,
    dt,
    max_ratio,
    wall_worst,
):
    """Up to n_steps steps from between steps (pending False: v, w, f, tq of the last step)
    or from a step whose drift and wall forces are done (pending True; wall_worst = their
    largest overlap ratio).

    Returns (steps completed, code, value, wall_worst): code DONE, REBUILD (the next step's
    drift and walls done; wall_worst for the next call), OVERLAP (value = overlap ratio) or
    NONFINITE (value = particle index).
    """
    n = x.shape[0]
    if not pending:
        md, wall_worst, _ = particle_pass(
            0,
            n,
            False,
            True,
            x,
            v,
            w,
            vp,
            wp,
            f,
            tq,
            m,
            inv_m,
            inv_i,
            g,
            ext,
            x0,
            r,
            kind,
            geo,
            mu,
            wxt,
            wxr,
            cp,
            dt,
        )
        if md > half_skin2:
            return 0, REBUILD, 0.0, wall_worst
    for s in range(n_steps):
        worst, _ = pair_rows(
            0, n, offsets, nbr, x, v, w, vp, wp, r, xt, xr, live, cp, dt, f, tq, f, tq
        )
        worst = max(worst, wall_worst)
        if worst > max_ratio or not math.isfinite(worst):
            final_kick(0, n, x, v, w, f, tq, inv_m, inv_i, dt)
            return s + 1, OVERLAP, worst, 0.0
        if s == n_steps - 1:
            bad = final_kick(0, n, x, v, w, f, tq, inv_m, inv_i, dt)
            if bad >= 0:
                return s + 1, NONFINITE, float(bad), 0.0
            break
        md, wall_worst, bad = particle_pass(
            0,
            n,
            True,
            True,
            x,
            v,
            w,
            vp,
            wp,
            f,
            tq,
            m,
            inv_m,
            inv_i,
            g,
            ext,
            x0,
            r,
            kind,
            geo,
            mu,
            wxt,
            wxr,
            cp,
            dt,
        )
        if bad >= 0:  # the state is lost; the next step was started for the others
            return s + 1, NONFINITE, float(bad), 0.0
        if md > half_skin2:
            return s + 1, REBUILD, 0.0, wall_worst
    return n_steps, DONE, 0.0, 0.0


@njit(cache=True)
def refresh_serial(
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
    offsets,
    nbr,
    xt,
    xr,
    live,
    cp,
    kind,
    geo,
    mu,
    wxt,
    wxr,
):
    """Forces and torques at the current state without advancing the springs (dt = 0), the
    velocities serving the dashpots (vp, wp are overwritten with them)."""
    vp[:] = v
    wp[:] = w
    n = x.shape[0]
    _, a, _ = particle_pass(
        0,
        n,
        False,
        False,
        x,
        v,
        w,
        vp,
        wp,
        f,
        tq,
        m,
        inv_m,
        inv_i,
        g,
        ext,
        x0,
        r,
        kind,
        geo,
        mu,
        wxt,
        wxr,
        cp,
        0.0,
    )
    b, _ = pair_rows(0, n, offsets, nbr, x, v, w, vp, wp, r, xt, xr, live, cp, 0.0, f, tq, f, tq)
    return max(a, b)


@njit(cache=True, parallel=True)
def _pass_chunks(
    rows,
    finish,
    start,
    x,
    v,
    w,
    vp,
    wp,
    f,
    tq,
    m,
    inv_m,
    inv_i,
    g,
    ext,
    x0,
    r,
    kind,
    geo,
    mu,
    wxt,
    wxr,
    cp,
    dt,
):
    n_chunks = rows.shape[0] - 1
    md = np.zeros(n_chunks)
    worst = np.zeros(n_chunks)
    bad = np.empty(n_chunks, dtype=np.int64)
    for c in prange(n_chunks):
        md[c], worst[c], bad[c] = particle_pass(
            rows[c],
            rows[c + 1],
            finish,
            start,
            x,
            v,
            w,
            vp,
            wp,
            f,
            tq,
            m,
            inv_m,
            inv_i,
            g,
            ext,
            x0,
            r,
            kind,
            geo,
            mu,
            wxt,
            wxr,
            cp,
            dt,
        )
    first = -1
    for c in range(n_chunks):
        if bad[c] >= 0:
            first = bad[c]
            break
    return md.max(), worst.max(), first


@njit(cache=True, parallel=True)
def _pairs_chunks(rows, offsets, nbr, x, v, w, vp, wp, r, xt, xr, live, cp, dt, f, tq, fb, tb):
    """pair_rows over the chunks rows[c]..rows[c + 1], one per thread, then the spills.

    Chunk c owns the forces of its particles; forces on later particles go to its spill buffers
    fb[c], tb[c] (zero outside the spilled range), which are added to the owners' forces in chunk
    order 0..c-1 and cleared again. Particles are in cell order, so spills stay near the chunk
    boundary and the buffers cost little traffic.
    """
    n_chunks = rows.shape[0] - 1
    worst = np.zeros(n_chunks)
    spill = np.empty(n_chunks, dtype=np.int64)
    for c in prange(n_chunks):
        worst[c], spill[c] = pair_rows(
            rows[c],
            rows[c + 1],
            offsets,
            nbr,
            x,
            v,
            w,
            vp,
            wp,
            r,
            xt,
            xr,
            live,
            cp,
            dt,
            f,
            tq,
            fb[c],
            tb[c],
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
    return worst.max()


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
    live,
    cp,
    kind,
    geo,
    mu,
    wxt,
    wxr,
    dt,
    max_ratio,
    wall_worst,
    rows,
    fb,
    tb,
):
    """run_serial over fixed chunks with numba threads (same returns)."""
    if not pending:
        md, wall_worst, _ = _pass_chunks(
            rows,
            False,
            True,
            x,
            v,
            w,
            vp,
            wp,
            f,
            tq,
            m,
            inv_m,
            inv_i,
            g,
            ext,
            x0,
            r,
            kind,
            geo,
            mu,
            wxt,
            wxr,
            cp,
            dt,
        )
        if md > half_skin2:
            return 0, REBUILD, 0.0, wall_worst
    for s in range(n_steps):
        worst = _pairs_chunks(
            rows, offsets, nbr, x, v, w, vp, wp, r, xt, xr, live, cp, dt, f, tq, fb, tb
        )
        worst = max(worst, wall_worst)
        if worst > max_ratio or not math.isfinite(worst):
            _final_kick_chunks(rows, x, v, w, f, tq, inv_m, inv_i, dt)
            return s + 1, OVERLAP, worst, 0.0
        if s == n_steps - 1:
            bad = _final_kick_chunks(rows, x, v, w, f, tq, inv_m, inv_i, dt)
            if bad >= 0:
                return s + 1, NONFINITE, float(bad), 0.0
            break
        md, wall_worst, bad = _pass_chunks(
            rows,
            True,
            True,
            x,
            v,
            w,
            vp,
            wp,
            f,
            tq,
            m,
            inv_m,
            inv_i,
            g,
            ext,
            x0,
            r,
            kind,
            geo,
            mu,
            wxt,
            wxr,
            cp,
            dt,
        )
        if bad >= 0:
            return s + 1, NONFINITE, float(bad), 0.0
        if md > half_skin2:
            return s + 1, REBUILD, 0.0, wall_worst
    return n_steps, DONE, 0.0, 0.0


@njit(cache=True)
def refresh_chunked(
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
    offsets,
    nbr,
    xt,
    xr,
    live,
    cp,
    kind,
    geo,
    mu,
    wxt,
    wxr,
    rows,
    fb,
    tb,
):
    """refresh_serial over the chunks."""
    vp[:] = v
    wp[:] = w
    _, a, _ = _pass_chunks(
        rows,
        False,
        False,
        x,
        v,
        w,
        vp,
        wp,
        f,
        tq,
        m,
        inv_m,
        inv_i,
        g,
        ext,
        x0,
        r,
        kind,
        geo,
        mu,
        wxt,
        wxr,
        cp,
        0.0,
    )
    b = _pairs_chunks(rows, offsets, nbr, x, v, w, vp, wp, r, xt, xr, live, cp, 0.0, f, tq, fb, tb)
    return max(a, b)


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
