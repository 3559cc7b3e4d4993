"""Driving a run through its phases: energy checks, rest detection, limits, the outcome.

A test's protocol builds its Simulation, then calls `PhaseRunner.until_rest` (or `advance` in
its own loop) per phase; `Stop` ends a run with status timeout or unstable, `error_reason`
words an unexpected exception, and `finish` closes the result mapping.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable
from pathlib import Path

import numpy as np


class Stop(Exception):
    """Ends a run early with a status (timeout or unstable); caught by the test's protocol
    (the heap's run_heap_test, the drum's run_drum_test). `limit` names the limit of a timeout
    (max_sim_time or max_wall_time)."""

    def __init__(self, status: str, reason: str, limit: str | None = None):
        super().__init__(reason)
        self.status, self.reason, self.limit = status, reason, limit


class PhaseRunner:
    """Drives one Simulation through the phases, checking energies every check_interval steps.

    `config` needs check_interval, rest_ratio, rest_criterion, max_sim_time and max_wall_time
    (the heap's HeapConfig, the drum's DrumConfig)."""

    def __init__(
        self,
        sim,
        config,
        rest_time: float,
        log: Callable[[str], None],
        wall_start: float,
    ):
        self.sim, self.config, self.rest_time, self.log = sim, config, rest_time, log
        self.wall_start = wall_start
        self.particle_steps = 0
        self.engine_seconds = 0.0
        #: Per phase: particle-timesteps, neighbour-list rebuilds, the particles at its end and
        #: its peak overlap / smaller radius (how near it came to `unstable`), and the engine's
        #: seconds (apart, being wall clock), so a result says where a run's time went.
        self.phase_cost: dict[str, dict] = {}
        self.phase_seconds: dict[str, float] = {}
        self.phase, self.phase_start = "fill", 0.0

    def advance(self) -> bool:
        """Integrate one check interval; return whether the bed is at rest. Raises Stop."""
        sim, cfg = self.sim, self.config
        n, rebuilds, t0 = sim.n_particles, sim.rebuilds, time.perf_counter()
        outcome = sim.run(cfg.check_interval)
        seconds, steps = time.perf_counter() - t0, n * outcome.steps_done
        self.engine_seconds += seconds
        self.particle_steps += steps
        cost = self.phase_cost.setdefault(
            self.phase, {"particle_steps": 0, "rebuilds": 0, "particles": n, "peak_overlap": 0.0}
        )
        cost["particle_steps"] += steps
        cost["rebuilds"] += sim.rebuilds - rebuilds
        cost["particles"] = int(sim.n_particles)
        cost["peak_overlap"] = max(cost["peak_overlap"], float(outcome.peak_overlap))
        self.phase_seconds[self.phase] = self.phase_seconds.get(self.phase, 0.0) + seconds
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


def warm_up_engine() -> float:
    """Compile, or load from numba's cache, every kernel a run uses (`demcal.dem.warm_up`)
    so that the stepping that follows measures the engine alone; return the seconds it took."""
    from demcal.dem import warm_up

    return warm_up()


def finish(
    result: dict, run: PhaseRunner | None, wall_start: float, aor_fields, cpu_start: float
) -> dict:
    """Close a result: AoR fields null unless ok; particles kept, steps, total simulated time,
    engine speed and the per-phase cost (`phase_cost`: particle-timesteps, neighbour-list
    rebuilds, particles at the phase's end, peak overlap; `phase_engine_seconds`) from the
    runner (if the run got that far); wall time since wall_start (`time.perf_counter`) and
    CPU time since cpu_start (`time.process_time`: this process's, every thread's; one run per
    process at a time, as the workflow's jobs and the studies' workers run them)."""
    if result["status"] != "ok":
        result.update(dict.fromkeys(aor_fields))
    if run is not None:
        result["particles_kept"] = int(run.sim.n_particles)
        result["steps"] = int(run.sim.step_count)
        result["sim_time"]["total"] = float(run.sim.time)
        result["phase_cost"] = run.phase_cost
        result["phase_engine_seconds"] = run.phase_seconds
        if run.engine_seconds > 0:
            result["particle_timesteps_per_second"] = run.particle_steps / run.engine_seconds
    result["wall_time"] = time.perf_counter() - wall_start
    result["cpu_time"] = time.process_time() - cpu_start
    return result
