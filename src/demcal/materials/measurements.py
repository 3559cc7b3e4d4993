"""The measured observables of a material file (`measurements:`, or the single `measured_aor`).

The names come from one place, the keys of `measurements` in the material schema, and their
order there is the order of every array built here (and the one for table columns, y and W).

A `weight` is an importance: the filter's covariance factor W_j (grainlearning.relative_misfit,
GrainLearning's inv_obs_weight) is 1 / weight_j, so doubling a weight halves that observable's
variance. Only ratios matter (the filter normalises det W = 1).

>>> obs = observables((Measurement("heap_aor", 33.0), Measurement("drum_aor", 38.5, 2.0)))
>>> obs.names, obs.values.tolist(), obs.inverse_weights.tolist()
(('heap_aor', 'drum_aor'), [33.0, 38.5], [1.0, 0.5])
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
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


@dataclass(frozen=True)
class Measurement:
    """One measured observable: name (one of OBSERVABLES), value (degrees), weight (> 0) and
    the measurement's own standard uncertainty (degrees)."""

    name: str
    value: float
    weight: float = _DEFAULT_WEIGHT
    uncertainty: float = _DEFAULT_UNCERTAINTY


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


def parse_measurements(data: dict, file: object) -> tuple[Measurement, ...]:
    """The measurements of a material mapping already checked against the material schema.

    `measured_aor` alone means heap_aor with the default weight; both given must agree; a file
    without `measured_aor` must list heap_aor (so `Material.measured_aor` is always defined).
    """
    listed = data.get("measurements", {})
    measured = data.get("measured_aor")
    heap = listed.get(PRIMARY)
    if heap is None and measured is None:
        raise ConfigError(
            file,
            "measured_aor",
            None,
            f"a value (the key is missing; or give measurements.{PRIMARY})",
        )
    if heap is not None and measured is not None and float(heap["value"]) != float(measured):
        raise ConfigError(
            file,
            f"measurements.{PRIMARY}.value",
            heap["value"],
            f"equal to measured_aor ({measured}) when both are given",
        )
    if heap is None:
        listed = {PRIMARY: {"value": measured}, **listed}
    return tuple(
        Measurement(
            name,
            float(listed[name]["value"]),
            float(listed[name].get("weight", _DEFAULT_WEIGHT)),
            float(listed[name].get("uncertainty", _DEFAULT_UNCERTAINTY)),
        )
        for name in OBSERVABLES
        if name in listed
    )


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
