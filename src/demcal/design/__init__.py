"""Which measurement to make next (docs/design.md).

`expected_posterior` (expected.py): what adding one candidate measurement is expected to do to
the current posterior, by reweighting its points; `find_branches` (branches.py): the segments
of the current solution set along its ridge, whose separation a new test may bring.
"""

from demcal.design.branches import find_branches
from demcal.design.expected import expected_posterior

__all__ = ["expected_posterior", "find_branches"]
