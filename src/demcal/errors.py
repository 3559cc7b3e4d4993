"""The one exception type for errors a user can cause (config files, CLI input)."""

from __future__ import annotations


class DemcalError(Exception):
    """Base class of every error demcal raises on purpose."""


class ConfigError(DemcalError):
    """Bad user input: names the file, the key, the value and what is allowed.

    >>> str(ConfigError("config/materials/x.yaml", "density", -1, "a number > 0"))
    "config/materials/x.yaml: key 'density' has value -1; allowed: a number > 0"
    """

    def __init__(self, file: object, key: str, value: object, allowed: str):
        self.file, self.key, self.value, self.allowed = str(file), key, value, allowed
        super().__init__(f"{self.file}: key '{key}' has value {value!r}; allowed: {allowed}")


class ResultFileError(DemcalError):
    """A run result file that is missing, truncated or not a demcal result."""
