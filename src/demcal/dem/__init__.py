"""The numba DEM engine: contact law, analytic walls, neighbour search, velocity Verlet."""

from demcal.dem.model import ContactModel
from demcal.dem.simulation import Energies, Simulation, StepOutcome
from demcal.dem.walls import Casing, Pedestal, Plane, Walls

__all__ = [
    "Casing",
    "ContactModel",
    "Energies",
    "Pedestal",
    "Plane",
    "Simulation",
    "StepOutcome",
    "Walls",
]
