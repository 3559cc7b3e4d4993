"""Reference materials: material YAML files, particle size distributions, diameter sampling."""

from demcal.materials.config import Material, load_material, parse_psd
from demcal.materials.measurements import OBSERVABLES, Measurement, Observables
from demcal.materials.priors import ParameterPrior, Prior
from demcal.materials.psd import PSD, LogNormalPSD, TablePSD

__all__ = [
    "OBSERVABLES",
    "PSD",
    "LogNormalPSD",
    "Material",
    "Measurement",
    "Observables",
    "ParameterPrior",
    "Prior",
    "TablePSD",
    "load_material",
    "parse_psd",
]
