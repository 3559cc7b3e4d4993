"""Pure NumPy reference of the pair contact law of physics.md, vectorised over pairs."""

from __future__ import annotations

import numpy as np


def _dot(a, b):
    return np.einsum("ij,ij->i", a, b)


def _spring(xi, n, u, kk, gg, cap, dt):
    """Rotate xi into the tangent plane keeping its length, add u dt, cap the force."""
    length = np.linalg.norm(xi, axis=1)
    proj = xi - _dot(xi, n)[:, None] * n
    plen = np.linalg.norm(proj, axis=1)
    scale = np.divide(length, plen, out=np.zeros_like(length), where=plen > 0)
    xi = proj * scale[:, None] + u * dt
    force = -kk * xi - gg * u
    mag = np.linalg.norm(force, axis=1)
    slip = mag > cap
    factor = np.divide(cap, mag, out=np.ones_like(mag), where=slip)
    force = np.where(slip[:, None], force * factor[:, None], force)
    xi = np.where(slip[:, None], -(force + gg * u) / kk, xi)
    return force, xi


def pair_reference(xi_, xj, vi, vj, wi, wj, ri, rj, xt, xr, model, dt):
    """Force on i, torques on i and j, new springs; model = demcal.dem.ContactModel."""
    k, gamma = model.stiffness, model.damping
    d_vec = xi_ - xj
    d = np.linalg.norm(d_vec, axis=1)
    n = d_vec / d[:, None]
    delta = ri + rj - d
    touching = delta > 0
    ai, aj = ri - delta / 2, rj - delta / 2
    v_rel = (vi + np.cross(wi, -ai[:, None] * n)) - (vj + np.cross(wj, aj[:, None] * n))
    v_n = _dot(v_rel, n)
    v_t = v_rel - v_n[:, None] * n
    f_n = k * delta - gamma * v_n
    cap_base = np.abs(f_n)
    f_t, xt_new = _spring(
        xt, n, v_t, 2 / 7 * k, 2 / 7 * gamma, model.sliding_friction * cap_base, dt
    )
    lever = 2 * ri * rj / (ri + rj)
    v_r = -lever[:, None] * np.cross(n, wi - wj)
    f_r, xr_new = _spring(
        xr, n, v_r, 2 / 5 * k, 2 / 5 * gamma, model.rolling_friction * cap_base, dt
    )
    if model.sliding_friction == 0:
        f_t, xt_new = np.zeros_like(f_t), np.zeros_like(xt)
    if model.rolling_friction == 0:
        f_r, xr_new = np.zeros_like(f_r), np.zeros_like(xr)
    f_max, k_c = model.adhesion_force, model.stiffness
    f_a = np.where(delta >= 0, -f_max, np.where(delta >= -f_max / k_c, -(f_max + k_c * delta), 0.0))
    force = np.where(touching[:, None], f_n[:, None] * n + f_t, 0.0) + f_a[:, None] * n
    couple = lever[:, None] * np.cross(n, f_r)
    t_i = np.where(touching[:, None], np.cross(-ai[:, None] * n, f_t) + couple, 0.0)
    t_j = np.where(touching[:, None], np.cross(aj[:, None] * n, -f_t) - couple, 0.0)
    xt_new = np.where(touching[:, None], xt_new, 0.0)
    xr_new = np.where(touching[:, None], xr_new, 0.0)
    return force, t_i, t_j, xt_new, xr_new


def hertz_pair_reference(xi_, xj, vi, vj, wi, wj, ri, rj, mi, mj, xt, xr, model, dt):
    """The Hertz law of demcal.dem.hertz (model = HertzModel), every pair overlapping: force on
    i, torques on i and j, new shear histories and rolling torques, and which pairs slid and
    which rolling torques were capped."""
    y, g, damp = model.effective_youngs_modulus, model.effective_shear_modulus, model.damping_factor
    d_vec = xi_ - xj
    d = np.linalg.norm(d_vec, axis=1)
    n = d_vec / d[:, None]
    delta = ri + rj - d
    r_eff, m_eff = ri * rj / (ri + rj), mi * mj / (mi + mj)
    sqrtval = np.sqrt(r_eff * delta)
    k_n, k_t = 4 / 3 * y * sqrtval, 8 * g * sqrtval
    gamma_n, gamma_t = damp * np.sqrt(2 * y * sqrtval * m_eff), damp * np.sqrt(k_t * m_eff)
    ai, aj = ri - delta / 2, rj - delta / 2
    v_rel = (vi + np.cross(wi, -ai[:, None] * n)) - (vj + np.cross(wj, aj[:, None] * n))
    v_n = _dot(v_rel, n)
    v_t = v_rel - v_n[:, None] * n
    f_n = k_n * delta - gamma_n * v_n
    shear = xt + v_t * dt
    shear -= _dot(shear, n)[:, None] * n
    elastic = -k_t[:, None] * shear
    cap = model.sliding_friction * np.abs(f_n)
    mag = np.linalg.norm(elastic, axis=1)
    slip = mag > cap
    ratio = np.divide(cap, mag, out=np.ones_like(mag), where=slip)
    f_t = np.where(slip[:, None], elastic * ratio[:, None], elastic - gamma_t[:, None] * v_t)
    shear = np.where(slip[:, None], -f_t / k_t[:, None], shear)
    w_rel = wi - wj
    w_rel -= _dot(w_rel, n)[:, None] * n
    torque = xr + (k_t * r_eff**2 * dt)[:, None] * w_rel
    cap_r = model.rolling_friction * r_eff * np.abs(f_n)
    mag = np.linalg.norm(torque, axis=1)
    rolled = mag > cap_r
    torque *= np.divide(cap_r, mag, out=np.ones_like(mag), where=rolled)[:, None]
    if model.sliding_friction == 0:
        f_t, shear = np.zeros_like(f_t), np.zeros_like(xt)
    if model.rolling_friction == 0:
        torque = np.zeros_like(xr)
    area = -np.pi / 4 * (d - ri - rj) * (d + ri - rj) * (d - ri + rj) * (d + ri + rj) / d**2
    force = (f_n - model.cohesion_energy_density * area)[:, None] * n + f_t
    t_i = np.cross(-ai[:, None] * n, f_t) - torque
    t_j = np.cross(aj[:, None] * n, -f_t) + torque
    return (force, t_i, t_j, shear, torque), (slip, rolled)
