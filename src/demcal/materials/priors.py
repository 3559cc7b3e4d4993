"""What a material file says is already known of a parameter: its prior (`priors:`).

Per parameter, one of (config/README.md, "Priors: what you already know"):

- `{value: x}`: **fixed** at x (a drop test gave the restitution): never sampled, every sample
  file's column holds x, the posterior has it as a constant;
- `{normal: {mean: m, std: s}}`: a normal N(m, s^2);
- `{lognormal: {median: m, sigma: s}}`: log(theta) ~ N(log m, s^2) (s is the std of the log);
- absent: uniform on the parameter's range, as before priors existed.

A normal or log-normal is truncated to the parameter's range of the box it is used in (the
surrogate_ranges for the surrogates and the posterior, an attempt's box for its GrainLearning
study). `Prior` is the four parameters' priors over one box: its inverse CDF per parameter
(`from_unit`) maps points of the unit cube to prior draws, which is how every sampler honours
it; `log_density` and `weight` are its density and its density relative to its peak.

>>> prior = Prior.over([0.5, 0, 0, 0], [1, 1, 1, 1], {"restitution": ParameterPrior.fixed(0.6)})
>>> prior.from_unit([[0.0, 0.5, 0.5, 1.0]]).tolist()
[[0.6, 0.5, 0.5, 1.0]]
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.stats import norm, truncnorm

from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS

#: The keys of a prior entry, one per kind, as a material file writes them.
KINDS = ("value", "normal", "lognormal")
#: Kind names used in documents (the file's `value` is the kind `fixed`).
KIND_NAMES = {"value": "fixed", "normal": "normal", "lognormal": "lognormal"}
#: A normal or log-normal must keep at least this share of its mass inside the range.
MIN_MASS = 1e-3
#: The prior's central interval reported beside the posterior's (5 % and 95 %).
ENDS = (0.05, 0.95)


@dataclass(frozen=True)
class ParameterPrior:
    """One parameter's prior: kind `uniform`, `fixed` (value), `normal` (mean, std) or
    `lognormal` (median, sigma = the std of log theta). Truncation to [lo, hi] is applied by
    the methods, which take the range."""

    kind: str
    value: float | None = None
    mean: float | None = None
    std: float | None = None
    median: float | None = None
    sigma: float | None = None

    @classmethod
    def fixed(cls, value: float) -> ParameterPrior:
        return cls("fixed", value=float(value))

    @classmethod
    def normal(cls, mean: float, std: float) -> ParameterPrior:
        return cls("normal", mean=float(mean), std=float(std))

    @classmethod
    def lognormal(cls, median: float, sigma: float) -> ParameterPrior:
        return cls("lognormal", median=float(median), sigma=float(sigma))

    def as_given(self) -> dict:
        """The material file's form: {value: x}, {normal: {mean, std}}, {lognormal: {median,
        sigma}}; {} for uniform."""
        if self.kind == "fixed":
            return {"value": self.value}
        if self.kind == "normal":
            return {"normal": {"mean": self.mean, "std": self.std}}
        if self.kind == "lognormal":
            return {"lognormal": {"median": self.median, "sigma": self.sigma}}
        return {}

    def describe(self) -> str:
        """A few words for a report: 'uniform', 'fixed at 0.6', 'normal(0.3, 0.05)', ..."""
        if self.kind == "fixed":
            return f"fixed at {self.value:g}"
        if self.kind == "normal":
            return f"normal(mean {self.mean:g}, std {self.std:g})"
        if self.kind == "lognormal":
            return f"lognormal(median {self.median:g}, sigma {self.sigma:g})"
        return "uniform"

    # ---- the truncated distribution on [lo, hi] ----------------------------------------------

    def _standard(self, lo: float, hi: float):
        """(scipy truncnorm on the normal's scale (x or log x), whether it is on log x)."""
        if self.kind == "normal":
            loc, scale, a, b, log = self.mean, self.std, lo, hi, False
        else:
            loc, scale, log = math.log(self.median), self.sigma, True
            a = -np.inf if lo <= 0.0 else math.log(lo)
            b = math.log(hi) if hi > 0.0 else -np.inf
        return truncnorm((a - loc) / scale, (b - loc) / scale, loc=loc, scale=scale), log

    def mass(self, lo: float, hi: float) -> float:
        """The share of the untruncated normal / log-normal inside [lo, hi] (1 otherwise)."""
        if self.kind not in ("normal", "lognormal"):
            return 1.0
        if self.kind == "normal":
            z = ((lo - self.mean) / self.std, (hi - self.mean) / self.std)
        else:
            log_lo = -np.inf if lo <= 0.0 else math.log(lo)
            log_hi = -np.inf if hi <= 0.0 else math.log(hi)
            z = ((log_lo - math.log(self.median)) / self.sigma,
                 (log_hi - math.log(self.median)) / self.sigma)  # fmt: skip
        # the upper tail for z > 0 keeps precision far from the mean
        if z[0] > 0.0:
            return float(norm.sf(z[0]) - norm.sf(z[1]))
        return float(norm.cdf(z[1]) - norm.cdf(z[0]))

    def ppf(self, u: np.ndarray, lo: float, hi: float) -> np.ndarray:
        """Inverse CDF of the prior truncated to [lo, hi] at u in [0, 1]."""
        u = np.asarray(u, dtype=float)
        if self.kind == "fixed":
            return np.full(u.shape, self.value)
        if self.kind == "uniform" or hi <= lo:
            return lo + u * (hi - lo)
        dist, log = self._standard(lo, hi)
        x = dist.ppf(u)
        return np.clip(np.exp(x) if log else x, lo, hi)

    def logpdf(self, x: np.ndarray, lo: float, hi: float) -> np.ndarray:
        """Log density of the truncated prior at x (-inf outside [lo, hi]; 0 when fixed)."""
        x = np.asarray(x, dtype=float)
        if self.kind == "fixed" or hi <= lo:
            return np.zeros(x.shape)
        inside = (x >= lo) & (x <= hi)
        if self.kind == "uniform":
            return np.where(inside, -math.log(hi - lo), -np.inf)
        dist, log = self._standard(lo, hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            if log:
                value = dist.logpdf(np.log(x)) - np.log(x)
            else:
                value = dist.logpdf(x)
        return np.where(inside, value, -np.inf)

    def mode(self, lo: float, hi: float) -> float:
        """Where the truncated density peaks (its densities are unimodal in x)."""
        if self.kind == "normal":
            return float(np.clip(self.mean, lo, hi))
        if self.kind == "lognormal":
            return float(np.clip(self.median * math.exp(-(self.sigma**2)), lo, hi))
        return float(lo if self.kind != "fixed" else self.value)


UNIFORM = ParameterPrior("uniform")


def _number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def parse_prior(name: str, entry: object, file: object) -> ParameterPrior:
    """One entry of `priors:` (the schema has checked its keys, types and signs): exactly one
    kind."""
    key = f"priors.{name}"
    given = [kind for kind in KINDS if isinstance(entry, Mapping) and kind in entry]
    if not isinstance(entry, Mapping) or len(given) != 1:
        raise ConfigError(
            file,
            key,
            entry,
            "exactly one of {value: x} (fixed), {normal: {mean, std}} or {lognormal: "
            "{median, sigma}} (leave the parameter out for a uniform prior on its range)",
        )
    kind = given[0]
    spec = entry[kind]
    if kind == "value":
        return ParameterPrior.fixed(spec)
    if kind == "normal":
        return ParameterPrior.normal(spec["mean"], spec["std"])
    return ParameterPrior.lognormal(spec["median"], spec["sigma"])


def parse_priors(data: Mapping, file: object) -> dict[str, ParameterPrior]:
    """The `priors:` mapping of a material (checked against the schema): the given ones, in
    PARAMETERS order; at most three of the four fixed (something must be calibrated)."""
    given = data.get("priors") or {}
    priors = {p: parse_prior(p, given[p], file) for p in PARAMETERS if p in given}
    fixed = [p for p, prior in priors.items() if prior.kind == "fixed"]
    if len(fixed) == len(PARAMETERS):
        raise ConfigError(
            file,
            "priors",
            {p: priors[p].as_given() for p in fixed},
            f"at most {len(PARAMETERS) - 1} fixed parameters (one at least is calibrated)",
        )
    return priors


def check_within(priors: Mapping[str, ParameterPrior], lo, hi, file: object, box_key: str) -> None:
    """Every prior fits the box [lo, hi] named `box_key` (e.g. surrogate_ranges): a fixed
    value inside its range, a normal / log-normal with at least MIN_MASS of its mass there."""
    for j, name in enumerate(PARAMETERS):
        prior = priors.get(name)
        if prior is None:
            continue
        a, b = float(lo[j]), float(hi[j])
        where = f"{box_key}.{name} [{a:g}, {b:g}]"
        if prior.kind == "fixed" and not a <= prior.value <= b:
            raise ConfigError(file, f"priors.{name}.value", prior.value, f"a value inside {where}")
        if prior.kind in ("normal", "lognormal"):
            mass = prior.mass(a, b)
            if not mass >= MIN_MASS:
                raise ConfigError(
                    file,
                    f"priors.{name}.{prior.kind}",
                    prior.as_given()[prior.kind],
                    f"a prior with at least {MIN_MASS:g} of its mass inside {where} (it is "
                    f"truncated there; here {mass:.2g})",
                )


@dataclass(frozen=True)
class Prior:
    """The four parameters' priors over the box [lower, upper] (PARAMETERS order)."""

    lower: np.ndarray
    upper: np.ndarray
    parameters: tuple[ParameterPrior, ...]

    @classmethod
    def over(cls, lo, hi, priors: Mapping[str, ParameterPrior] | None = None) -> Prior:
        """The priors given (a material's `priors`; None or {}: uniform) over [lo, hi]."""
        priors = priors or {}
        unknown = sorted(set(priors) - set(PARAMETERS))
        if unknown:
            raise ValueError(f"unknown parameter {unknown[0]!r} in the priors")
        return cls(
            np.asarray(lo, dtype=float),
            np.asarray(hi, dtype=float),
            tuple(priors.get(p, UNIFORM) for p in PARAMETERS),
        )

    @property
    def kinds(self) -> tuple[str, ...]:
        return tuple(p.kind for p in self.parameters)

    @property
    def fixed(self) -> np.ndarray:
        """(4,) bool: the parameters fixed by the prior."""
        return np.array([k == "fixed" for k in self.kinds])

    @property
    def shaped(self) -> np.ndarray:
        """(4,) bool: the parameters with a normal or log-normal prior."""
        return np.array([k in ("normal", "lognormal") for k in self.kinds])

    @property
    def is_uniform(self) -> bool:
        """Uniform on the whole box (no prior given): every method behaves as before."""
        return all(k == "uniform" for k in self.kinds)

    def fixed_values(self) -> dict[int, float]:
        """{column: value} of the fixed parameters."""
        return {j: p.value for j, p in enumerate(self.parameters) if p.kind == "fixed"}

    def fixed_unit(self) -> dict[int, float]:
        """{column: value in the box's unit coordinate} of the fixed parameters."""
        width = np.where(self.upper > self.lower, self.upper - self.lower, 1.0)
        return {j: float((v - self.lower[j]) / width[j]) for j, v in self.fixed_values().items()}

    def fixed_only(self) -> Prior:
        """The same box with only the fixed parameters kept (the others uniform)."""
        kept = tuple(p if p.kind == "fixed" else UNIFORM for p in self.parameters)
        return Prior(self.lower, self.upper, kept)

    def hold_fixed(self, theta: np.ndarray) -> np.ndarray:
        """theta (n, 4) with the fixed columns set to their values exactly."""
        theta = np.array(theta, dtype=float)
        for j, value in self.fixed_values().items():
            theta[:, j] = value
        return theta

    def from_unit(self, unit: np.ndarray) -> np.ndarray:
        """Points u of [0, 1]^4 (n, 4) mapped to prior draws: per parameter the inverse CDF of
        its truncated prior (uniform: lower + u (upper - lower), as `ParameterRanges.from_unit`;
        fixed: the value)."""
        unit = np.atleast_2d(np.asarray(unit, dtype=float))
        columns = [
            p.ppf(unit[:, j], self.lower[j], self.upper[j]) for j, p in enumerate(self.parameters)
        ]
        return np.stack(columns, axis=1)

    def log_density(self, theta: np.ndarray) -> np.ndarray:
        """Sum over the parameters of the truncated priors' log densities at theta (n, 4) (a
        fixed parameter adds 0)."""
        theta = np.atleast_2d(np.asarray(theta, dtype=float))
        total = np.zeros(len(theta))
        for j, p in enumerate(self.parameters):
            total = total + p.logpdf(theta[:, j], self.lower[j], self.upper[j])
        return total

    def weight(self, theta: np.ndarray) -> np.ndarray:
        """The prior density at theta relative to its peak on the box, in [0, 1] (uniform and
        fixed parameters count 1): how plausible the prior finds a point."""
        theta = np.atleast_2d(np.asarray(theta, dtype=float))
        log_w = np.zeros(len(theta))
        for j, p in enumerate(self.parameters):
            if p.kind in ("normal", "lognormal"):
                lo, hi = self.lower[j], self.upper[j]
                peak = p.logpdf(np.array([p.mode(lo, hi)]), lo, hi)[0]
                log_w = log_w + p.logpdf(theta[:, j], lo, hi) - peak
        return np.exp(np.minimum(log_w, 0.0))

    def quantiles(self, q) -> np.ndarray:
        """(len(q), 4): the truncated priors' quantiles."""
        return self.from_unit(np.repeat(np.atleast_1d(np.asarray(q, dtype=float))[:, None], 4, 1))

    def document(self) -> dict:
        """Per parameter: kind, the file's form (`given`, absent for uniform), the range it is
        truncated to and its 5 % / 95 % points with their width as a fraction of the range (a
        uniform prior's is 0.9, a fixed one's 0)."""
        q = self.quantiles(ENDS)
        width = np.where(self.upper > self.lower, self.upper - self.lower, 1.0)
        out = {}
        for j, (name, p) in enumerate(zip(PARAMETERS, self.parameters, strict=True)):
            out[name] = {
                "kind": p.kind,
                **({"given": p.as_given()} if p.kind != "uniform" else {}),
                "range": [float(self.lower[j]), float(self.upper[j])],
                "p05": float(q[0, j]),
                "p95": float(q[1, j]),
                "width90_fraction": float((q[1, j] - q[0, j]) / width[j]),
            }
        return out


def document_priors(document: Mapping | None) -> dict[str, ParameterPrior]:
    """The priors a posterior document's `prior` block states ({} without one: uniform)."""
    priors = {}
    for name, entry in ((document or {}).get("prior") or {}).items():
        given = entry.get("given")
        if given:
            priors[name] = parse_prior(name, given, "<posterior document>")
    return priors
