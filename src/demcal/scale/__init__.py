"""Scale transfer: cheap-scale calibration, reference-scale reruns, space-mapping correction."""

from demcal.plan.sizes import reference_round_size as round_size
from demcal.scale.stages import judge_round, plan_round
from demcal.scale.transfer import (
    calibration_pool,
    choose_combinations,
    prior_calibration_target,
    round_verdict,
)

__all__ = [
    "calibration_pool",
    "choose_combinations",
    "judge_round",
    "plan_round",
    "prior_calibration_target",
    "round_size",
    "round_verdict",
]
