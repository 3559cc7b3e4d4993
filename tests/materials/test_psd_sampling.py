"""Sampling by number must make the inserted volume follow the cumulative volume table."""

import numpy as np
import pytest

from demcal.materials import LogNormalPSD, TablePSD


def volume_fraction_below(diameters: np.ndarray, d: float) -> float:
    volume = diameters**3
    return float(volume[diameters < d].sum() / volume.sum())


def volume_percentile(diameters: np.ndarray, p: float) -> float:
    order = np.sort(diameters)
    cumulative = np.cumsum(order**3) / np.sum(order**3)
    return float(np.interp(p, cumulative, order))


@pytest.mark.parametrize(
    "table",
    [([97, 138, 194], [10, 50, 90]), ([300, 425, 500, 600], [6.21, 24.50, 50.55, 100])],
    ids=["limestone", "quartz_sand"],
)
def test_volume_percentiles_of_a_large_draw_reproduce_the_table(table):
    diameters_um, percent = table
    psd = TablePSD.from_table(diameters_um, percent)
    draw = psd.sample(400_000, np.random.default_rng(7))
    assert draw.min() >= psd.d_min and draw.max() <= psd.d_max
    for d, p in zip(diameters_um, percent, strict=True):
        if p < 100:
            assert volume_percentile(draw, p / 100) == pytest.approx(d * 1e-6, rel=0.02)
        assert 100 * volume_fraction_below(draw, d * 1e-6) == pytest.approx(p, abs=2.0)


def test_number_median_of_a_draw_matches_d_num50():
    psd = TablePSD.from_table([97, 138, 194], [10, 50, 90])
    draw = psd.sample(200_000, np.random.default_rng(3))
    assert np.median(draw) == pytest.approx(psd.d_num50, rel=0.01)
    # Number weighting favours small particles: number median below volume median.
    assert psd.d_num50 < psd.d50


def test_extension_never_below_a_positive_minimum_diameter():
    # A steep first segment would extrapolate to a negative diameter.
    psd = TablePSD.from_table([10, 20], [60, 100])
    assert psd.d_min > 0
    draw = psd.sample(10_000, np.random.default_rng(0))
    assert draw.min() >= psd.d_min > 0


def test_same_generator_seed_same_draw():
    psd = TablePSD.from_table([97, 138, 194], [10, 50, 90])
    a = psd.sample(100, np.random.default_rng(11))
    b = psd.sample(100, np.random.default_rng(11))
    c = psd.sample(100, np.random.default_rng(12))
    assert np.array_equal(a, b) and not np.array_equal(a, c)


@pytest.mark.parametrize("basis", ["volume", "number"])
def test_lognormal_volume_median(basis):
    psd = LogNormalPSD(median=100e-6, gsd=1.25, basis=basis)
    draw = psd.sample(300_000, np.random.default_rng(5))
    assert draw.min() >= psd.d_min and draw.max() <= psd.d_max
    assert volume_percentile(draw, 0.5) == pytest.approx(psd.d50, rel=0.02)
    assert np.median(draw) == pytest.approx(psd.d_num50, rel=0.02)
    median = psd.d50 if basis == "volume" else psd.d_num50
    assert median == pytest.approx(100e-6, rel=0.01)
