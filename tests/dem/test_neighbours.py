"""Linked cells + Verlet skin against brute force; contact history across rebuilds."""

import numpy as np
import pytest

from demcal.dem import ContactModel, Simulation, Walls
from demcal.dem import neighbours as nb
from tests.dem.conftest import RHO, T_C, lattice_packing, sphere_mass


def _brute_pairs(x, r, reach):
    d = np.linalg.norm(x[:, None] - x[None], axis=-1)
    i, j = np.nonzero(np.triu(d < r[:, None] + r[None] + reach, k=1))
    return set(zip(i.tolist(), j.tolist(), strict=True))


def _list_pairs(offsets, nbr):
    rows = np.repeat(np.arange(offsets.size - 1), np.diff(offsets))
    return set(zip(rows.tolist(), nbr.tolist(), strict=True))


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("builder", [nb.half_list, nb.half_list_parallel])
def test_half_list_equals_brute_force(seed, builder):
    rng = np.random.default_rng(seed)
    n = 700
    r = rng.lognormal(np.log(60e-6), 0.3, n)
    x = rng.uniform(0, 2e-3, (n, 3)) * [1.0, 1.0, rng.uniform(0.3, 3.0)]
    reach = 0.3 * r.min()
    lo, cs, dims = nb.make_grid(x, 2 * r.max() + reach, 4 * n)
    cell, start, order = nb.cell_sort(x, lo, cs, dims)
    offsets, nbr = builder(x, r, reach, cell, start, order, dims)
    assert _list_pairs(offsets, nbr) == _brute_pairs(x, r, reach)
    rows = np.repeat(np.arange(n), np.diff(offsets))
    assert (nbr > rows).all()  # half list, i < j
    for i in range(n):  # rows sorted by j (the history merge relies on it)
        assert (np.diff(nbr[offsets[i] : offsets[i + 1]]) > 0).all()


def test_grid_is_capped_for_sparse_systems():
    x = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 100.0]])
    _, cs, dims = nb.make_grid(x, 1e-4, 64)
    assert dims.prod() <= 64 and cs > 1e-4


def _shaken(rng, **kwargs):
    x, radii, size = lattice_packing(216, 50e-6, rng, spacing=2.0)
    m_ref = sphere_mass(radii.min())
    model = ContactModel.from_collision(T_C, 0.5, m_ref, 0.5, 0.1, 0.2 * 9.81 * m_ref)
    v = rng.normal(0, 0.05, (216, 3))
    return Simulation(
        x, radii, RHO, model, Walls(), T_C / 20, gravity=(0, 0, 0), velocities=v, **kwargs
    )


def test_contacts_are_listed_after_many_rebuilds(rng):
    sim = _shaken(rng, skin=2e-6, reorder_interval=3)
    for _ in range(10):
        assert sim.run(200).ok
        x, r = sim.positions, sim.radii
        listed = _list_pairs(sim._offsets, sim._nbr)
        assert _brute_pairs(x, r, sim.model.adhesion_range) <= listed
    assert sim.rebuilds > 50
    assert not np.array_equal(sim.ids, np.arange(216))  # particles were reordered


def test_history_survives_rebuilds_and_reordering(rng):
    """Frequent rebuilds with reordering, rare ones, and none at all give one trajectory."""
    state = rng.bit_generator.state
    runs = []
    for kwargs in (
        {"skin": 2e-6, "reorder_interval": 1},
        {"skin": 2e-6, "reorder_interval": 10**6},
        {"skin": 3e-3},
    ):
        rng.bit_generator.state = state
        sim = _shaken(rng, **kwargs)
        assert sim.run(1500).ok
        order = np.argsort(sim.ids)
        runs.append((sim.rebuilds, sim.positions[order], sim.angular_velocities[order]))
    assert runs[0][0] > 20 and runs[2][0] == 1
    for _, x, w in runs[1:]:
        np.testing.assert_allclose(x, runs[0][1], rtol=0, atol=1e-12)
        np.testing.assert_allclose(w, runs[0][2], rtol=0, atol=1e-9 * np.abs(w).max())
