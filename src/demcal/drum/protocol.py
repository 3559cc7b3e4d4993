"""The rotating-drum test (dynamic angle of repose), after MercuryDPM's CalibrationDrum: insert,
settle at rest, rotate until the signal is steady, measure.

>>> from demcal.materials import load_material
>>> material = load_material("config/materials/limestone.yaml")
>>> params = dict(restitution=0.5, sliding_friction=0.5, rolling_friction=0.1, bond_number=0)
>>> result = run_drum_test(material, params, seed=1, config=DrumConfig(size_factor=6))
>>> result["status"], result["aor"] > 0  # doctest: +SKIP
('ok', True)
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from demcal import __version__, fingerprint
from demcal.bulk.contact import GRAVITY, collision_time, contact_law, contact_model
from demcal.bulk.insertion import Cylinder, expected_count, insert_particles
from demcal.bulk.parameters import validate_parameters
from demcal.bulk.phases import PhaseRunner, Stop, error_reason, finish, warm_up_engine
from demcal.bulk.snapshot import snapshot_title
from demcal.drum.config import SPEC, DrumConfig
from demcal.drum.measure import (
    aor_center_of_mass,
    aor_profile,
    aor_surface,
    steady_start,
    window_means,
)
from demcal.drum.result import AOR_FIELDS, FORMAT, SURFACE_FIELDS
from demcal.errors import ConfigError
from demcal.materials import Material
from demcal.materials.psd import PSD

logger = logging.getLogger("demcal.drum")


@dataclass(frozen=True)
class DrumGeometry:
    """The drum's radius and depth (metres). Scaled (MercuryDPM's): radius max(f d50, 4 r_max)
    and depth max(0.3 f d50, 2.4 r_max), i.e. relDrumRadius = f and relDrumWidth = 0.3 f (15
    and 4.5 at f = 15). A lab drum: the config's radius_mm and depth_mm."""

    radius: float
    depth: float

    @classmethod
    def from_psd(cls, psd: PSD, size_factor: float) -> DrumGeometry:
        r_max = 0.5 * psd.d_max
        return cls(
            radius=max(size_factor * psd.d50, 4.0 * r_max),
            depth=max(0.3 * size_factor * psd.d50, 2.4 * r_max),
        )

    @classmethod
    def of(cls, psd: PSD, config: DrumConfig) -> DrumGeometry:
        """The config's drum: scaled by size_factor, or the lab's (build: lab)."""
        if config.build == "lab":
            return cls(radius=1e-3 * config.radius_mm, depth=1e-3 * config.depth_mm)
        return cls.from_psd(psd, config.size_factor)

    def angular_velocity(self, froude: float) -> float:
        """omega = Fr sqrt(g / R) (rad/s, about +y)."""
        return froude * math.sqrt(GRAVITY / self.radius)

    @property
    def volume(self) -> float:
        return math.pi * self.radius**2 * self.depth


def drum_speed(geometry: DrumGeometry, config: DrumConfig) -> float:
    """omega (rad/s about +y): from the Froude number (scaled) or the lab's rpm."""
    if config.build == "lab":
        return config.rpm * 2.0 * math.pi / 60.0
    return geometry.angular_velocity(config.froude)


def fill_fraction(material: Material, geometry: DrumGeometry, config: DrumConfig) -> float:
    """Solid volume / drum volume: fill_fraction, or a lab drum's fill_mass_g / density over
    its volume (a ConfigError when that exceeds what insertion can place)."""
    if config.build != "lab" or config.fill_mass_g == 0.0:
        return config.fill_fraction
    fraction = 1e-3 * config.fill_mass_g / material.density / geometry.volume
    limit = SPEC["fill_fraction"]["maximum"]
    if fraction > limit:
        raise ConfigError(
            "<drum config>",
            "fill_mass_g",
            config.fill_mass_g,
            f"at most {1e3 * limit * material.density * geometry.volume:.4g} g: a solid volume "
            f"of at most {limit} of the drum's (here {fraction:.3f})",
        )
    return fraction


def check_particle_count(psd: PSD, geometry: DrumGeometry, fraction: float, config) -> int:
    """The expected particle count of the fill; a ConfigError above config.max_particles."""
    count = expected_count(psd, fraction * geometry.volume)
    if count > config.max_particles:
        raise ConfigError(
            "<drum config>",
            "max_particles",
            config.max_particles,
            f"at least {count:,} (the {1e3 * geometry.radius:.3g} mm x {1e3 * geometry.depth:.3g}"
            " mm drum's fill needs that many; use build: scaled for a fine powder)",
        )
    return count


def insert_in_drum(psd: PSD, geometry: DrumGeometry, fill_fraction: float, seed: int):
    """Random sequential insertion (`bulk.insertion`) of a solid volume
    fill_fraction * pi R^2 depth into the drum: an upright cylinder of radius R and height
    depth, turned so that its axis is the drum's (cylinder (x, y, z) -> drum
    (x, z - depth / 2, y)). Returns (positions, radii, depth reached: raised by 5 % steps if
    insertion stalled)."""
    packing = insert_particles(
        psd, Cylinder(radius=geometry.radius, height=geometry.depth), fill_fraction, seed
    )
    upright = packing.positions
    positions = np.column_stack(
        [upright[:, 0], upright[:, 2] - 0.5 * packing.height, upright[:, 1]]
    )
    return positions, packing.radii, packing.height


def wall_frictions(material: Material, config: DrumConfig, mu_s: float, mu_r: float) -> dict:
    """(sliding, rolling) friction of the end walls and of the cylinder: frictionless end
    walls and a rough cylinder max(1, mu) by default (MercuryDPM's); `frictional` walls take
    the material's wall_friction, else the combination's own mu_s, mu_r."""
    own = material.wall_friction or (mu_s, mu_r)
    return {
        "end_walls": own if config.end_walls == "frictional" else (0.0, 0.0),
        "drum_wall": own if config.drum_wall == "frictional" else (max(1.0, mu_s), max(1.0, mu_r)),
    }


def drum_setup(material: Material, config: DrumConfig) -> tuple[DrumGeometry, float, float]:
    """(geometry, omega, fill fraction) of the config's drum for the material, checked (fill
    and particle count) so that the workflow can refuse a drum before any job."""
    geometry = DrumGeometry.of(material.psd, config)
    fraction = fill_fraction(material, geometry, config)
    check_particle_count(material.psd, geometry, fraction, config)
    return geometry, drum_speed(geometry, config), fraction


def _walls(geometry: DrumGeometry, depth: float, frictions: dict):
    from demcal.dem import Drum, Plane, Walls

    half = 0.5 * depth
    end = frictions["end_walls"]
    turning = end != (0.0, 0.0)  # frictional end walls turn with the drum, as a lab's do
    return Walls(
        planes=(
            Plane((0.0, -half, 0.0), (0.0, 1.0, 0.0), *end, turns_with_drum=turning),
            Plane((0.0, half, 0.0), (0.0, -1.0, 0.0), *end, turns_with_drum=turning),
        ),
        drum=Drum(geometry.radius, 0.0, (0.0, 0.0), *frictions["drum_wall"]),
    )


def surface_summary(fits: list, window: int) -> dict:
    """The surface measure over the measuring frames (`measure.aor_surface` of each): its mean
    over the frames with a surface (`aor_surface`), the std of its window means
    (`aor_surface_std`, windows of `window` frames, each the mean of its frames with a
    surface), and `aor_surface_reason`: empty when every frame had a surface, else how many
    had none and the first frame's reason. Both values null when no frame had a surface."""
    angles = np.array([fit.angle for fit in fits], dtype=float)
    found = np.isfinite(angles)
    missing = [fit.reason for fit in fits if not math.isfinite(fit.angle)]
    reason = (
        f"no free surface in {len(missing)} of {len(fits)} frames: {missing[0]}" if missing else ""
    )
    if not found.any():
        return {"aor_surface": None, "aor_surface_std": None, "aor_surface_reason": reason}
    n = len(angles) // window
    blocks = angles[: n * window].reshape(n, window)
    means = [
        math.fsum(b[np.isfinite(b)]) / np.isfinite(b).sum() for b in blocks if np.isfinite(b).any()
    ]
    return {
        "aor_surface": math.fsum(angles[found]) / int(found.sum()),
        "aor_surface_std": float(np.std(means)),
        "aor_surface_reason": reason,
    }


def run_drum_test(
    material: Material,
    parameters: dict,
    seed: int,
    config: DrumConfig | None = None,
    log: Callable[[str], None] | None = None,
    snapshot_dir: str | Path | None = None,
) -> dict:
    """Run one drum test and return its result mapping (format demcal-drum-result/1).

    Contact model: every bulk test's (`bulk.contact.contact_model`); drum wall friction
    max(1, mu_s), max(1, mu_r) (the pedestal's rule), end walls frictionless. Phases: settle
    (drum at rest, until E_kin < rest_ratio E_ref and at least the free-fall time of the drum
    diameter), rotate (omega = Fr sqrt(g / R); the AoR sampled every check_interval steps in
    windows of steady_window revolutions, until two successive window means differ by less
    than steady_tolerance), measure (until measure_windows windows from the first of that
    pair are complete; `aor` is their mean). Timeouts, blow-ups and exceptions become statuses
    `timeout`, `unstable`, `error`; only invalid parameters raise ConfigError.
    """
    config = config or DrumConfig()
    params = validate_parameters(parameters)
    log = log or logger.info
    psd = material.psd
    geometry, omega, fraction = drum_setup(material, config)
    dt = collision_time(material, config) * config.dt_fraction
    wall_start, cpu_start = time.perf_counter(), time.process_time()
    result = {
        "format": FORMAT,
        "status": "ok",
        "reason": "",
        "limit": None,
        "phase": "insert",
        "parameters": params,
        "seed": int(seed),
        "aor": None,
        "aor_std": None,
        "aor_profile": None,
        "aor_surface": None,
        "aor_surface_std": None,
        "aor_surface_reason": "",
        "aor_windows": [],
        "steady_time": None,
        "particles_inserted": 0,
        "particles_kept": 0,
        "sim_time": {"settle": 0.0, "rotate": 0.0, "measure": 0.0, "total": 0.0},
        "revolutions": 0.0,
        "wall_time": 0.0,
        "cpu_time": 0.0,
        "particle_timesteps_per_second": 0.0,
        "startup_time": 0.0,
        "steps": 0,
        "time_step": dt,
        "contact_law": contact_law(material, config),
        "geometry": {
            "drum_radius": geometry.radius,
            "drum_depth": geometry.depth,
            "angular_velocity": omega,
            "d50": psd.d50,
            "d_num50": psd.d_num50,
            "d_min": psd.d_min,
            "d_max": psd.d_max,
        },
        "material": {"name": material.name, "path": material.path},
        "drum_config": config.as_dict(),
        "demcal_version": __version__,
        "engine_hash": fingerprint.drum_engine_hash(),
        "numerics": fingerprint.numerics(),
    }
    run = None
    try:
        from demcal.dem import Simulation

        result["startup_time"] = warm_up_engine()
        positions, radii, depth = insert_in_drum(psd, geometry, fraction, int(seed))
        result["particles_inserted"] = len(radii)
        result["geometry"]["drum_depth"] = depth
        mu_s, mu_r = params["sliding_friction"], params["rolling_friction"]
        frictions = wall_frictions(material, config, mu_s, mu_r)
        if (config.end_walls, config.drum_wall) != ("frictionless", "rough"):
            # recorded when not MercuryDPM's walls (default results keep their fields)
            result["walls"] = {name: list(mu) for name, mu in frictions.items()}
        sim = Simulation(
            positions,
            radii,
            material.density,
            contact_model(material, params, config),
            _walls(geometry, depth, frictions),
            dt,
            gravity=(0.0, 0.0, -GRAVITY),
            threads=config.threads,
            max_overlap_fraction=config.max_overlap_fraction,
        )
        fall = math.sqrt(2.0 * 2.0 * geometry.radius / GRAVITY)
        run = PhaseRunner(sim, config, fall, log, wall_start)
        result["phase"] = "settle"
        result["sim_time"]["settle"] = run.until_rest("settle")

        result["phase"] = run.phase = "rotate"
        sim.set_drum_speed(omega)
        start = run.phase_start = sim.time
        period = 2.0 * math.pi / omega
        window = max(2, math.ceil(config.steady_window * period / (config.check_interval * dt)))
        aor, profile, surface, steady = [], [], [], None
        while steady is None or len(aor) < (steady + config.measure_windows) * window:
            run.advance()
            positions, radii = np.asarray(sim.positions), np.asarray(sim.radii)
            aor.append(aor_center_of_mass(positions, np.asarray(sim.masses)))
            profile.append(aor_profile(positions, radii, geometry.radius))
            surface.append(
                aor_surface(positions, radii, geometry.radius, depth, config.surface_band)
            )
            if steady is None and len(aor) % window == 0:
                means = window_means(np.array(aor), window)
                steady = steady_start(means, config.steady_tolerance)
                if steady is not None:
                    result["steady_time"] = steady * window * config.check_interval * dt
                    result["sim_time"]["rotate"] = sim.time - start
                    result["phase"] = run.phase = "measure"
                    run.phase_start = sim.time
        result["sim_time"]["measure"] = sim.time - run.phase_start
        used = slice(steady * window, (steady + config.measure_windows) * window)
        means = window_means(np.array(aor[used]), window)
        top = [angle for angle in profile[used] if angle is not None]
        result.update(
            phase="done",
            aor=float(np.mean(aor[used])),
            aor_std=float(np.std(means)),
            aor_windows=[float(mean) for mean in window_means(np.array(aor), window)],
            aor_profile=float(np.mean(top)) if top else None,
            **surface_summary(surface[used], window),
        )
        if config.aor_measure == "surface" and result["aor_surface"] is None:
            reason = f"aor_measure surface: {result['aor_surface_reason']}"
            result.update(status="error", reason=reason)
        if config.snapshot and snapshot_dir is not None:
            result["snapshot"] = _write_snapshot(
                sim, geometry.radius, depth, config.surface_band, result, snapshot_dir
            )
    except Stop as stop:
        result.update(status=stop.status, reason=stop.reason, limit=stop.limit)
        result["sim_time"][run.phase] = run.sim.time - run.phase_start
    except Exception as exc:  # a failed run is data: record it, do not crash
        result.update(status="error", reason=error_reason(exc))
    if run is not None:
        rotating = result["sim_time"]["rotate"] + result["sim_time"]["measure"]
        result["revolutions"] = rotating * omega / (2.0 * math.pi)
    return finish(result, run, wall_start, (*AOR_FIELDS, *SURFACE_FIELDS), cpu_start)


def _write_snapshot(
    sim, radius: float, depth: float, band: float, result: dict, directory: str | Path
) -> dict:
    from demcal.bulk.snapshot import write_vtp
    from demcal.drum.snapshot import write_drum_view

    directory = Path(directory)
    positions, radii = np.asarray(sim.positions), np.asarray(sim.radii)
    write_vtp(directory / "drum.vtp", positions, radii, np.asarray(sim.velocities))
    title = snapshot_title(result, "drum_config", len(radii))
    masses = np.asarray(sim.masses)
    write_drum_view(directory / "drum.png", positions, radii, masses, radius, title, depth, band)
    return {"vtk": str(directory / "drum.vtp"), "png": str(directory / "drum.png")}
