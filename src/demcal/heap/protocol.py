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
import traceback
from collections.abc import Callable
from pathlib import Path

import numpy as np

from demcal import __version__, fingerprint
from demcal.heap.config import HeapConfig, validate_parameters
from demcal.heap.geometry import HeapGeometry, insert_particles
from demcal.heap.measure import aor_center_of_mass, aor_profile
from demcal.heap.result import FORMAT
from demcal.materials import Material

GRAVITY = 9.81
logger = logging.getLogger("demcal.heap")


class Stop(Exception):
    """Ends a run early with a status (timeout or unstable); caught by the protocol (the heap's
    run_heap_test, the drum's run_drum_test). `limit` names the limit of a timeout
    (max_sim_time or max_wall_time)."""

    def __init__(self, status: str, reason: str, limit: str | None = None):
        super().__init__(reason)
        self.status, self.reason, self.limit = status, reason, limit


class PhaseRunner:
    """Drives one Simulation through the phases, checking energies every check_interval steps.

    `config` needs check_interval, rest_ratio, rest_criterion, max_sim_time and max_wall_time
    (HeapConfig, and the drum's DrumConfig)."""

    def __init__(
        self,
        sim,
        config: HeapConfig,
        rest_time: float,
        log: Callable[[str], None],
        wall_start: float,
    ):
        self.sim, self.config, self.rest_time, self.log = sim, config, rest_time, log
        self.wall_start = wall_start
        self.particle_steps = 0
        self.engine_seconds = 0.0
        self.phase, self.phase_start = "fill", 0.0

    def advance(self) -> bool:
        """Integrate one check interval; return whether the bed is at rest. Raises Stop."""
        sim, cfg = self.sim, self.config
        n, t0 = sim.n_particles, time.perf_counter()
        outcome = sim.run(cfg.check_interval)
        self.engine_seconds += time.perf_counter() - t0
        self.particle_steps += n * outcome.steps_done
        if not outcome.ok:
            raise Stop("unstable", f"{self.phase} at t = {sim.time:.4g} s: {outcome.reason}")
        e = sim.energies()
        reference = e.elastic if cfg.rest_criterion == "elastic" else e.potential
        ratio = e.kinetic / reference if reference > 0 else np.inf
        self.log(
            f"t={sim.time:.5f} s phase={self.phase} particles={sim.n_particles} "
            f"E_kin/E_{cfg.rest_criterion}={ratio:.3e}"
        )
        if not all(np.isfinite([e.kinetic, e.elastic, e.potential])):
            raise Stop("unstable", f"{self.phase} at t = {sim.time:.4g} s: non-finite energy")
        if sim.time > cfg.max_sim_time:
            raise Stop(
                "timeout",
                f"{self.phase}: simulated time {sim.time:.4g} s exceeds "
                f"max_sim_time {cfg.max_sim_time} s",
                "max_sim_time",
            )
        wall = time.perf_counter() - self.wall_start
        if wall > cfg.max_wall_time:
            raise Stop(
                "timeout",
                f"{self.phase}: wall time {wall:.1f} s exceeds max_wall_time {cfg.max_wall_time} s",
                "max_wall_time",
            )
        return sim.n_particles == 0 or e.kinetic < cfg.rest_ratio * reference

    def until_rest(self, phase: str) -> float:
        """Integrate until at rest and at least rest_time into the phase; return its duration."""
        self.phase, self.phase_start = phase, self.sim.time
        while True:
            at_rest = self.advance()
            if at_rest and self.sim.time - self.phase_start >= self.rest_time:
                return self.sim.time - self.phase_start


def error_reason(exc: BaseException) -> str:
    """The `reason` of an `error` result: type, message and the source line that raised."""
    where = traceback.extract_tb(exc.__traceback__)[-1]
    return f"{type(exc).__name__}: {exc} ({Path(where.filename).name}:{where.lineno})"


def contact_model(material: Material, parameters: dict, config: HeapConfig):
    """The heap test's `ContactModel`: k and gamma from the collision time and e for two
    particles of the smallest PSD diameter (m_ref = rho pi d_min^3 / 6); adhesion limit
    F_max = Bo g m_a with m_a from `config.adhesion_mass` (`HeapConfig.adhesion_reference_mass`:
    rho 4/3 pi d50^3 for "mercurydpm", 8x rho pi d50^3 / 6 of "d50_particle")."""
    from demcal.dem import ContactModel

    psd = material.psd
    return ContactModel.from_collision(
        collision_time=material.collision_time,
        restitution=parameters["restitution"],
        reference_mass=material.particle_mass(psd.d_min),
        sliding_friction=parameters["sliding_friction"],
        rolling_friction=parameters["rolling_friction"],
        adhesion_force=parameters["bond_number"]
        * GRAVITY
        * config.adhesion_reference_mass(material.density, psd.d50),
    )


def warm_up_engine() -> float:
    """Compile, or load from numba's cache, every kernel a heap run uses (`demcal.dem.warm_up`)
    so that the stepping that follows measures the engine alone; return the seconds it took."""
    from demcal.dem import warm_up

    return warm_up()


def _measure(sim, radius: float) -> tuple[float, float | None]:
    positions, radii = np.asarray(sim.positions), np.asarray(sim.radii)
    return (
        aor_center_of_mass(positions, np.asarray(sim.masses), radius),
        aor_profile(positions, radii, radius),
    )


def run_heap_test(
    material: Material,
    parameters: dict,
    seed: int,
    config: HeapConfig | None = None,
    log: Callable[[str], None] | None = None,
    snapshot_dir: str | Path | None = None,
) -> dict:
    """Run one heap test and return its result mapping (format demcal-heap-result/1).

    Contact model: `contact_model` (k and gamma from material.collision_time and e for two
    particles of the smallest PSD diameter; adhesion F_max = Bo g m_a with m_a from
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
    geometry = HeapGeometry.from_psd(psd, config.size_factor)
    wall_start = time.perf_counter()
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
        "time_step": material.collision_time * config.dt_fraction,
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
    return finish(result, run, wall_start, ("aor", "aor_first", "aor_profile"))


def finish(result: dict, run: PhaseRunner | None, wall_start: float, aor_fields) -> dict:
    """Close a result: AoR fields null unless ok; particles kept, steps, total simulated time
    and engine speed from the runner (if the run got that far); wall time since wall_start."""
    if result["status"] != "ok":
        result.update(dict.fromkeys(aor_fields))
    if run is not None:
        result["particles_kept"] = int(run.sim.n_particles)
        result["steps"] = int(run.sim.step_count)
        result["sim_time"]["total"] = float(run.sim.time)
        if run.engine_seconds > 0:
            result["particle_timesteps_per_second"] = run.particle_steps / run.engine_seconds
    result["wall_time"] = time.perf_counter() - wall_start
    return result


def snapshot_title(result: dict, config_key: str, particles: int) -> str:
    """Title of a snapshot picture: material, parameters, seed, size factor, particles."""
    p = result["parameters"]
    return (
        f"{result['material']['name']}: e={p['restitution']:g}, "
        f"mu_s={p['sliding_friction']:g}, mu_r={p['rolling_friction']:g}, "
        f"Bo={p['bond_number']:g}, seed {result['seed']}, "
        f"f={result[config_key]['size_factor']:g}, {particles} particles"
    )


def _write_snapshot(sim, radius: float, result: dict, directory: str | Path) -> dict:
    from demcal.heap.snapshot import write_side_view, write_vtp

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
