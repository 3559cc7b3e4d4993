"""Validated settings of the surrogate stages, with defaults and ranges from the config schema.

Each settings class names, per field, its key in the `surrogate:` section of
`demcal/schemas/config.schema.yaml`; `from_values` checks given values against the schema's
ranges (one-line `ConfigError` naming the source and the key as the caller spells it) and fills
the rest with the schema's defaults, so a hand-run command and a workflow job behave the same.
Checks that involve two keys (fractions that must leave a training part, K against the grid)
are in `__post_init__`.

>>> NNSettings.from_values({}).ensemble_size == defaults("surrogate")["nn_ensemble"]
True
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from typing import ClassVar

from demcal.errors import ConfigError
from demcal.schemas import check_section, defaults

SECTION = "surrogate"
CLI = "<command line>"


def option_name(field: str) -> str:
    """The command-line spelling of a settings field: ensemble_size -> --ensemble-size."""
    return "--" + field.replace("_", "-")


@dataclass(frozen=True)
class _Settings:
    #: field -> schema key of the `surrogate:` section
    KEYS: ClassVar[dict[str, str]] = {}

    @classmethod
    def schema_keys(cls, **context) -> dict[str, str]:
        return dict(cls.KEYS)

    @classmethod
    def from_values(
        cls,
        values: Mapping[str, object] | None = None,
        source: object = CLI,
        key_name: Callable[[str], str] | None = None,
        **context,
    ):
        """Settings from {field: value} (None or missing = the schema default).

        key_name maps a field to the name the user knows (default: its CLI option).
        """
        keys = cls.schema_keys(**context)
        field_of = {key: field for field, key in keys.items()}
        name = key_name or option_name
        given = {
            keys[field]: value
            for field, value in (values or {}).items()
            if field in keys and value is not None
        }
        checked = check_section(SECTION, given, source, lambda key: name(field_of.get(key, key)))
        settings = cls(**context, **{field: checked[key] for field, key in keys.items()})
        settings.check(source, name)
        return settings

    def check(self, source: object, name: Callable[[str], str]) -> None:
        """Checks involving more than one field (ConfigError)."""

    def as_dict(self) -> dict:
        return {setting.name: getattr(self, setting.name) for setting in fields(self)}


def _check_split(settings, source, name) -> None:
    if settings.validation_fraction + settings.test_fraction > 0.6:
        raise ConfigError(
            source,
            f"{name('validation_fraction')} + {name('test_fraction')}",
            settings.validation_fraction + settings.test_fraction,
            "at most 0.6 (at least 40 % of the splittable rows train)",
        )


@dataclass(frozen=True)
class NNSettings(_Settings):
    """MLP architecture search and ensemble (see `demcal.surrogate.nn.search_nn`)."""

    search_size: int
    ensemble_size: int
    epochs: int
    batch_size: int
    learning_rate: float
    trend: str
    inputs: str
    uncertainty: str
    seed_noise: float
    validation_fraction: float
    test_fraction: float

    KEYS: ClassVar[dict[str, str]] = {
        "search_size": "nn_search_size",
        "ensemble_size": "nn_ensemble",
        "epochs": "nn_epochs",
        "batch_size": "nn_batch_size",
        "learning_rate": "nn_learning_rate",
        "trend": "nn_trend",
        "inputs": "nn_inputs",
        "uncertainty": "nn_uncertainty",
        "seed_noise": "seed_noise",
        "validation_fraction": "validation_fraction",
        "test_fraction": "test_fraction",
    }

    def check(self, source, name) -> None:
        _check_split(self, source, name)


@dataclass(frozen=True)
class RFSettings(_Settings):
    """Random forest (see `demcal.surrogate.rf.train_rf`); max_depth 0 = unlimited."""

    n_trees: int
    max_depth: int
    min_samples_leaf: int
    trend: str
    search: bool
    validation_fraction: float
    test_fraction: float

    KEYS: ClassVar[dict[str, str]] = {
        "n_trees": "rf_trees",
        "max_depth": "rf_max_depth",
        "min_samples_leaf": "rf_min_samples_leaf",
        "trend": "rf_trend",
        "search": "rf_search",
        "validation_fraction": "validation_fraction",
        "test_fraction": "test_fraction",
    }

    def check(self, source, name) -> None:
        _check_split(self, source, name)


RULES = ("probability", "tolerance")


@dataclass(frozen=True)
class CandidateSettings(_Settings):
    """Grid evaluation and candidate selection of one model (`demcal.surrogate.candidates`).

    `kind` ("nn" or "rf") picks the default grid size (nn_grid_points or rf_grid_points).
    """

    kind: str
    grid_points: int
    k: int
    rule: str
    pool_probability: float
    seed_noise: float
    validation_tolerance: float
    max_support_distance: float
    max_failure_probability: float
    tolerance_fraction: float
    min_distance: float
    replicates: int
    keep: int
    chunk: int

    KEYS: ClassVar[dict[str, str]] = {
        "k": "candidates",
        "rule": "candidate_rule",
        "pool_probability": "pool_probability",
        "seed_noise": "seed_noise",
        "validation_tolerance": "validation_tolerance",
        "max_support_distance": "max_support_distance",
        "max_failure_probability": "max_failure_probability",
        "tolerance_fraction": "tolerance_fraction",
        "min_distance": "min_distance",
        "replicates": "replicates",
        "keep": "grid_keep",
        "chunk": "grid_chunk",
    }

    @classmethod
    def schema_keys(cls, kind: str = "nn", **context) -> dict[str, str]:
        if kind not in ("nn", "rf"):
            raise ConfigError(CLI, "--kind", kind, "nn or rf")
        return {"grid_points": f"{kind}_grid_points", **cls.KEYS}

    def check(self, source, name) -> None:
        if self.k > self.grid_points**4:
            raise ConfigError(
                source, name("k"), self.k, f"at most the {self.grid_points**4} grid points"
            )
        if self.keep < self.k:
            raise ConfigError(source, name("keep"), self.keep, f"at least k = {self.k}")


def schema_defaults() -> dict:
    """The defaults of the `surrogate:` section (for help texts and tests)."""
    return defaults(SECTION)
