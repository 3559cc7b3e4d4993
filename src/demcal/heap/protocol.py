"""The heap test: insert, fill, release, settle, measure (MercuryDPM's calibration heap).

>>> from demcal.materials import load_material
>>> material = load_material("config/materials/limestone.yaml")
>>> params = dict(restitution=0.5, sliding_friction=0.5, rolling_friction=0.1, bond_number=0)
>>> result = run_heap_test(material, params, seed=1, config=HeapConfig(size_factor=4))
>>> result["status"], result["particles_kept"] > 0  # doctest: +SKIP
('ok', True)
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from demcal import __version__, fingerprint
from demcal.bulk.contact import GRAVITY, collision_time, contact_law, contact_model
from demcal.bulk.insertion import insert_particles
from demcal.bulk.parameters import validate_parameters
from demcal.bulk.phases import PhaseRunner, Stop, error_reason, finish, warm_up_engine
from demcal.bulk.snapshot import snapshot_title
from demcal.heap.config import HeapConfig
from demcal.heap.geometry import HeapGeometry
from demcal.heap.measure import aor_center_of_mass, aor_profile
from demcal.heap.result import FORMAT
from demcal.materials import Material

logger = logging.getLogger("demcal.heap")


def _measure(sim, radius: float) -> tuple[float, float | None]:
    positions, radii = np.asarray(sim.positions), np.asarray(sim.radii)
    return (
        aor_center_of_mass(positions, np.asarray(sim.masses), radius),
        aor_profile(positions, radii, radius),
    )


def _top(sim) -> float | None:
    """Height of the highest grain top (z + r, metres): the column's at the end of the fill,
    the heap's at the end; a heap whose top reaches its column's was capped by the fill."""
    if sim.n_particles == 0:
        return None
    return float(np.max(np.asarray(sim.positions)[:, 2] + np.asarray(sim.radii)))


def run_heap_test(
    material: Material,
    parameters: dict,
    seed: int,
    config: HeapConfig | None = None,
    log: Callable[[str], None] | None = None,
    snapshot_dir: str | Path | None = None,
) -> dict:
    """Run one heap test and return its result mapping (format demcal-heap-result/1).

    Contact model: `bulk.contact.contact_model` (k and gamma from material.collision_time and
    e for two particles of the smallest PSD diameter; adhesion F_max = Bo g m_a with m_a from
    config.adhesion_mass, default MercuryDPM's rho 4/3 pi d50^3); pedestal friction
    max(1, mu_s), max(1, mu_r); casing frictionless. Timeouts, blow-ups and unexpected
    exceptions become statuses `timeout`, `unstable`, `error` (never raised); only invalid
    parameters raise ConfigError. With `snapshot_dir` (and config.snapshot) the final
    heap is written there as heap.vtp and heap.png. The engine is warmed up first
    (`warm_up_engine`, field `startup_time`), so `particle_timesteps_per_second` counts time
    stepping only; a timeout names its limit in `limit`.
    """
    config = config or HeapConfig()
    params = validate_parameters(parameters)
    log = log or logger.info
    psd = material.psd
    geometry = HeapGeometry.from_psd(psd, config.size_factor, config.fill_height)
    wall_start, cpu_start = time.perf_counter(), time.process_time()
    result = {
        "format": FORMAT,
        "status": "ok",
        "reason": "",
        "phase": "insert",
        "parameters": params,
        "seed": int(seed),
        "aor": None,
        "aor_first": None,
        "aor_profile": None,
        "aor_measurements": 0,
        "particles_inserted": 0,
        "particles_kept": 0,
        "sim_time": {"fill": 0.0, "settle": 0.0, "measure": 0.0, "total": 0.0},
        "wall_time": 0.0,
        "cpu_time": 0.0,
        "particle_timesteps_per_second": 0.0,
        "startup_time": 0.0,
        "limit": None,
        "steps": 0,
        "geometry": {
            "pedestal_radius": geometry.radius,
            "fill_height": geometry.height,
            "d50": psd.d50,
            "d_num50": psd.d_num50,
            "d_min": psd.d_min,
            "d_max": psd.d_max,
        },
        "time_step": collision_time(material, config) * config.dt_fraction,
        "contact_law": contact_law(material, config),
        "material": {"name": material.name, "path": material.path},
        "heap_config": config.as_dict(),
        "demcal_version": __version__,
        "engine_hash": fingerprint.engine_hash(),
        "numerics": fingerprint.numerics(),
    }
    run = None
    try:
        from demcal.dem import Casing, Pedestal, Simulation, Walls

        # JIT compilation or numba-cache loading is startup, not engine speed.
        result["startup_time"] = warm_up_engine()
        packing = insert_particles(psd, geometry, config.solid_fraction, int(seed))
        result["particles_inserted"] = len(packing.radii)
        result["geometry"]["fill_height"] = packing.height
        mu_s, mu_r = params["sliding_friction"], params["rolling_friction"]
        model = contact_model(material, params, config)
        walls = Walls(
            planes=(),
            pedestal=Pedestal(
                radius=geometry.radius,
                sliding_friction=max(1.0, mu_s),
                rolling_friction=max(1.0, mu_r),
            ),
            casing=Casing(radius=geometry.radius),
        )
        sim = Simulation(
            packing.positions,
            packing.radii,
            material.density,
            model,
            walls,
            result["time_step"],
            gravity=(0.0, 0.0, -GRAVITY),
            threads=config.threads,
            max_overlap_fraction=config.max_overlap_fraction,
        )
        # Rest also needs the free-fall time of the fill height, so a bed that has not yet
        # started to move (E_kin ~ 0 right after insertion or release) is not taken as settled.
        run = PhaseRunner(
            sim, config, float(np.sqrt(2.0 * packing.height / GRAVITY)), log, wall_start
        )
        result["phase"] = "fill"
        result["sim_time"]["fill"] = run.until_rest("fill")
        result["geometry"]["column_top"] = _top(sim)

        result["phase"] = "settle"
        sim.remove_casing()
        sim.set_deletion_plane(z=0.0)
        result["sim_time"]["settle"] = run.until_rest("settle")

        result["phase"] = run.phase = "measure"
        start = run.phase_start = sim.time
        first, profile = _measure(sim, geometry.radius)
        last, count = first, 1
        while sim.time - start < config.measure_window - 1e-12:
            if run.advance():
                last, profile = _measure(sim, geometry.radius)
                count += 1
        result["sim_time"]["measure"] = sim.time - start
        result["geometry"]["heap_top"] = _top(sim)
        result.update(
            phase="done", aor=last, aor_first=first, aor_profile=profile, aor_measurements=count
        )
        if config.snapshot and snapshot_dir is not None:
            result["snapshot"] = _write_snapshot(sim, geometry.radius, result, snapshot_dir)
    except Stop as stop:
        result.update(status=stop.status, reason=stop.reason, limit=stop.limit)
        result["sim_time"][run.phase] = run.sim.time - run.phase_start
    except Exception as exc:  # a failed run is data: record it, do not crash
        result.update(status="error", reason=error_reason(exc))
    return finish(result, run, wall_start, ("aor", "aor_first", "aor_profile"), cpu_start)


def _write_snapshot(sim, radius: float, result: dict, directory: str | Path) -> dict:
    from demcal.bulk.snapshot import write_vtp
    from demcal.heap.snapshot import write_side_view

    directory = Path(directory)
    positions = np.asarray(sim.positions)
    radii = np.asarray(sim.radii)
    write_vtp(directory / "heap.vtp", positions, radii, np.asarray(sim.velocities))
    title = snapshot_title(result, "heap_config", len(radii))
    write_side_view(
        directory / "heap.png",
        positions,
        radii,
        radius,
        result["aor"],
        title,
    )
    return {"vtk": str(directory / "heap.vtp"), "png": str(directory / "heap.png")}
