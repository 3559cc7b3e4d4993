"""Reference materials: material YAML files, particle size distributions, diameter sampling."""

from demcal.materials.config import Material, load_material, parse_psd
from demcal.materials.psd import PSD, LogNormalPSD, TablePSD

__all__ = ["PSD", "LogNormalPSD", "Material", "TablePSD", "load_material", "parse_psd"]
