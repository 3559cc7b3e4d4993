"""The measured observables of a material file (`measurements:`, or the single `measured_aor`).

The names come from one place, the keys of `measurements` in the material schema, and their
order there is the order of every array built here (and the one for table columns, y and W).

A `weight` is an importance: the filter's covariance factor W_j (grainlearning.relative_misfit,
GrainLearning's inv_obs_weight) is 1 / weight_j, so doubling a weight halves that observable's
variance. Only ratios matter (the filter normalises det W = 1).

A measurement is stated in one of three forms (`FORMS`): its `value` (with an optional
`uncertainty`, default 0.5 deg), the lab's `repeats` (>= 2 values), or their summary `mean`,
`std` and `count`. From repeats or a summary the value is their mean and the uncertainty the
standard error of that mean, std / sqrt(n) (the sample std, ddof = 1, of listed repeats);
the Measurement keeps n and the std (`count`, `std`) for the reports.

>>> obs = observables((Measurement("heap_aor", 33.0), Measurement("drum_aor", 38.5, 2.0)))
>>> obs.names, obs.values.tolist(), obs.inverse_weights.tolist()
(('heap_aor', 'drum_aor'), [33.0, 38.5], [1.0, 0.5])
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from demcal import schemas
from demcal.errors import ConfigError

_SCHEMA = schemas.load("material")

#: Every observable a material file may list, in their canonical order.
OBSERVABLES: tuple[str, ...] = tuple(_SCHEMA["properties"]["measurements"]["properties"])

#: The observable `measured_aor` stands for (the heap is the primary test).
PRIMARY = "heap_aor"

_MEASUREMENT = _SCHEMA["$defs"]["measurement"]["properties"]
_DEFAULT_WEIGHT = float(_MEASUREMENT["weight"]["default"])
_DEFAULT_UNCERTAINTY = float(_MEASUREMENT["uncertainty"]["default"])
_MAX_UNCERTAINTY = float(_MEASUREMENT["uncertainty"]["maximum"])

#: The forms of a measurement entry, each with the keys it may give (`weight` goes with any).
FORMS: dict[str, tuple[str, ...]] = {
    "value": ("value", "uncertainty"),
    "repeats": ("repeats",),
    "summary": ("mean", "std", "count"),
}
_ONE_FORM = "one form per measurement: value (and uncertainty), repeats, or mean, std and count"


@dataclass(frozen=True)
class Measurement:
    """One measured observable: name (one of OBSERVABLES), value (degrees), weight (> 0) and
    the measurement's own standard uncertainty (degrees).

    From repeats (or their summary) `value` is their mean, `uncertainty` its standard error
    std / sqrt(count), and `count` and `std` (degrees, ddof = 1) say what it was derived from;
    `repeats` are the individual values when the file lists them. A value stated directly has
    count and std None.

    >>> Measurement("heap_aor", 33.0, uncertainty=1.1 / 5**0.5, count=5, std=1.1).describe()
    'heap_aor 33 deg: mean of 5 repeats, std 1.1 deg, standard error 0.49 deg'
    """

    name: str
    value: float
    weight: float = _DEFAULT_WEIGHT
    uncertainty: float = _DEFAULT_UNCERTAINTY
    count: int | None = None
    std: float | None = None
    repeats: tuple[float, ...] = ()

    @property
    def form(self) -> str:
        """How the file states it: 'value', 'repeats' or 'summary' (mean, std, count)."""
        if self.count is None:
            return "value"
        return "repeats" if self.repeats else "summary"

    def describe(self) -> str:
        """One line for a report: the value and where its uncertainty comes from."""
        if self.count is None:
            return f"{self.name} {self.value:.4g} deg, uncertainty {self.uncertainty:.2g} deg"
        return (
            f"{self.name} {self.value:.4g} deg: mean of {self.count} repeats, std "
            f"{self.std:.2g} deg, standard error {self.uncertainty:.2g} deg"
        )


@dataclass(frozen=True)
class Observables:
    """Names, measured values y and weights of some observables, in OBSERVABLES order."""

    names: tuple[str, ...]
    values: np.ndarray
    weights: np.ndarray

    @property
    def inverse_weights(self) -> np.ndarray:
        """The filter's `observation_weights` W_j = 1 / weight_j (not yet normalised)."""
        return 1.0 / self.weights


def parse_measurement(name: str, entry: Mapping, file: object) -> Measurement:
    """One entry of `measurements:` (already checked against the material schema): exactly one
    of the `FORMS`, the value and uncertainty derived from repeats or their summary."""
    key = f"measurements.{name}"
    weight = float(entry.get("weight", _DEFAULT_WEIGHT))
    used = [form for form, keys in FORMS.items() if any(k in entry for k in keys)]
    if len(used) > 1:
        first, other = (next(k for k in FORMS[form] if k in entry) for form in used[:2])
        raise ConfigError(
            file, f"{key}.{other}", entry[other], f"{_ONE_FORM} (this entry also gives {first})"
        )
    if not used or (used == ["value"] and "value" not in entry):
        raise ConfigError(
            file,
            f"{key}.value",
            None,
            "a value (the key is missing; or give repeats, or mean, std and count)",
        )
    if used == ["value"]:
        return Measurement(
            name,
            float(entry["value"]),
            weight,
            float(entry.get("uncertainty", _DEFAULT_UNCERTAINTY)),
        )
    if used == ["repeats"]:
        repeats = tuple(float(v) for v in entry["repeats"])
        mean, std, count, source = (
            statistics.fmean(repeats),
            statistics.stdev(repeats),
            len(repeats),
            "repeats",
        )
    else:
        missing = [k for k in FORMS["summary"] if k not in entry]
        if missing:
            raise ConfigError(
                file,
                f"{key}.{missing[0]}",
                None,
                "a value (the key is missing; mean, std and count are given together)",
            )
        repeats = ()
        mean, std, count, source = (
            float(entry["mean"]),
            float(entry["std"]),
            int(entry["count"]),
            "std",
        )
    standard_error = std / math.sqrt(count)
    if standard_error > _MAX_UNCERTAINTY:
        raise ConfigError(
            file,
            f"{key}.{source}",
            entry[source],
            f"a standard error std / sqrt(n) <= {_MAX_UNCERTAINTY:g} deg, the bound of "
            f"uncertainty (here {standard_error:.3g})",
        )
    return Measurement(name, mean, weight, standard_error, count, std, repeats)


def parse_measurements(
    data: dict, file: object, heap_required: bool = True
) -> tuple[Measurement, ...]:
    """The measurements of a material mapping already checked against the material schema.

    `measured_aor` alone means heap_aor with the default weight; both given must agree (a mean
    of repeats to rounding, 1e-9); a file without `measured_aor` must list heap_aor unless
    `heap_required` is False (a drum-only material; it must then list some measurement).
    """
    listed = data.get("measurements", {})
    measured = data.get("measured_aor")
    heap = listed.get(PRIMARY)
    if heap is None and measured is None and (heap_required or not listed):
        only = f"; this file lists {', '.join(listed)} only" if listed else ""
        raise ConfigError(
            file,
            "measured_aor",
            None,
            f"a value (the key is missing; or give measurements.{PRIMARY}: the workflow "
            f"calibrates on the heap test{only})",
        )
    parsed = {name: parse_measurement(name, listed[name], file) for name in listed}
    if heap is not None and measured is not None:
        value = parsed[PRIMARY].value
        if "value" in heap:
            agree, key = float(heap["value"]) == float(measured), "value"
        else:
            agree = math.isclose(value, float(measured), rel_tol=1e-9, abs_tol=1e-9)
            key = "repeats" if "repeats" in heap else "mean"
        if not agree:
            derived = f"; their mean is {value:.6g}" if key == "repeats" else ""
            raise ConfigError(
                file,
                f"measurements.{PRIMARY}.{key}",
                heap[key],
                f"equal to measured_aor ({measured}) when both are given{derived}",
            )
    if heap is None and measured is not None:
        parsed = {PRIMARY: Measurement(PRIMARY, float(measured)), **parsed}
    return tuple(parsed[name] for name in OBSERVABLES if name in parsed)


def observables(
    measurements: Iterable[Measurement],
    names: Sequence[str] | None = None,
    file: object = "<material>",
) -> Observables:
    """The arrays of `names` (default: every measured one), always in OBSERVABLES order.

    A name that is not measured is a ConfigError (e.g. a drum-calibration asked of a material
    file without drum_aor)."""
    by_name = {measurement.name: measurement for measurement in measurements}
    wanted = set(by_name if names is None else names)
    missing = sorted(wanted - set(by_name))
    if missing:
        raise ConfigError(
            file,
            f"measurements.{missing[0]}",
            None,
            f"a measured value (this material lists {', '.join(by_name)})",
        )
    chosen = [by_name[name] for name in OBSERVABLES if name in wanted]
    return Observables(
        tuple(measurement.name for measurement in chosen),
        np.array([measurement.value for measurement in chosen]),
        np.array([measurement.weight for measurement in chosen]),
    )
