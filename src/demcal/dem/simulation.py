"""The Simulation: particle state (structure of arrays), neighbour list, time loop.

>>> import numpy as np
>>> from demcal.dem import ContactModel, Plane, Simulation, Walls
>>> model = ContactModel.from_collision(collision_time=1e-4, restitution=0.5, reference_mass=1e-8)
>>> floor = Walls(planes=(Plane(point=(0, 0, 0), normal=(0, 0, 1)),))
>>> sim = Simulation(np.array([[0.0, 0.0, 1e-4]]), np.array([1e-4]), 2500.0, model, floor, 5e-6)
>>> sim.run(1000).ok
True
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from dataclasses import dataclass

import numba
import numpy as np

from demcal.dem import integrate, neighbours
from demcal.dem.model import ContactModel, HertzModel
from demcal.dem.walls import Casing, Drum, Pedestal, Walls, pack_walls
from demcal.errors import ConfigError

_MAX_CELLS_PER_PARTICLE = 4
#: Bounds of the adaptive skin, in units of the smallest radius.
_SKIN_MIN, _SKIN_MAX = 0.1, 1.0
#: Cost of a neighbour rebuild per particle, in units of the pair kernel's cost per list entry
#: and step, on the limestone heap fill (N = 4186). docs/benchmarks.md, "Per-kernel cost on a
#: dense heap state", shows 256 ns per particle per rebuild (1.07 ms) and 3.8 ns per list
#: entry, a ratio of 67; this value predates that measurement.
_BUILD_COST = 75.0


@dataclass(frozen=True)
class StepOutcome:
    """Result of Simulation.run: ok is False after a blow-up, with the reason. peak_overlap is
    the largest overlap / smaller radius (pairs and walls) of the steps done: how near the run
    came to max_overlap_fraction."""

    ok: bool
    reason: str
    steps_done: int
    peak_overlap: float = 0.0


@dataclass(frozen=True)
class Energies:
    kinetic: float
    rotational: float
    elastic: float
    potential: float

    @property
    def total(self) -> float:
        return self.kinetic + self.rotational + self.elastic + self.potential


def _array(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    array = np.array(value, dtype=np.float64, order="C")
    if array.shape != shape or not np.isfinite(array).all():
        raise ConfigError(
            "<Simulation>",
            name,
            f"array of shape {array.shape}",
            f"finite numbers of shape {shape}",
        )
    return array


class Simulation:
    """Soft-sphere DEM of spheres with the contact law of `model` between `walls`: a
    ContactModel (the linear law of physics.md) or a HertzModel (Hertz-Mindlin as LIGGGHTS 3.8
    computes it, docs/contact_laws.md).

    Args:
        positions, radii: (N, 3) and (N,) in metres; density: kg/m^3 (scalar or (N,)).
        dt: time step; gravity: acceleration vector; max_overlap_fraction: blow-up threshold
        (overlap / smaller radius). threads: 1 = serial; n > 1 = numba threads over n fixed
        chunks (numba's OpenMP layer; results depend on n, not on the cores available).
        skin: Verlet skin; default None = adaptive (see `_adapt_skin`), starting at half the
        smallest radius and kept between 0.1 and 1 smallest radius; reorder_interval: checked
        but without effect: the particles are sorted in cell order at every neighbour rebuild
        (the one-pass list builder relies on it).

    The state properties are read-only views; change state through `set_state`.
    """

    def __init__(
        self,
        positions,
        radii,
        density,
        model: ContactModel | HertzModel,
        walls: Walls,
        dt: float,
        gravity=(0.0, 0.0, -9.81),
        threads: int = 1,
        max_overlap_fraction: float = 0.5,
        skin: float | None = None,
        velocities=None,
        angular_velocities=None,
        reorder_interval: int = 20,
    ) -> None:
        radii = np.array(radii, dtype=np.float64)
        n = radii.shape[0] if radii.ndim == 1 else -1
        if n < 0 or not (np.isfinite(radii).all() and (radii > 0).all()):
            raise ConfigError("<Simulation>", "radii", radii.shape, "a 1-d array of numbers > 0")
        self._x = _array("positions", positions, (n, 3))
        self._v = _array(
            "velocities", np.zeros((n, 3)) if velocities is None else velocities, (n, 3)
        )
        self._w = _array(
            "angular_velocities",
            np.zeros((n, 3)) if angular_velocities is None else angular_velocities,
            (n, 3),
        )
        rho = np.broadcast_to(np.asarray(density, dtype=np.float64), (n,)).copy()
        if not (np.isfinite(rho).all() and (rho > 0).all()):
            raise ConfigError("<Simulation>", "density", density, "numbers > 0")
        for key, value, ok in (
            ("dt", dt, dt > 0),
            ("max_overlap_fraction", max_overlap_fraction, max_overlap_fraction > 0),
            ("skin", skin, skin is None or skin > 0),
        ):
            if not ok or (value is not None and not math.isfinite(value)):
                raise ConfigError("<Simulation>", key, value, "a number > 0")
        if not isinstance(threads, int) or threads < 1:
            raise ConfigError("<Simulation>", "threads", threads, "an integer >= 1")
        if not isinstance(reorder_interval, int) or reorder_interval < 1:
            raise ConfigError(
                "<Simulation>", "reorder_interval", reorder_interval, "an integer >= 1"
            )
        self._r = radii
        # radii * radii * radii, not radii**3: numpy's power rounds differently per CPU.
        self._m = rho * 4.0 / 3.0 * np.pi * (radii * radii * radii)
        self._inertia = 0.4 * self._m * (radii * radii)
        self._inv_m = 1.0 / self._m
        self._inv_i = 1.0 / self._inertia
        self._ids = np.arange(n, dtype=np.int64)
        self._ext = np.zeros((n, 3))
        self._f = np.zeros((n, 3))
        self._tq = np.zeros((n, 3))
        self._vp = np.zeros((n, 3))  # predicted velocities of the step in progress
        self._wp = np.zeros((n, 3))
        if not isinstance(model, ContactModel | HertzModel):
            raise ConfigError(
                "<Simulation>", "model", type(model).__name__, "a ContactModel or HertzModel"
            )
        self.model = model
        self._law = model.law
        self._cp = model.packed()
        self.dt = float(dt)
        self.gravity = gravity
        self.threads = threads
        self.max_overlap_fraction = float(max_overlap_fraction)
        r_min = radii.min() if n else 1.0
        self.adaptive_skin = skin is None
        self.skin = float(skin) if skin is not None else 0.5 * r_min
        self._skin_range = (_SKIN_MIN * r_min, _SKIN_MAX * r_min)
        self._build_step = 0  # step of the last neighbour build
        self.reorder_interval = reorder_interval
        self._walls = walls.all()
        self._kind, self._geo, self._mu = pack_walls(self._walls)
        self._wxt = np.zeros((n, len(self._walls), 3))
        self._wxr = np.zeros((n, len(self._walls), 3))
        self._wlive = np.ones(n, dtype=np.uint8)  # wall springs may be non-zero
        self._offsets = np.zeros(n + 1, dtype=np.int64)
        self._nbr = np.zeros(0, dtype=np.int64)
        self._xt = np.zeros((0, 3))
        self._xr = np.zeros((0, 3))
        self._live = np.zeros(0, dtype=np.uint8)  # list entries whose springs may be non-zero
        self._wall_worst = 0.0  # largest wall overlap ratio of the pending step
        self._x0 = self._x.copy()
        self._deletion_z: float | None = None
        self._list_stale = True  # positions changed outside the time loop
        self._forces_stale = True  # forces must be re-evaluated before the next step
        self._pending = False  # a step's drift is done, its forces are due
        self._failure = ""
        self.time = 0.0
        self.step_count = 0
        self.rebuilds = 0

    # -- state -------------------------------------------------------------------------------
    @staticmethod
    def _view(a: np.ndarray) -> np.ndarray:
        view = a.view()
        view.flags.writeable = False
        return view

    positions = property(lambda self: self._view(self._x))
    velocities = property(lambda self: self._view(self._v))
    angular_velocities = property(lambda self: self._view(self._w))
    radii = property(lambda self: self._view(self._r))
    masses = property(lambda self: self._view(self._m))
    ids = property(lambda self: self._view(self._ids))
    forces = property(lambda self: self._view(self._f))
    n_particles = property(lambda self: int(self._r.shape[0]))

    @property
    def gravity(self) -> np.ndarray:
        return self._view(self._g)

    @gravity.setter
    def gravity(self, value) -> None:
        self._g = _array("gravity", value, (3,))
        self._forces_stale = True

    @property
    def external_forces(self) -> np.ndarray:
        """Constant force per particle added every step (N, 3); set with set_state."""
        return self._view(self._ext)

    def set_state(
        self, positions=None, velocities=None, angular_velocities=None, external_forces=None
    ) -> None:
        """Replace parts of the state (arrays of shape (N, 3)); contact history is kept."""
        n = self.n_particles
        for name, value in (
            ("positions", positions),
            ("velocities", velocities),
            ("angular_velocities", angular_velocities),
            ("external_forces", external_forces),
        ):
            if value is not None:
                attr = {
                    "positions": "_x",
                    "velocities": "_v",
                    "angular_velocities": "_w",
                    "external_forces": "_ext",
                }[name]
                setattr(self, attr, _array(name, value, (n, 3)))
        self._list_stale |= positions is not None
        self._forces_stale = True

    # -- walls and deletion ----------------------------------------------------------------
    def remove_casing(self) -> None:
        """Remove the casing wall (and its contact history) at once."""
        keep = [k for k, wall in enumerate(self._walls) if not isinstance(wall, Casing)]
        self._walls = [self._walls[k] for k in keep]
        self._kind, self._geo, self._mu = pack_walls(self._walls)
        self._wxt = np.ascontiguousarray(self._wxt[:, keep])
        self._wxr = np.ascontiguousarray(self._wxr[:, keep])
        self._forces_stale = True

    def set_drum_speed(self, angular_velocity: float) -> None:
        """Set the drum's angular velocity omega (rad/s about +y, see `walls.Drum`); the contact
        history is kept, so a bed at rest starts turning with the drum."""
        index = [k for k, wall in enumerate(self._walls) if isinstance(wall, Drum)]
        if not index:
            raise ConfigError("<Simulation>", "drum", None, "a Drum wall (Walls(drum=...))")
        for k in index:
            self._walls[k] = dataclasses.replace(self._walls[k], angular_velocity=angular_velocity)
        self._kind, self._geo, self._mu = pack_walls(self._walls)
        self._forces_stale = True

    def set_deletion_plane(self, z: float | None) -> None:
        """From now on remove particles whose centre is below z (checked at neighbour rebuilds,
        at the end of each run and before energies); None switches deletion off."""
        self._deletion_z = None if z is None else float(z)

    def delete_below(self, z: float) -> int:
        """Remove every particle whose centre is below z now; returns how many were removed."""
        return self._compact(self._x[:, 2] >= z)

    def _compact(self, keep: np.ndarray) -> int:
        removed = int(keep.size - np.count_nonzero(keep))
        if removed:
            remap = np.where(keep, np.cumsum(keep) - 1, -1).astype(np.int64)
            self._permute(np.flatnonzero(keep))
            self._rebuild_list(remap)
            self._forces_stale = True
        return removed

    def _permute(self, index: np.ndarray) -> None:
        for attr in (
            "_x",
            "_v",
            "_w",
            "_vp",
            "_wp",
            "_f",
            "_tq",
            "_r",
            "_m",
            "_inertia",
            "_inv_m",
            "_inv_i",
            "_ids",
            "_ext",
            "_wxt",
            "_wxr",
            "_wlive",
        ):
            setattr(self, attr, np.take(getattr(self, attr), index, axis=0))

    # -- neighbour list --------------------------------------------------------------------
    @property
    def _reach(self) -> float:
        return self.model.adhesion_range + self.skin

    def _adapt_skin(self) -> None:
        """Choose the skin of the next list from the interval that just ended (called when some
        particle moved more than half the skin).

        Per step the pair kernel pays ~c_e per list entry, a rebuild ~c_b per particle. With
        M(s) = M_0 + rho s entries (rho from the current list: its entries beyond reach at the
        last force evaluation, per unit skin) and a rebuild every s / (2 u) steps (u = largest
        displacement per step, from the interval that ended), the cost per step
        c_e (M_0 + rho s) + c_b N 2 u / s is least at s* = sqrt(2 (c_b / c_e) N u / rho). The
        next skin is the geometric mean of the current one and s*, within the bounds. A
        deterministic function of the run's history (no timings), so runs stay reproducible.
        """
        steps = self.step_count - self._build_step
        m = self._nbr.size
        if steps <= 0 or m == 0:
            return
        far = m - int(np.count_nonzero(self._live))
        rho = max(far, 1) / self.skin
        u = 0.5 * self.skin / steps
        best = math.sqrt(2.0 * _BUILD_COST * self.n_particles * u / rho)
        lo, hi = self._skin_range
        self.skin = min(max(math.sqrt(self.skin * best), lo), hi)

    def _rebuild(self, moved: bool = False) -> None:
        """Delete below the deletion plane, then sort in cell order and rebuild the list
        (moved: some particle moved more than half the skin; an adaptive skin is updated)."""
        if moved and self.adaptive_skin:
            self._adapt_skin()
        n = self.n_particles
        remap = np.arange(n, dtype=np.int64)
        if self._deletion_z is not None:
            keep = self._x[:, 2] >= self._deletion_z
            if not keep.all():
                remap = np.where(keep, np.cumsum(keep) - 1, -1).astype(np.int64)
                self._permute(np.flatnonzero(keep))
        self._rebuild_list(remap)

    def _rebuild_list(self, remap: np.ndarray) -> None:
        """Sort the particles in cell order (remap: old list index -> current index, -1 for
        deleted) and build the list in one pass; the springs follow their pairs."""
        n = self.n_particles
        cell_size = 2.0 * (self._r.max() if n else 1.0) + self._reach  # finer cells: slower
        lo, cs, dims = neighbours.make_grid(self._x, cell_size, _MAX_CELLS_PER_PARTICLE * n + 64)
        _, start, order = neighbours.cell_sort(self._x, lo, cs, dims)
        if not np.array_equal(order, np.arange(n)):
            inverse = np.empty_like(order)
            inverse[order] = np.arange(n)
            self._permute(order)
            remap = np.where(remap >= 0, inverse[np.maximum(remap, 0)], -1)
        offsets, nbr = neighbours.ordered_half_list(
            self._x, self._r, self._reach, lo, cs, dims, start, int(1.25 * self._nbr.size) + 8 * n
        )
        self._xt, self._xr, self._live = neighbours.carry_history(
            self._offsets, self._nbr, self._xt, self._xr, self._live, remap, offsets, nbr
        )
        self._offsets, self._nbr = offsets, nbr
        self._x0 = self._x.copy()
        self._build_step = self.step_count
        self._list_stale = False
        self.rebuilds += 1
        if self.threads > 1:
            n = self.n_particles
            self._rows = neighbours.balanced_chunks(offsets, self.threads)
            if getattr(self, "_fb", np.zeros((0, 0))).shape[1] != 3 * n:
                self._fb = np.zeros((self.threads, 3 * n))  # flat spill buffers
                self._tb = np.zeros((self.threads, 3 * n))

    # -- time loop -------------------------------------------------------------------------
    def _state_args(self) -> tuple:
        """Particle state as the kernels take it: (N, 3) arrays as flat views, radii, masses (the
        Hertz law's m*), the body force m g + external force and 1/m, 1/I per component."""
        flat = [
            a.reshape(-1)
            for a in (self._x, self._v, self._w, self._vp, self._wp, self._f, self._tq)
        ]
        body = (self._m[:, None] * self._g + self._ext).reshape(-1)
        im3 = np.repeat(self._inv_m, 3)
        ii3 = np.repeat(self._inv_i, 3)
        return (*flat, self._r, self._m, body, im3, ii3, self._x0.reshape(-1))

    def _list_args(self) -> tuple:
        """Neighbour list, springs (flat), model constants and walls as the kernels take them."""
        return (
            self._offsets,
            self._nbr,
            self._xt.reshape(-1),
            self._xr.reshape(-1),
            self._live,
            self._law,
            self._cp,
            self._kind,
            self._geo,
            self._mu,
            self._wxt.reshape(-1),
            self._wxr.reshape(-1),
            self._wlive,
        )

    def _refresh_forces(self) -> None:
        """Re-evaluate forces at the current time without advancing the springs."""
        if self._list_stale:
            self._rebuild()
        # Between steps the velocities are known at the force time: they serve the dashpots.
        args = (*self._state_args(), *self._list_args())
        if self.threads == 1:
            integrate.refresh_serial(*args)
        else:
            integrate.refresh_chunked(*args, self._rows, self._fb, self._tb)
        self._forces_stale = False

    def run(self, n_steps: int) -> StepOutcome:
        """Advance n_steps time steps; stops early (ok=False) on a blow-up, never raises."""
        if self._failure:
            return StepOutcome(False, self._failure, 0)
        if self.threads > 1:
            numba.set_num_threads(min(self.threads, numba.config.NUMBA_NUM_THREADS))
        if self._forces_stale and not self._pending:
            self._refresh_forces()
        done, peak = 0, 0.0
        while done < n_steps:
            if self._pending and self._list_stale:
                self._rebuild(moved=True)
            args = (
                n_steps - done,
                self._pending,
                *self._state_args(),
                (0.5 * self.skin) ** 2,
                *self._list_args(),
                self.dt,
                self.max_overlap_fraction,
                self._wall_worst,
            )
            if self.threads == 1:
                steps, code, value, self._wall_worst = integrate.run_serial(*args)
            else:
                steps, code, value, self._wall_worst = integrate.run_chunked(
                    *args, self._rows, self._fb, self._tb
                )
            done += steps
            self.step_count += steps
            self.time = self.step_count * self.dt
            self._pending = code == integrate.REBUILD
            if code != integrate.NONFINITE:
                peak = max(peak, value)
            if self._pending:
                self._list_stale = True
            elif code != integrate.DONE:
                self._failure = self._describe(code, value)
                return StepOutcome(False, self._failure, done, peak)
        if self._deletion_z is not None and not self._pending:
            self._compact(self._x[:, 2] >= self._deletion_z)
        return StepOutcome(True, "", done, peak)

    def _describe(self, code: int, value: float) -> str:
        where = f"at step {self.step_count} (t = {self.time:.6g} s)"
        if code == integrate.NONFINITE:
            return f"non-finite state of particle id {self._ids[int(value)]} {where}"
        return (
            f"overlap {value:.3g} x the smaller radius exceeds max_overlap_fraction "
            f"{self.max_overlap_fraction} {where}: too large a time step, or contacts too soft "
            "for the impact"
        )

    def energies(self) -> Energies:
        """Kinetic, rotational, elastic and potential energy (z measured from the pedestal top)."""
        if self._pending:
            raise RuntimeError("energies are defined between steps")  # cannot happen via run()
        if self._deletion_z is not None:
            self._compact(self._x[:, 2] >= self._deletion_z)
        if self._list_stale:
            self._rebuild()
        kinetic_rotational_elastic_potential = integrate.energies(
            self._x,
            self._v,
            self._w,
            self._r,
            self._m,
            self._inertia,
            self._g,
            self._offsets,
            self._nbr,
            self._xt,
            self._xr,
            self._law,
            self._cp,
            self._kind,
            self._geo,
            self._wxt,
            self._wxr,
        )
        return Energies(*kinetic_rotational_elastic_potential)

    def contacts(self) -> int:
        """Number of overlapping particle pairs (for statistics; walls not counted)."""
        if self._list_stale:
            self._rebuild()
        row = np.repeat(np.arange(self.n_particles), np.diff(self._offsets))
        distance = np.linalg.norm(self._x[row] - self._x[self._nbr], axis=1)
        return int(np.count_nonzero(self._r[row] + self._r[self._nbr] - distance > 0))


def warm_up() -> float:
    """Compile (first process) or load from numba's cache (later ones) every serial kernel a heap
    run uses, on a tiny system; returns the seconds it took. Call it before timing runs so that
    particle-timesteps per second count time stepping only."""
    start = time.perf_counter()
    r = 1e-4
    model = ContactModel.from_collision(1e-4, 0.5, 1e-8, 0.5, 0.1, adhesion_force=1e-8)
    walls = Walls(pedestal=Pedestal(8 * r, 1.0, 1.0), casing=Casing(8 * r))
    # A column on the pedestal, one grain against the casing; fast enough to trigger rebuilds.
    x = [[0.0, 0.0, 0.99 * r], [0.0, 0.0, 2.97 * r], [0.5 * r, 0.0, 4.9 * r], [7.1 * r, 0, r]]
    v = [[0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.3, 0.0, -1.0], [1.0, 0.0, 0.0]]
    sim = Simulation(x, [r, r, r, 0.9 * r], 2500.0, model, walls, 1e-6, velocities=v)
    sim.run(40)
    sim.energies()
    sim.contacts()
    sim.remove_casing()
    sim.set_deletion_plane(z=0.0)
    sim.run(40)
    sim.delete_below(1.5 * r)
    sim.energies()
    return time.perf_counter() - start


def _set_threading_layer() -> None:
    # TBB (picked automatically when some package installs it) makes 2 threads slower than 1.
    if "NUMBA_THREADING_LAYER" not in os.environ:
        numba.config.THREADING_LAYER = "omp"
    # Spinning OpenMP threads make threads=2 10-20x slower than serial on a busy machine (a
    # barrier waits for a descheduled thread); passive waiting costs a few % on an idle one.
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    os.environ.setdefault("GOMP_SPINCOUNT", "0")


_set_threading_layer()
