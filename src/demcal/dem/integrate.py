"""Velocity Verlet time loop (translation and rotation) and energies, as numba kernels.

One step:  v += dt/2 F/m, w += dt/2 T/I;  x += dt v;  forces F(x, v_half), T;  v += dt/2 F/m,
w += dt/2 T/I. Springs advance with the half-step velocities, whose integral is exactly the
displacement x(t + dt) - x(t) (the scheme of MercuryDPM and LAMMPS granular); dashpots use the
velocities predicted at the force time, vp = v_half + dt/2 F(t)/m.

Per step: `kick_pass` (the second half kick of the previous step with its non-finite check, the
first half kick and the drift of this step, the predicted velocities, the skin check, the force
reset to gravity and external force: one vectorised sweep), `wall_pass` (a cheap test per
particle, the wall law for the few near a wall) and `pairs.pair_rows` (the pair forces). The
loops run many steps per call and return early when the neighbour list must be rebuilt (some
particle moved more than half the skin; the step is then finished after the rebuild: its drift
and wall forces are done, the pair forces are due) or on a blow-up.

Threaded variants split the particles (rows of the half list) into a fixed number of chunks (the
`threads` setting), each writing its own spill buffer for forces on later chunks' particles;
buffers are added in chunk order, so results depend on the setting only, not on how many threads
actually run, and differ from serial only by round-off.

`law` (demcal.dem.model.LINEAR or HERTZ) selects the contact law per pass; `cp` is then the
packed vector of that law's model, and `m` (the masses) serves the Hertz law.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from demcal.dem.contact import consts, hertz_energy, hertz_wall_law, wall_contact, wall_law
from demcal.dem.hertz import hertz_rows
from demcal.dem.model import HERTZ, K_R, K_T, K
from demcal.dem.pairs import NoAliasCompiler, pair_rows
from demcal.dem.walls import CASING, DRUM, PEDESTAL

DONE, REBUILD, OVERLAP, NONFINITE = 0, 1, 2, 3
U1, U2, U3 = np.uint64(1), np.uint64(2), np.uint64(3)  # unsigned index arithmetic


@njit(cache=True, inline="always")
def _surely_apart(px, py, pz, ri, kind, g0, g1, g2):
    """Cheap test that a particle cannot touch a pedestal (centre at least r above the top face),
    the casing or the drum (centre at least r inside), before the square roots of wall_contact.
    g0, g1, g2: the first three numbers of the wall's geometry (radius, drum centre x, z)."""
    if kind == PEDESTAL:
        return pz >= ri
    if kind == CASING:
        inner = g0 - ri
        return inner > 0.0 and px * px + py * py <= inner * inner
    if kind == DRUM:
        inner = g0 - ri
        sx, sz = px - g1, pz - g2
        return inner > 0.0 and sx * sx + sz * sz <= inner * inner
    return False


@njit(cache=True, inline="always")
def _walls_of(i, px, py, pz, ri, mi, vi, wi, pi, qi, kind, geo, mu, wxt, wxr, law, cp, dt):
    """Wall contacts of particle i (mass mi) at (px, py, pz) with velocities vi, wi (half step)
    and pi, qi (predicted); wall springs flat at (i * W + wall) * 3. Returns (force, torque,
    largest overlap ratio)."""
    worst = 0.0
    fx = fy = fz = tx = ty = tz = 0.0
    n_walls = np.uint64(kind.shape[0])
    for wall in range(kind.shape[0]):
        b = (i * n_walls + np.uint64(wall)) * U3
        touching = False
        dist, n = 0.0, (0.0, 0.0, 1.0)
        if not _surely_apart(px, py, pz, ri, kind[wall], geo[wall, 0], geo[wall, 1], geo[wall, 2]):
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
                q = b + np.uint64(k)
                if wxt[q] != 0.0:  # read first: most walls are not touched
                    wxt[q] = 0.0
                if wxr[q] != 0.0:
                    wxr[q] = 0.0
            continue
        vr, wr, pr, qr = vi, wi, pi, qi
        if geo[wall, 6] != 0.0:
            # A turning wall (the drum, and the end walls that turn with it): the contact law
            # in its frame: subtract its rigid motion at the centre, Omega x (x_i - axis) with
            # Omega = (0, omega, 0), and Omega itself. Its velocity field is linear, so the
            # contact point sees v_rel = v_i + w_i x (-a n) - Omega x (contact - axis), and
            # the rolling velocity w_i - Omega (walls.Drum).
            om = geo[wall, 6]
            ux, uz = om * (pz - geo[wall, 8]), -om * (px - geo[wall, 7])
            vr = (vi[0] - ux, vi[1], vi[2] - uz)
            pr = (pi[0] - ux, pi[1], pi[2] - uz)
            wr = (wi[0], wi[1] - om, wi[2])
            qr = (qi[0], qi[1] - om, qi[2])
        ht = (wxt[b], wxt[b + U1], wxt[b + U2])
        hr = (wxr[b], wxr[b + U1], wxr[b + U2])
        if law == HERTZ:
            _, force, ti, ht, hr, ratio = hertz_wall_law(
                dist, n, ri, mi, vr, wr, pr, qr, ht, hr, cp, mu[wall, 0], mu[wall, 1], dt
            )
        else:
            _, force, ti, ht, hr, ratio = wall_law(
                dist, n, ri, vr, wr, pr, qr, ht, hr, consts(cp), mu[wall, 0], mu[wall, 1], dt
            )
        wxt[b], wxt[b + U1], wxt[b + U2] = ht
        wxr[b], wxr[b + U1], wxr[b + U2] = hr
        fx += force[0]
        fy += force[1]
        fz += force[2]
        tx += ti[0]
        ty += ti[1]
        tz += ti[2]
        worst = max(worst, ratio)
    return fx, fy, fz, tx, ty, tz, worst


@njit(cache=True, error_model="numpy", pipeline_class=NoAliasCompiler)
def kick_pass(lo, hi, finish, start, x, v, w, vp, wp, f, tq, body, im3, ii3, dt):
    """One sweep over the components of particles lo..hi (all flat (N, 3) arrays, elementwise:
    LLVM vectorises it). im3, ii3: 1/m and 1/I per component; body: m g + external force.

    finish: second half kick of the step whose forces f, tq are done; start: first half kick
    and drift of the next step, with the predicted velocities vp = v + dt/2 F/m (wp alike).
    Then f = body and tq = 0 (the walls and pairs add to them). Returns whether some state is
    non-finite after `finish` (an integer).
    """
    h = 0.5 * dt
    broken = 0
    for q in range(3 * lo, 3 * hi):
        fq, tq_q, im, ii = f[q], tq[q], im3[q], ii3[q]
        vq, wq = v[q], w[q]
        if finish:
            vq += h * fq * im
            wq += h * tq_q * ii
            broken |= np.int64(not math.isfinite(x[q] + vq + wq))
        if start:
            dv = h * fq * im
            dw = h * tq_q * ii
            vq += dv
            wq += dw
            vp[q] = vq + dv
            wp[q] = wq + dw
            x[q] += dt * vq
        v[q] = vq
        w[q] = wq
        f[q] = body[q]
        tq[q] = 0.0
    return broken


@njit(cache=True, error_model="numpy")
def wall_pass(
    lo, hi, x, x0, half_skin2, v, w, vp, wp, f, tq, r, m, kind, geo, mu, wxt, wxr, wlive, law, cp,
    dt,
):  # fmt: skip
    """Wall contacts of particles lo..hi added to f, tq (flat arrays; springs advance by dt,
    dt = 0 re-evaluates), and the skin check. Returns (largest wall overlap ratio, whether some
    particle moved more than half the skin from x0). Most particles are rejected by a test
    without square roots; wlive[i] != 0 marks particles whose wall springs may be non-zero
    (cleared once when the particle is surely apart from every wall)."""
    worst = 0.0
    moved = 0
    n_walls = kind.shape[0]
    for t in range(lo, hi):
        i = np.uint64(t)
        a, a1, a2 = U3 * i, U3 * i + U1, U3 * i + U2
        px, py, pz, ri = x[a], x[a1], x[a2], r[i]
        ex, ey, ez = px - x0[a], py - x0[a1], pz - x0[a2]
        moved |= np.int64(ex * ex + ey * ey + ez * ez > half_skin2)
        near = False
        for wall in range(n_walls):
            if not _surely_apart(
                px, py, pz, ri, kind[wall], geo[wall, 0], geo[wall, 1], geo[wall, 2]
            ):
                near = True
        if not near:
            if wlive[i] != 0:
                for q in range(3 * n_walls * t, 3 * n_walls * (t + 1)):
                    wxt[q] = 0.0
                    wxr[q] = 0.0
                wlive[i] = 0
            continue
        wlive[i] = 1
        fx, fy, fz, tx, ty, tz, ratio = _walls_of(
            i,
            px,
            py,
            pz,
            ri,
            m[i],
            (v[a], v[a1], v[a2]),
            (w[a], w[a1], w[a2]),
            (vp[a], vp[a1], vp[a2]),
            (wp[a], wp[a1], wp[a2]),
            kind,
            geo,
            mu,
            wxt,
            wxr,
            law,
            cp,
            dt,
        )
        f[a] += fx
        f[a1] += fy
        f[a2] += fz
        tq[a] += tx
        tq[a1] += ty
        tq[a2] += tz
        worst = max(worst, ratio)
    return worst, moved


@njit(cache=True, error_model="numpy")
def first_broken(lo, hi, x, v, w):
    """Index of the first particle in lo..hi with a non-finite position or velocity, or -1."""
    for t in range(lo, hi):
        i = np.uint64(t)
        total = 0.0
        for k in range(3):
            q = U3 * i + np.uint64(k)
            total += x[q] + v[q] + w[q]
        if not math.isfinite(total):
            return t
    return -1


@njit(cache=True, error_model="numpy")
def final_kick(lo, hi, x, v, w, f, tq, im3, ii3, dt):
    """Second half kick alone (the end of a run; flat arrays as kick_pass); returns the first
    particle with a non-finite state, or -1."""
    h = 0.5 * dt
    broken = 0
    for q in range(3 * lo, 3 * hi):
        v[q] += h * f[q] * im3[q]
        w[q] += h * tq[q] * ii3[q]
        broken |= np.int64(not math.isfinite(x[q] + v[q] + w[q]))
    return first_broken(lo, hi, x, v, w) if broken else -1


@njit(cache=True)
def _pair_pass(
    law, lo, hi, offsets, nbr, x, v, w, vp, wp, r, m, xt, xr, live, cp, dt, f, tq, sf, st
):
    """The pair forces of list rows lo..hi with the law `law` (pairs.pair_rows or
    hertz.hertz_rows, same returns)."""
    if law == HERTZ:
        return hertz_rows(
            lo, hi, offsets, nbr, x, v, w, vp, wp, r, m, xt, xr, live, cp, dt, f, tq, sf, st
        )
    return pair_rows(lo, hi, offsets, nbr, x, v, w, vp, wp, r, xt, xr, live, cp, dt, f, tq, sf, st)


@njit(cache=True)
def _advance(
    finish,
    x,
    v,
    w,
    vp,
    wp,
    f,
    tq,
    r,
    m,
    body,
    im3,
    ii3,
    x0,
    half_skin2,
    kind,
    geo,
    mu,
    wxt,
    wxr,
    wlive,
    law,
    cp,
    dt,
):
    """kick_pass then wall_pass over all particles: (moved, first broken particle or -1,
    largest wall overlap ratio)."""
    n = r.shape[0]
    broken = kick_pass(0, n, finish, True, x, v, w, vp, wp, f, tq, body, im3, ii3, dt)
    bad = first_broken(0, n, x, v, w) if broken else -1
    worst, moved = wall_pass(
        0, n, x, x0, half_skin2, v, w, vp, wp, f, tq, r, m, kind, geo, mu, wxt, wxr, wlive, law,
        cp, dt,
    )  # fmt: skip
    return moved, bad, worst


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
    body,
    im3,
    ii3,
    x0,
    half_skin2,
    offsets,
    nbr,
    xt,
    xr,
    live,
    law,
    cp,
    kind,
    geo,
    mu,
    wxt,
    wxr,
    wlive,
    dt,
    max_ratio,
    wall_worst,
):
    """Up to n_steps steps from between steps (pending False: v, w, f, tq of the last step)
    or from a step whose drift and wall forces are done (pending True; wall_worst = their
    largest overlap ratio). All (N, 3) and (M, 3) arrays flat; body = m g + external force,
    im3, ii3 = 1/m, 1/I per component.

    Returns (steps completed, code, value, wall_worst): code DONE or REBUILD (the next step's
    drift and walls done; wall_worst for the next call) with value = the largest overlap ratio
    of the steps done, OVERLAP (value = overlap ratio) or NONFINITE (value = particle index).
    """
    n = r.shape[0]
    state = (x, v, w, vp, wp, f, tq, r, m, body, im3, ii3, x0, half_skin2)
    walls = (kind, geo, mu, wxt, wxr, wlive, law, cp, dt)
    if not pending:
        moved, _, wall_worst = _advance(False, *state, *walls)
        if moved:
            return 0, REBUILD, 0.0, wall_worst
    peak = 0.0
    for s in range(n_steps):
        worst, _ = _pair_pass(
            law, 0, n, offsets, nbr, x, v, w, vp, wp, r, m, xt, xr, live, cp, dt, f, tq, f, tq
        )
        worst = max(worst, wall_worst)
        peak = max(peak, worst)
        if worst > max_ratio or not math.isfinite(worst):
            final_kick(0, n, x, v, w, f, tq, im3, ii3, dt)
            return s + 1, OVERLAP, worst, 0.0
        if s == n_steps - 1:
            bad = final_kick(0, n, x, v, w, f, tq, im3, ii3, dt)
            if bad >= 0:
                return s + 1, NONFINITE, float(bad), 0.0
            break
        moved, bad, wall_worst = _advance(True, *state, *walls)
        if bad >= 0:  # the state is lost; the next step was started for all particles
            return s + 1, NONFINITE, float(bad), 0.0
        if moved:
            return s + 1, REBUILD, peak, wall_worst
    return n_steps, DONE, peak, 0.0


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
    body,
    im3,
    ii3,
    x0,
    offsets,
    nbr,
    xt,
    xr,
    live,
    law,
    cp,
    kind,
    geo,
    mu,
    wxt,
    wxr,
    wlive,
):
    """Forces and torques at the current state without advancing the springs (dt = 0), the
    velocities serving the dashpots (vp, wp are overwritten with them)."""
    vp[:] = v
    wp[:] = w
    n = r.shape[0]
    kick_pass(0, n, False, False, x, v, w, vp, wp, f, tq, body, im3, ii3, 0.0)
    a, _ = wall_pass(
        0, n, x, x0, np.inf, v, w, vp, wp, f, tq, r, m, kind, geo, mu, wxt, wxr, wlive, law, cp,
        0.0,
    )  # fmt: skip
    b, _ = _pair_pass(
        law, 0, n, offsets, nbr, x, v, w, vp, wp, r, m, xt, xr, live, cp, 0.0, f, tq, f, tq
    )
    return max(a, b)


@njit(cache=True, parallel=True)
def _advance_chunks(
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
    r,
    m,
    body,
    im3,
    ii3,
    x0,
    half_skin2,
    kind,
    geo,
    mu,
    wxt,
    wxr,
    wlive,
    law,
    cp,
    dt,
):
    """kick_pass (start=False: no drift) and wall_pass over the chunks, one per thread."""
    n_chunks = rows.shape[0] - 1
    moved = np.zeros(n_chunks, dtype=np.int64)
    bad = np.empty(n_chunks, dtype=np.int64)
    worst = np.zeros(n_chunks)
    for c in prange(n_chunks):
        lo, hi = rows[c], rows[c + 1]
        broken = kick_pass(lo, hi, finish, start, x, v, w, vp, wp, f, tq, body, im3, ii3, dt)
        bad[c] = first_broken(lo, hi, x, v, w) if broken else -1
        worst[c], moved[c] = wall_pass(
            lo,
            hi,
            x,
            x0,
            half_skin2,
            v,
            w,
            vp,
            wp,
            f,
            tq,
            r,
            m,
            kind,
            geo,
            mu,
            wxt,
            wxr,
            wlive,
            law,
            cp,
            dt,
        )
    first = -1
    for c in range(n_chunks):
        if bad[c] >= 0:
            first = bad[c]
            break
    return moved.max(), first, worst.max()


@njit(cache=True, parallel=True)
def _pairs_chunks(
    rows, offsets, nbr, x, v, w, vp, wp, r, m, xt, xr, live, law, cp, dt, f, tq, fb, tb
):
    """_pair_pass over the chunks rows[c]..rows[c + 1], one per thread, then the spills.

    Chunk c owns the forces of its particles; forces on later particles go to its spill buffers
    fb[c], tb[c] (flat, zero outside the spilled range), which are added to the owners' forces
    in chunk order 0..c-1 and cleared again. Particles are in cell order, so spills stay near
    the chunk boundary and the buffers cost little traffic.
    """
    n_chunks = rows.shape[0] - 1
    worst = np.zeros(n_chunks)
    spill = np.empty(n_chunks, dtype=np.int64)
    for c in prange(n_chunks):
        worst[c], spill[c] = _pair_pass(
            law,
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
            m,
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
            for q in range(3 * lo, 3 * min(hi, spill[k] + 1)):
                f[q] += fb[k, q]
                tq[q] += tb[k, q]
                fb[k, q] = 0.0
                tb[k, q] = 0.0
    return worst.max()


@njit(cache=True, parallel=True)
def _final_kick_chunks(rows, x, v, w, f, tq, im3, ii3, dt):
    n_chunks = rows.shape[0] - 1
    bad = np.empty(n_chunks, dtype=np.int64)
    for c in prange(n_chunks):
        bad[c] = final_kick(rows[c], rows[c + 1], x, v, w, f, tq, im3, ii3, dt)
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
    body,
    im3,
    ii3,
    x0,
    half_skin2,
    offsets,
    nbr,
    xt,
    xr,
    live,
    law,
    cp,
    kind,
    geo,
    mu,
    wxt,
    wxr,
    wlive,
    dt,
    max_ratio,
    wall_worst,
    rows,
    fb,
    tb,
):
    """run_serial over fixed chunks with numba threads (same returns)."""
    state = (x, v, w, vp, wp, f, tq, r, m, body, im3, ii3, x0, half_skin2)
    walls = (kind, geo, mu, wxt, wxr, wlive, law, cp, dt)
    if not pending:
        moved, _, wall_worst = _advance_chunks(rows, False, True, *state, *walls)
        if moved:
            return 0, REBUILD, 0.0, wall_worst
    peak = 0.0
    for s in range(n_steps):
        worst = _pairs_chunks(
            rows, offsets, nbr, x, v, w, vp, wp, r, m, xt, xr, live, law, cp, dt, f, tq, fb, tb
        )
        worst = max(worst, wall_worst)
        peak = max(peak, worst)
        if worst > max_ratio or not math.isfinite(worst):
            _final_kick_chunks(rows, x, v, w, f, tq, im3, ii3, dt)
            return s + 1, OVERLAP, worst, 0.0
        if s == n_steps - 1:
            bad = _final_kick_chunks(rows, x, v, w, f, tq, im3, ii3, dt)
            if bad >= 0:
                return s + 1, NONFINITE, float(bad), 0.0
            break
        moved, bad, wall_worst = _advance_chunks(rows, True, True, *state, *walls)
        if bad >= 0:
            return s + 1, NONFINITE, float(bad), 0.0
        if moved:
            return s + 1, REBUILD, peak, wall_worst
    return n_steps, DONE, peak, 0.0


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
    body,
    im3,
    ii3,
    x0,
    offsets,
    nbr,
    xt,
    xr,
    live,
    law,
    cp,
    kind,
    geo,
    mu,
    wxt,
    wxr,
    wlive,
    rows,
    fb,
    tb,
):
    """refresh_serial over the chunks."""
    vp[:] = v
    wp[:] = w
    _, _, a = _advance_chunks(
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
        r,
        m,
        body,
        im3,
        ii3,
        x0,
        np.inf,
        kind,
        geo,
        mu,
        wxt,
        wxr,
        wlive,
        law,
        cp,
        0.0,
    )
    b = _pairs_chunks(
        rows, offsets, nbr, x, v, w, vp, wp, r, m, xt, xr, live, law, cp, 0.0, f, tq, fb, tb
    )
    return max(a, b)


@njit(cache=True)
def energies(x, v, w, r, m, inertia, g, offsets, nbr, xt, xr, law, cp, kind, geo, wxt, wxr):
    """(E_kin, E_rot, E_ela, E_pot): sum m v^2/2, sum I w^2/2,
    sum over contacts k delta^2/2 + k_t |xi_t|^2/2 + k_r |xi_r|^2/2 (Hertz: contact.hertz_energy),
    and -sum m g.x (= sum m |g| z for gravity along -z, z from the pedestal top)."""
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
            if delta > 0.0 and law == HERTZ:
                r_eff = r[i] * r[j] / (r[i] + r[j])
                e_ela += hertz_energy(delta, r_eff, (xt[s] ** 2).sum(), (xr[s] ** 2).sum(), cp)
            elif delta > 0.0:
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
            if delta > 0.0 and law == HERTZ:
                e_ela += hertz_energy(
                    delta, r[i], (wxt[i, wall] ** 2).sum(), (wxr[i, wall] ** 2).sum(), cp
                )
            elif delta > 0.0:
                e_ela += 0.5 * (
                    cp[K] * delta**2
                    + cp[K_T] * (wxt[i, wall] ** 2).sum()
                    + cp[K_R] * (wxr[i, wall] ** 2).sum()
                )
    return e_kin, e_rot, e_ela, e_pot
