"""The heap's geometry: the casing on the pedestal that the particles are inserted into."""

from __future__ import annotations

from dataclasses import dataclass

from demcal.bulk.insertion import Cylinder
from demcal.materials.psd import PSD


@dataclass(frozen=True)
class HeapGeometry(Cylinder):
    """Pedestal radius R = max(f d_num50, 3 d50, d_max) and fill height H = fill_height R
    (metres; the reference protocol's fill_height is 3)."""

    @classmethod
    def from_psd(cls, psd: PSD, size_factor: float, fill_height: float = 3.0) -> HeapGeometry:
        radius = max(size_factor * psd.d_num50, 3.0 * psd.d50, psd.d_max)
        return cls(radius=radius, height=fill_height * radius)
