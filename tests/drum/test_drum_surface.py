"""The drum's surface measure (`drum.measure.aor_surface`) on synthetic beds with a known slope,
its outcome without a surface, its place in the result file, the AoR table and the config.

Synthetic bed: spheres at uniformly random centres (radii uniform in 0.8-1.2 r, overlaps
allowed: the measure counts volumes, so a random cloud is a noisier bed than a real packing) at
solid fraction 0.55 in a drum of R = 50 mean diameters, depth 4 diameters, kept below a plane
at a prescribed slope. Tolerance, from the grid: each column's interface lies between two cell
centres one row height h apart, so it is off by at most h; a least-squares line over a band of
width L whose points are all off by at most h tilts by at most 3 h / L (all errors in the
sense that tilts it most), i.e. 1.72 deg here (h = 0.1 mm, L = 10 mm). Measured: within
0.45 deg of the slope (25 and 40 deg, through the centre and 0.2 R either side of it).
"""

import json
import math

import numpy as np
import pytest

from demcal import tables
from demcal.calibrate.sampling import write_sample_file
from demcal.drum.config import DrumConfig
from demcal.drum.measure import SurfaceFit, aor_surface, surface_interface
from demcal.drum.protocol import surface_summary
from demcal.drum.result import TABLE, validate_result
from demcal.errors import ConfigError, ResultFileError
from demcal.heap import result as heap_result
from demcal.parameters import PARAMETERS

R_DRUM = 1e-2
R = 1e-4
DEPTH = 8 * R
SOLID = 0.55
BAND = 0.5


def _bed(theta_deg: float, offset: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A random bed below a plane at theta (lifted on the -x side for theta > 0) whose distance
    from the axis is `offset` (> 0: the surface below the axis, a lower fill)."""
    rng = np.random.default_rng(seed)
    t = math.radians(theta_deg)
    n = int(SOLID * math.pi * R_DRUM**2 * DEPTH / (4.0 / 3.0 * math.pi * R**3))
    r = R * rng.uniform(0.8, 1.2, n)
    rho = (R_DRUM - r) * np.sqrt(rng.uniform(0.0, 1.0, n))
    phi = rng.uniform(0.0, 2.0 * math.pi, n)
    x, z = rho * np.cos(phi), rho * np.sin(phi)
    y = rng.uniform(-0.5 * DEPTH + r, 0.5 * DEPTH - r)
    below = -x * math.sin(t) - z * math.cos(t) > offset
    return np.column_stack([x, y, z])[below], r[below]


def _tolerance(radii: np.ndarray) -> float:
    """3 h / L in degrees: h the row height of the grid (half the column width, the mean
    diameter, rounded down to fit 2R evenly), L the band's width."""
    width = min(2.0 * radii.mean(), R_DRUM / 5.0)
    h = 2.0 * R_DRUM / math.ceil(2.0 * R_DRUM / (0.5 * width))
    return math.degrees(3.0 * h / (BAND * 2.0 * R_DRUM))


@pytest.mark.parametrize("theta", [25.0, 40.0])
def test_the_surface_slope_of_a_random_bed_at_any_fill(theta):
    angles = []
    for offset in (-0.2 * R_DRUM, 0.0, 0.2 * R_DRUM):
        pos, radii = _bed(theta, offset, seed=int(theta) + int(1e4 * offset))
        fit = aor_surface(pos, radii, R_DRUM, DEPTH, BAND)
        tolerance = _tolerance(radii)
        assert tolerance == pytest.approx(1.72, abs=0.01)
        assert fit.reason == "" and fit.points == fit.columns >= 50
        assert fit.angle == pytest.approx(theta, abs=tolerance), offset
        # the half-fraction line is the plane itself (within a row), the bed's own fraction found
        plane_at_axis = -offset / math.cos(math.radians(theta))
        assert fit.intercept == pytest.approx(plane_at_axis, abs=R)
        assert fit.bed_fraction == pytest.approx(SOLID, abs=0.02)
        angles.append(fit.angle)
    assert max(angles) - min(angles) < tolerance  # the fill level does not move it


def test_the_sign_is_the_centre_of_mass_angles():
    pos, radii = _bed(30.0, 0.0, seed=3)
    mirrored = pos * [-1.0, 1.0, 1.0]  # lifted on the +x side
    assert aor_surface(mirrored, radii, R_DRUM, DEPTH).angle == pytest.approx(
        -aor_surface(pos, radii, R_DRUM, DEPTH).angle
    )


def test_interface_points_only_where_the_bed_has_a_free_surface():
    pos, radii = _bed(25.0, 0.0, seed=4)
    x, z, bed, width = surface_interface(pos, radii, R_DRUM, DEPTH)
    assert width == pytest.approx(2.0 * radii.mean(), rel=0.01)
    # the bed's head, where it fills a column to the drum wall, has no interface; the middle has
    head = x < -0.95 * R_DRUM
    assert np.isnan(z[head]).all() and np.isfinite(z[np.abs(x) < 0.5 * R_DRUM]).all()


@pytest.mark.parametrize(
    "positions, radii, band, reason",
    [
        (np.zeros((0, 3)), np.zeros(0), BAND, "empty drum"),
        # a monolayer on the bottom: nowhere two diameters of bed below an interface
        (None, None, BAND, "an interface in 0 of its"),
        # a bed that fills the band's columns to the top of the drum
        ("full", None, BAND, "no free surface in the band"),
        ("half", None, 0.005, "(3 needed)"),
    ],
)
def test_no_surface_is_nan_with_a_reason(positions, radii, band, reason):
    if positions is None:
        x = np.arange(-0.5 * R_DRUM, 0.5 * R_DRUM, 2 * R)
        positions = np.column_stack([x, np.zeros_like(x), -np.sqrt(R_DRUM**2 - x**2) + 1.5 * R])
        radii = np.full(len(x), R)
    elif isinstance(positions, str):
        positions, radii = _bed(0.0, -1.1 * R_DRUM if positions == "full" else 0.0, seed=5)
    fit = aor_surface(positions, radii, R_DRUM, DEPTH, band)
    assert math.isnan(fit.angle) and fit.points == 0 and reason in fit.reason, fit.reason


def test_the_run_summary_over_frames_keeps_the_reason():
    found = SurfaceFit(30.0, 0.0, -0.5, 9, 9, 0.55)
    missing = SurfaceFit.none("empty drum: no particles")
    summary = surface_summary([found, missing, found, found], window=2)
    assert summary["aor_surface"] == 30.0 and summary["aor_surface_std"] == 0.0
    assert (
        summary["aor_surface_reason"]
        == "no free surface in 1 of 4 frames: empty drum: no particles"
    )
    assert surface_summary([missing] * 4, window=2) == {
        "aor_surface": None,
        "aor_surface_std": None,
        "aor_surface_reason": "no free surface in 4 of 4 frames: empty drum: no particles",
    }


def test_the_settings_stay_out_of_a_default_runs_record_and_key():
    default, surface = DrumConfig(), DrumConfig(aor_measure="surface", surface_band=0.3)
    assert default.aor_measure == "centre_of_mass" and default.surface_band == 0.5
    for key in ("aor_measure", "surface_band"):
        assert key not in default.as_dict() and key not in default.physics_dict()
        assert key in surface.as_dict() and key in surface.physics_dict()
    assert DrumConfig(surface_band=0.5).physics_dict() == default.physics_dict()
    with pytest.raises(ConfigError, match="'drum.aor_measure'"):
        DrumConfig.from_settings({"aor_measure": "median"}, "c.yaml", lambda k: f"drum.{k}")
    with pytest.raises(ConfigError, match="surface_band"):
        DrumConfig(surface_band=0.0)


def _drum_result(parameters: dict, seed: int, **changes) -> dict:
    """A finished drum result with both measures (as run_drum_test writes it)."""
    return {
        "format": "demcal-drum-result/1",
        "status": "ok",
        "reason": "",
        "limit": None,
        "phase": "done",
        "parameters": parameters,
        "seed": seed,
        "aor": 40.0,
        "aor_std": 0.5,
        "aor_profile": 41.0,
        "aor_surface": 38.0,
        "aor_surface_std": 0.25,
        "aor_surface_reason": "",
        "aor_windows": [40.0, 40.0],
        "steady_time": 0.1,
        "particles_inserted": 100,
        "particles_kept": 100,
        "sim_time": {"total": 1.5},
        "revolutions": 0.5,
        "wall_time": 2.0,
        "particle_timesteps_per_second": 1.0,
        "geometry": {},
        "material": {},
        "drum_config": {},
        "engine_hash": "0" * 16,
        "demcal_version": "test",
        **changes,
    }


def test_results_with_and_without_the_surface_fields_validate():
    params = dict.fromkeys(PARAMETERS, 0.1)
    assert validate_result(_drum_result(params, 1))["aor_surface"] == 38.0
    older = {k: v for k, v in _drum_result(params, 1).items() if not k.startswith("aor_surface")}
    assert validate_result(older) == older  # a file from before the surface measure
    for bad, match in (
        ({"aor_surface": "38"}, "aor_surface must be a number"),
        ({"status": "timeout", "aor": None, "aor_std": None, "aor_profile": None}, "AoR value"),
        ({"drum_config": {"aor_measure": "surface"}, "aor_surface": None}, "without an aor_s"),
        ({"drum_config": {"aor_measure": "median"}}, "aor_measure 'median'"),
    ):
        with pytest.raises(ResultFileError, match=match):
            validate_result(_drum_result(params, 1, **bad))


def test_the_table_takes_the_measure_the_config_chose(tmp_path):
    values = np.array([[0.5, 0.3, 0.1, 0.0], [0.6, 0.4, 0.2, 0.1]])
    write_sample_file(tmp_path / "samples.csv", values, 7)
    heap, drum = [], []
    for run, measure in enumerate(({}, {"aor_measure": "surface"})):
        parameters = dict(zip(PARAMETERS, values[run].tolist(), strict=True))
        heap_run = {
            **{k: v for k, v in _drum_result(parameters, 7 + run).items() if k != "drum_config"},
            "format": heap_result.FORMAT,
            "aor_first": 30.0,
            "heap_config": {},
        }
        drum_run = _drum_result(parameters, 7 + run, drum_config=measure)
        for kind, data, paths in (("heap", heap_run, heap), ("drum", drum_run, drum)):
            path = tmp_path / f"{kind}_{run}.json"
            path.write_text(json.dumps(data))
            paths.append(path)
    table = tables.aggregate(tmp_path / "samples.csv", heap + drum)
    assert table["drum_aor"].tolist() == [40.0, 38.0]
    assert table["drum_aor_std"].tolist() == [0.5, 0.25]
    assert table["drum_aor_profile"].tolist() == [41.0, 41.0]
    assert list(table.columns[-len(TABLE.columns) :]) == list(TABLE.table_columns)
    assert [tables.run_observable(tables.load_result(p)) for p in drum] == [40.0, 38.0]
