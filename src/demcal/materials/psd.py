"""Particle size distributions: a cumulative-volume table or a log-normal, sampled by number.

A PSD measured by laser diffraction gives the cumulative *volume* fraction Q3(d). Particles are
inserted one by one, so diameters are drawn from the *number* distribution

    q0(d) = q3(d) d^-3 / int q3(x) x^-3 dx,

which makes the inserted solid volume follow Q3. All diameters are in metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

#: Lowest diameter a table extension may reach, as a fraction of the first table diameter.
MIN_DIAMETER_FRACTION = 0.1
#: A log-normal PSD is truncated at median * gsd^(+-LOGNORMAL_TAIL) of its own basis.
LOGNORMAL_TAIL = 3.0


def _elementwise(function, x) -> np.ndarray:
    """`function` (a scalar `math` function) applied to every value of x, as a float64 array."""
    values = np.asarray(x, dtype=np.float64)
    return np.fromiter(map(function, values.ravel()), np.float64, values.size).reshape(values.shape)


@dataclass(frozen=True)
class TablePSD:
    """Piecewise-linear cumulative volume fraction Q3 through (diameter, fraction) nodes.

    `diameters` (m) strictly increasing and `fractions` (0..1) non-decreasing span Q3 = 0 to 1:
    `from_table` extends the first and last measured segments linearly to 0 % and 100 %
    (stopping at MIN_DIAMETER_FRACTION * first diameter). On a segment [a, b] the volume density
    q3 = s is constant, so the number density is s d^-3 and its cumulative integral
    s/2 (a^-2 - d^-2) inverts in closed form: d = (a^-2 - u (a^-2 - b^-2))^(-1/2).

    >>> psd = TablePSD.from_table([97, 138, 194], [10, 50, 90])
    >>> round(psd.d50 * 1e6, 1), round(psd.d_min * 1e6, 2), round(psd.d_max * 1e6, 1)
    (138.0, 86.75, 208.0)
    """

    diameters: tuple[float, ...]
    fractions: tuple[float, ...]
    _segment_weights: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        d = np.asarray(self.diameters, dtype=np.float64)
        q = np.asarray(self.fractions, dtype=np.float64)
        a, b = d[:-1], d[1:]
        slope = np.diff(q) / (b - a)
        # Number of particles per unit volume fraction on each segment, up to a common factor.
        weights = slope / 2.0 * (1.0 / (a * a) - 1.0 / (b * b))
        object.__setattr__(self, "_segment_weights", weights / weights.sum())

    @classmethod
    def from_table(cls, diameters_um, cumulative_percent) -> TablePSD:
        """Build from measured points (micrometres, percent), extending the ends to 0 and 100 %."""
        d = [float(x) * 1e-6 for x in diameters_um]
        q = [float(p) / 100.0 for p in cumulative_percent]
        if q[0] > 0.0:
            slope = (q[1] - q[0]) / (d[1] - d[0])
            d_zero = d[0] - q[0] / slope if slope > 0 else 0.0
            d.insert(0, max(d_zero, MIN_DIAMETER_FRACTION * d[0]))
            q.insert(0, 0.0)
        if q[-1] < 1.0:
            slope = (q[-1] - q[-2]) / (d[-1] - d[-2])
            d.append(d[-1] + (1.0 - q[-1]) / slope if slope > 0 else 2.0 * d[-1])
            q.append(1.0)
        # A flat segment (zero slope) holds no particles; keep nodes strictly increasing in d.
        return cls(tuple(d), tuple(q))

    @property
    def d_min(self) -> float:
        return self.diameters[0]

    @property
    def d_max(self) -> float:
        return self.diameters[-1]

    @property
    def d50(self) -> float:
        """Volume-based median: Q3(d50) = 0.5 by linear interpolation."""
        return self.volume_quantile(0.5)

    @property
    def d_num50(self) -> float:
        """Number-based median: Q0(d_num50) = 0.5."""
        return float(self._number_quantile(np.array([0.5]))[0])

    def volume_quantile(self, p: float) -> float:
        """Diameter below which the fraction p of the solid volume lies."""
        q = np.asarray(self.fractions)
        # Interpolating d(Q) needs strictly increasing Q: drop nodes of zero-width segments.
        keep = np.concatenate(([True], np.diff(q) > 0))
        return float(np.interp(p, q[keep], np.asarray(self.diameters)[keep]))

    def cumulative_volume(self, d) -> np.ndarray:
        """Q3(d), the volume fraction of particles smaller than d (0..1)."""
        return np.interp(d, self.diameters, self.fractions)

    def _number_quantile(self, u: np.ndarray) -> np.ndarray:
        cumulative = np.concatenate(([0.0], np.cumsum(self._segment_weights)))
        last = len(self._segment_weights) - 1
        segment = np.clip(np.searchsorted(cumulative, u, side="right") - 1, 0, last)
        a = np.asarray(self.diameters)[segment]
        b = np.asarray(self.diameters)[segment + 1]
        weight = self._segment_weights[segment]
        local = np.where(
            weight > 0, (u - cumulative[segment]) / np.where(weight > 0, weight, 1.0), 0.0
        )
        # Only IEEE-exact operations (*, /, sqrt): numpy's power is CPU-dispatched and rounds
        # differently with AVX-512, which would make the packing depend on the CPU.
        inv_a2, inv_b2 = 1.0 / (a * a), 1.0 / (b * b)
        return 1.0 / np.sqrt(inv_a2 - np.clip(local, 0.0, 1.0) * (inv_a2 - inv_b2))

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Draw n diameters (m) from the number distribution."""
        return self._number_quantile(rng.random(n))


@dataclass(frozen=True)
class LogNormalPSD:
    """Log-normal PSD of median `median` (m) and geometric standard deviation `gsd`.

    `basis` says which distribution the median refers to. With s = ln(gsd), the number and
    volume medians are related by d_v = d_n exp(3 s^2) (Hatch-Choate). Both distributions are
    truncated at the basis median * gsd^(+-3) so d_min and d_max are finite.
    """

    median: float
    gsd: float
    basis: str = "volume"

    @property
    def _sigma(self) -> float:
        return math.log(self.gsd)

    @property
    def _number_median(self) -> float:
        if self.basis == "number":
            return self.median
        return self.median * math.exp(-3.0 * self._sigma**2)

    @property
    def _volume_median(self) -> float:
        return self._number_median * math.exp(3.0 * self._sigma**2)

    @property
    def d_min(self) -> float:
        return self.median * self.gsd**-LOGNORMAL_TAIL

    @property
    def d_max(self) -> float:
        return self.median * self.gsd**LOGNORMAL_TAIL

    def _cdf(self, median: float, d) -> np.ndarray:
        # scipy.special costs less to import than scipy.stats; its ndtr/ndtri are not
        # CPU-dispatched, and the logarithms and exponentials go through `math` (one libm
        # call per value) because numpy's own are vectorised per CPU and round differently.
        from scipy.special import ndtr

        z = (_elementwise(math.log, d) - math.log(median)) / self._sigma
        return ndtr(z)

    def _quantile(self, median: float, p) -> np.ndarray:
        from scipy.special import ndtri

        lo, hi = (float(self._cdf(median, x)) for x in (self.d_min, self.d_max))
        z = ndtri(lo + np.asarray(p, dtype=np.float64) * (hi - lo))
        return median * _elementwise(math.exp, self._sigma * z)

    @property
    def d50(self) -> float:
        return float(self._quantile(self._volume_median, 0.5))

    @property
    def d_num50(self) -> float:
        return float(self._quantile(self._number_median, 0.5))

    def volume_quantile(self, p: float) -> float:
        return float(self._quantile(self._volume_median, p))

    def cumulative_volume(self, d) -> np.ndarray:
        median = self._volume_median
        lo, hi = (float(self._cdf(median, x)) for x in (self.d_min, self.d_max))
        return np.clip((self._cdf(median, d) - lo) / (hi - lo), 0.0, 1.0)

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Draw n diameters (m) from the truncated number distribution."""
        return self._quantile(self._number_median, rng.random(n))


PSD = TablePSD | LogNormalPSD
