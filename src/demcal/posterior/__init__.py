"""Reference-scale posterior of the four DEM parameters (docs/posterior.md).

`reference_posterior` (stage.py) turns a run store into the `demcal-posterior/1` document;
the parts: `ResponseGP` (emulator.py), `OffsetModel` (offset.py), the error model's terms
(likelihood.py), importance sampling over the box (sampling.py), Sobol indices
(sensitivity.py), verdicts and ridges (verdicts.py), spread candidates (candidates.py).
"""

from demcal.posterior.candidates import extent, spread_candidates
from demcal.posterior.emulator import ResponseGP
from demcal.posterior.likelihood import Term, heap_term, log_likelihood, one_scale_term
from demcal.posterior.offset import OffsetModel
from demcal.posterior.sampling import importance_sample
from demcal.posterior.sensitivity import sobol_indices
from demcal.posterior.stage import FORMAT, analyse, reference_posterior
from demcal.posterior.verdicts import RULE, ridges, statement, verdicts

__all__ = [
    "FORMAT",
    "RULE",
    "OffsetModel",
    "ResponseGP",
    "Term",
    "analyse",
    "extent",
    "heap_term",
    "importance_sample",
    "log_likelihood",
    "one_scale_term",
    "reference_posterior",
    "ridges",
    "sobol_indices",
    "spread_candidates",
    "statement",
    "verdicts",
]
