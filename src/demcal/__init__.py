"""demcal: calibrate DEM contact parameters against a measured static angle of repose."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("demcal")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+source"
