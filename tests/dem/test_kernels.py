"""The optimised kernels against plain references: the contact law on a dense random bed with
every regime present, the one-pass cell-ordered neighbour list, the history carry-over, and the
numba cache folder that follows the engine's source."""

import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import demcal
import demcal.dem
from demcal.dem import Casing, ContactModel, Pedestal, Simulation, Walls, integrate, pairs
from demcal.dem import neighbours as nb
from demcal.fingerprint import source_hash
from tests.dem.conftest import RHO, T_C, sphere_mass

# -- a plain reference of physics.md: one pair or wall contact at a time, Python floats ------


def _spring(h, n, u, p, kk, gg, cap, dt):
    """Rotate h into the tangent plane keeping its length, add u dt, cap -kk h - gg p."""
    length = np.linalg.norm(h)
    h = h - np.dot(h, n) * n
    plane = np.linalg.norm(h)
    h = h * (length / plane) if plane > 0 else np.zeros(3)
    h = h + u * dt
    force = -kk * h - gg * p
    if np.linalg.norm(force) > cap:
        force = force * (cap / np.linalg.norm(force))
        h = -(force + gg * p) / kk
    return force, h


def _pair(xi, xj, ri, rj, vi, vj, wi, wj, pi, pj, qi, qj, ht, hr, model, dt):
    """Force on i, torques on i and j, new springs, regime; v, w drive the springs, p, q the
    dashpots. Regime: "gap", or (sliding capped, rolling capped)."""
    k, gamma = model.stiffness, model.damping
    d = xi - xj
    n = d / np.linalg.norm(d)
    delta = ri + rj - np.linalg.norm(d)
    zero = np.zeros(3)
    if delta <= 0:  # adhesive gap: pull only, no springs
        gap = model.adhesion_force / k
        pull = -(model.adhesion_force + k * delta) if delta >= -gap else 0.0
        return pull * n, zero, zero, zero, zero, "gap"
    ai, aj = ri - delta / 2, rj - delta / 2
    u = (vi + np.cross(wi, -ai * n)) - (vj + np.cross(wj, aj * n))
    p = (pi + np.cross(qi, -ai * n)) - (pj + np.cross(qj, aj * n))
    f_n = k * delta - gamma * np.dot(p, n)
    f_t, f_r = zero, zero
    cap_t = model.sliding_friction * abs(f_n)
    cap_r = model.rolling_friction * abs(f_n)
    if model.sliding_friction > 0:
        u_t, p_t = u - np.dot(u, n) * n, p - np.dot(p, n) * n
        f_t, ht = _spring(ht, n, u_t, p_t, 2 / 7 * k, 2 / 7 * gamma, cap_t, dt)
    lever = 2 * ri * rj / (ri + rj)
    if model.rolling_friction > 0:
        u_r, p_r = -lever * np.cross(n, wi - wj), -lever * np.cross(n, qi - qj)
        f_r, hr = _spring(hr, n, u_r, p_r, 2 / 5 * k, 2 / 5 * gamma, cap_r, dt)
    couple = lever * np.cross(n, f_r)
    t_i = np.cross(-ai * n, f_t) + couple
    t_j = np.cross(aj * n, -f_t) - couple
    regime = (
        np.linalg.norm(f_t) >= cap_t * (1 - 1e-9),
        np.linalg.norm(f_r) >= cap_r * (1 - 1e-9),
    )
    return (f_n - model.adhesion_force) * n + f_t, t_i, t_j, ht, hr, regime


def _wall_geometry(x, wall):
    """Distance from the centre to the nearest wall point and the unit normal towards the
    centre (pedestal: top face or rim edge, centres above the top face; casing: inside)."""
    rho = math.hypot(x[0], x[1])
    e = np.array([x[0] / rho, x[1] / rho, 0.0])
    if isinstance(wall, Casing):
        return wall.radius - rho, -e
    if rho <= wall.radius:
        return x[2], np.array([0.0, 0.0, 1.0])
    out = np.array([rho - wall.radius, x[2]])
    dist = np.linalg.norm(out)
    return dist, (e * out[0] + np.array([0, 0, out[1]])) / dist


def _wall(x, r, v, w, p, q, ht, hr, wall, model, dt):
    """Force and torque of a resting wall on a particle, new springs (None: not touching)."""
    dist, n = _wall_geometry(x, wall)
    delta = r - dist
    if delta <= 0:
        return None
    k, gamma = model.stiffness, model.damping
    u = v + np.cross(w, -dist * n)
    pc = p + np.cross(q, -dist * n)
    f_n = k * delta - gamma * np.dot(pc, n)
    zero = np.zeros(3)
    f_t, f_r = zero, zero
    if wall.sliding_friction > 0:
        u_t, p_t = u - np.dot(u, n) * n, pc - np.dot(pc, n) * n
        cap = wall.sliding_friction * abs(f_n)
        f_t, ht = _spring(ht, n, u_t, p_t, 2 / 7 * k, 2 / 7 * gamma, cap, dt)
    if wall.rolling_friction > 0:
        u_r, p_r = -r * np.cross(n, w), -r * np.cross(n, q)
        cap = wall.rolling_friction * abs(f_n)
        f_r, hr = _spring(hr, n, u_r, p_r, 2 / 5 * k, 2 / 5 * gamma, cap, dt)
    torque = np.cross(-dist * n, f_t) + r * np.cross(n, f_r)
    return f_n * n + f_t, torque, ht, hr


# -- a dense random bed ----------------------------------------------------------------------

R_MAX = 50e-6


def _dense_bed(rng, side=10):
    """Spheres (radii 0.7-1 R_MAX) on a jittered cubic lattice of spacing 1.86 R_MAX standing on
    a pedestal (bottom layer overlapping its top face, outer columns beyond its rim) inside a
    casing that the corner columns overlap; a model with friction, rolling resistance and an
    adhesive range of 4 % of R_MAX."""
    spacing = 1.86 * R_MAX
    grid = np.stack(np.meshgrid(*[np.arange(side)] * 3, indexing="ij"), -1).reshape(-1, 3)
    n = grid.shape[0]
    radii = rng.uniform(0.7, 1.0, n) * R_MAX
    x = (grid - (side - 1) / 2) * spacing
    x[:, 2] = grid[:, 2] * spacing + radii * rng.uniform(0.6, 0.99, n)
    x += rng.uniform(-0.06, 0.06, (n, 3)) * R_MAX * np.array([1, 1, 0])
    extent = (side - 1) / 2 * spacing
    # A ring of grains straddling the pedestal's rim edge (they overlap the lattice: fine for
    # one force evaluation).
    ring = 24
    phi = 2 * np.pi * np.arange(ring) / ring
    r_ring = rng.uniform(0.7, 1.0, ring) * R_MAX
    rho = 0.7 * extent + rng.uniform(0.05, 0.7, ring) * r_ring
    z = rng.uniform(0.3, 0.9, ring) * r_ring
    x = np.concatenate([x, np.stack([rho * np.cos(phi), rho * np.sin(phi), z], 1)])
    radii = np.concatenate([radii, r_ring])
    m_ref = sphere_mass(0.7 * R_MAX)
    k = ContactModel.from_collision(T_C, 0.5, m_ref).stiffness
    model = ContactModel.from_collision(
        T_C,
        0.5,
        m_ref,
        sliding_friction=0.4,
        rolling_friction=0.15,
        adhesion_force=0.04 * R_MAX * k,
    )
    walls = Walls(
        pedestal=Pedestal(radius=0.7 * extent, sliding_friction=1.0, rolling_friction=1.0),
        casing=Casing(radius=1.2 * extent),
    )
    return x, radii, model, walls


def _random_state(rng, shape):
    """Velocities from tiny to large (orders of magnitude), so contacts stick and slide."""
    return rng.normal(size=shape) * 10 ** rng.uniform(-7, 0, (shape[0], 1))


def test_kernels_match_plain_reference_on_a_dense_bed():
    rng = np.random.default_rng(2024)
    x, radii, model, walls = _dense_bed(rng)
    dt = T_C / 20
    sim = Simulation(x, radii, RHO, model, walls, dt, gravity=(0, 0, 0))
    sim.run(0)  # cell-ordered particles and the neighbour list
    n, m = sim.n_particles, sim._nbr.size
    x, r = sim._x.copy(), sim._r.copy()
    rows = np.repeat(np.arange(n), np.diff(sim._offsets))
    listed = set(zip(rows.tolist(), sim._nbr.tolist(), strict=True))
    assert _brute_pairs(x, r, model.adhesion_range) <= listed  # every interacting pair
    v, vp = _random_state(rng, (n, 3)), _random_state(rng, (n, 3))
    w, wp = (_random_state(rng, (n, 3)) * 1e4 for _ in range(2))
    # Springs of every size and off the tangent plane; the kernels must rotate them back.
    xt = rng.normal(size=(m, 3)) * 10 ** rng.uniform(-12, -5, (m, 1))
    xr = rng.normal(size=(m, 3)) * 10 ** rng.uniform(-12, -5, (m, 1))
    n_walls = len(walls.all())
    wxt = rng.normal(size=(n, n_walls, 3)) * 10 ** rng.uniform(-12, -5, (n, n_walls, 1))
    wxr = rng.normal(size=(n, n_walls, 3)) * 10 ** rng.uniform(-12, -5, (n, n_walls, 1))

    # The engine: wall pass, then the pair kernel (what a time step does after the drift).
    f, tq = np.zeros((n, 3)), np.zeros((n, 3))
    kt, kr, kwt, kwr = xt.copy(), xr.copy(), wxt.copy(), wxr.copy()
    live = np.ones(m, dtype=np.uint8)
    flat = [a.reshape(-1) for a in (x, v, w, vp, wp, f, tq)]
    wall_worst, _ = integrate.wall_pass(
        0, n, flat[0], flat[0].copy(), np.inf, *flat[1:], r, sim._m, sim._kind, sim._geo,
        sim._mu, kwt.reshape(-1), kwr.reshape(-1), np.ones(n, dtype=np.uint8), sim._law,
        sim._cp, dt,
    )  # fmt: skip
    pair_worst, _ = pairs.pair_rows(
        0, n, sim._offsets, sim._nbr, *flat[:5], r, kt.reshape(-1), kr.reshape(-1), live,
        sim._cp, dt, f.reshape(-1), tq.reshape(-1), f.reshape(-1), tq.reshape(-1),
    )  # fmt: skip

    # The reference, pair by pair and wall by wall.
    f_ref, t_ref = np.zeros((n, 3)), np.zeros((n, 3))
    xt_ref, xr_ref = np.zeros((m, 3)), np.zeros((m, 3))
    regimes = dict.fromkeys(("stick", "slide", "roll_cap", "roll_free", "gap"), 0)
    reach = model.adhesion_range
    worst = 0.0
    for i in range(n):
        for s in range(sim._offsets[i], sim._offsets[i + 1]):
            j = sim._nbr[s]
            d = np.linalg.norm(x[i] - x[j])
            if d >= r[i] + r[j] + reach:
                continue  # out of reach: no force, springs cleared
            out = _pair(
                x[i], x[j], r[i], r[j], v[i], v[j], w[i], w[j], vp[i], vp[j], wp[i], wp[j],
                xt[s], xr[s], model, dt,
            )  # fmt: skip
            force, t_i, t_j, xt_ref[s], xr_ref[s], regime = out
            f_ref[i] += force
            f_ref[j] -= force
            t_ref[i] += t_i
            t_ref[j] += t_j
            if regime == "gap":
                regimes["gap"] += 1
                continue
            worst = max(worst, (r[i] + r[j] - d) / min(r[i], r[j]))
            slides, rolls_capped = regime
            regimes["slide" if slides else "stick"] += 1
            regimes["roll_cap" if rolls_capped else "roll_free"] += 1
    wall_regimes = {"pedestal": 0, "rim": 0, "casing": 0}
    wxt_ref, wxr_ref = np.zeros_like(wxt), np.zeros_like(wxr)
    for i in range(n):
        for k, wall in enumerate(walls.all()):
            out = _wall(x[i], r[i], v[i], w[i], vp[i], wp[i], wxt[i, k], wxr[i, k], wall, model, dt)
            if out is None:
                continue
            force, torque, wxt_ref[i, k], wxr_ref[i, k] = out
            f_ref[i] += force
            t_ref[i] += torque
            dist, _ = _wall_geometry(x[i], wall)
            worst = max(worst, (r[i] - dist) / r[i])
            rim = isinstance(wall, Pedestal) and math.hypot(x[i, 0], x[i, 1]) > wall.radius
            wall_regimes[
                "casing" if isinstance(wall, Casing) else "rim" if rim else "pedestal"
            ] += 1

    # Every regime is present (the test is not vacuous).
    for name, count in {**regimes, **wall_regimes}.items():
        assert count >= 10, (name, {**regimes, **wall_regimes})
    # Agreement to round-off.
    for got, want in (
        (f, f_ref),
        (tq, t_ref),
        (kt, xt_ref),
        (kr, xr_ref),
        (kwt, wxt_ref),
        (kwr, wxr_ref),
    ):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
    assert max(wall_worst, pair_worst) == pytest.approx(worst, rel=1e-12)
    # Entries out of reach got their springs cleared.
    far = live == 0
    assert far.any() and not kt[far].any() and not kr[far].any()


# -- the neighbour list and the history carry-over -------------------------------------------


def _brute_pairs(x, r, reach):
    d = np.linalg.norm(x[:, None] - x[None], axis=-1)
    i, j = np.nonzero(np.triu(d < r[:, None] + r[None] + reach, k=1))
    return set(zip(i.tolist(), j.tolist(), strict=True))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_ordered_half_list_equals_brute_force(seed):
    rng = np.random.default_rng(seed)
    n = 700
    r = rng.lognormal(np.log(60e-6), 0.3, n)
    x = rng.uniform(0, 2e-3, (n, 3)) * [1.0, 1.0, rng.uniform(0.3, 3.0)]
    reach = 0.3 * r.min()
    lo, cs, dims = nb.make_grid(x, 2 * r.max() + reach, 4 * n)
    _, start, order = nb.cell_sort(x, lo, cs, dims)
    x, r = x[order], r[order]  # cell order, as the engine keeps it
    offsets, nbr = nb.ordered_half_list(x, r, reach, lo, cs, dims, start, 16)  # must grow
    rows = np.repeat(np.arange(n), np.diff(offsets))
    assert set(zip(rows.tolist(), nbr.tolist(), strict=True)) == _brute_pairs(x, r, reach)
    assert (nbr > rows).all()
    for i in range(n):
        assert (np.diff(nbr[offsets[i] : offsets[i + 1]]) > 0).all()


def test_carry_history_follows_pairs_through_a_permutation_and_deletion():
    rng = np.random.default_rng(5)
    n = 300
    r = rng.uniform(40e-6, 60e-6, n)
    x = rng.uniform(0, 1e-3, (n, 3))
    reach = 20e-6
    old = _brute_pairs(x, r, reach)
    rows = sorted(old)
    old_offsets = np.searchsorted([i for i, _ in rows], np.arange(n + 1)).astype(np.int64)
    old_nbr = np.array([j for _, j in rows], dtype=np.int64)
    xt = rng.normal(size=(len(rows), 3))
    xr = rng.normal(size=(len(rows), 3))
    live = rng.integers(0, 2, len(rows)).astype(np.uint8)
    xt[live == 0] = xr[live == 0] = 0.0
    # New order: a random permutation with every tenth particle deleted.
    keep = np.arange(n) % 10 != 0
    new_of_old = np.full(n, -1)
    new_of_old[np.flatnonzero(keep)] = rng.permutation(keep.sum())
    new = {tuple(sorted((new_of_old[i], new_of_old[j]))) for i, j in old if keep[i] & keep[j]}
    new_rows = sorted(new)
    m_new = len(new_rows)
    new_offsets = np.searchsorted([i for i, _ in new_rows], np.arange(keep.sum() + 1))
    new_nbr = np.array([j for _, j in new_rows], dtype=np.int64)
    got_t, got_r, got_live = nb.carry_history(
        old_offsets, old_nbr, xt, xr, live, new_of_old.astype(np.int64),
        new_offsets.astype(np.int64), new_nbr,
    )  # fmt: skip
    where = {pair: t for t, pair in enumerate(new_rows)}
    want_t, want_r = np.zeros((m_new, 3)), np.zeros((m_new, 3))
    for s, (i, j) in enumerate(rows):
        if not (keep[i] and keep[j] and live[s]):
            continue
        a, b = new_of_old[i], new_of_old[j]
        t = where[tuple(sorted((a, b)))]
        want_t[t] = xt[s] if a < b else -xt[s]  # xi_t flips with the pair's order
        want_r[t] = xr[s]
    np.testing.assert_array_equal(got_t, want_t)
    np.testing.assert_array_equal(got_r, want_r)
    np.testing.assert_array_equal(got_live, (np.abs(want_t).sum(1) + np.abs(want_r).sum(1)) > 0)


# -- the numba cache follows the engine's source ---------------------------------------------


def test_cache_folder_is_named_by_the_source_hash():
    assert demcal.dem.numba_cache_dir("/base", "aaaa") != demcal.dem.numba_cache_dir("/base", "b")
    assert demcal.dem.numba_cache_dir("/b", "aaaa") == demcal.dem.numba_cache_dir("/b", "aaaa")
    folder = demcal.dem.cache_dir()
    assert source_hash("dem") in Path(folder).name
    for kernel in (pairs.law_lanes, pairs.pair_rows, integrate.run_serial, nb.ordered_half_list):
        assert Path(kernel._cache._cache_path).is_relative_to(folder)


def _cache_paths(src: Path, cache: Path) -> tuple[str, str]:
    code = (
        "import demcal.dem as d\n"
        "from demcal.dem import pairs\n"
        "print(d.cache_dir())\n"
        "print(pairs.law_lanes._cache._cache_path)\n"
    )
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(cache))
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    folder, kernel = out.stdout.split()
    return folder, kernel


def test_a_changed_engine_source_gets_another_cache_folder(tmp_path):
    """A copy of the package, then the same copy with one engine module changed (a comment):
    the kernels' cache folder changes with it; an unchanged copy keeps it."""
    package = Path(demcal.__file__).resolve().parent
    copies = []
    for name in ("a", "b"):
        target = tmp_path / name / "demcal"
        shutil.copytree(package, target, ignore=shutil.ignore_patterns("__pycache__"))
        copies.append(target.parent)
    first = _cache_paths(copies[0], tmp_path / "cache")
    same = _cache_paths(copies[1], tmp_path / "cache")
    with (copies[1] / "demcal" / "dem" / "contact.py").open("a") as handle:
        handle.write("\n# a changed contact law would change this file\n")
    changed = _cache_paths(copies[1], tmp_path / "cache")
    assert first[0] == same[0] and Path(first[0]).parent == tmp_path / "cache"
    assert changed[0] != first[0]
    for folder, kernel in (first, changed):
        assert Path(kernel).is_relative_to(folder)
