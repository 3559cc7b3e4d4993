"""`TargetScale`: the heap's AoR at a scale beyond the reference one (the lab's heap).

The offset model carries a combination from the calibration scale f_cal to the reference scale
f_ref; its two AoRs g_cal(theta), g_ref(theta) fix the combination's own slope. Past f_ref the
1/f law fails: direct heaps at f = 30 lie 1.2-2.1 deg below the law through f = 8 and 15
(docs/heap_test.md, "Large heaps"). The heaps of the scale study (f = 6-30) are fitted by

    tan(AoR_f) = a + b f^-p,

with one exponent p per parameter set; p = 1 is the 1/f law. The target-scale AoR continues a
combination's two AoRs along this law,

    tan g_t = tan g_ref - r(p) (tan g_cal - tan g_ref),   r(p) = (x_ref - x_t) / (x_cal - x_ref),

x = f^-p (0 in the large-heap limit f -> infinity). p is not a property of the material the
runs can learn here, so it is a prior: mean and std of the per-set exponents of the scale study
(P_MEAN, P_STD below; `python -m studies.scale_study --exponent ...`). Its std is the
extrapolation's own uncertainty and joins the error model by linearisation, with the emulator's
and the offset model's stds carried through the same map:

    s_t^2 = (J_cal s_cal)^2 + (J_off s_off)^2 + (J_p P_STD)^2.

At f_t = f_ref, r = 0 and g_t = g_ref exactly.

>>> t = TargetScale(8, 15, 30, exponent=1.0, exponent_std=0.0)
>>> round(float(t.ratio(1.0)), 3)  # (1/15 - 1/30) / (1/8 - 1/15)
0.571
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.optimize import least_squares

from demcal.errors import ConfigError

#: Per-set exponent p of tan AoR = a + b f^-p, fitted over f = 6-30 to the four parameter sets
#: with direct heaps at f = 30 (A 0.696, B 0.571, D 0.473, R 0.362; docs/heap_test.md):
#: their mean and standard deviation
P_MEAN = 0.526
P_STD = 0.142


def scale_x(f: float, p) -> np.ndarray:
    """x = f^-p, 0 for f = infinity (the large-heap limit)."""
    p = np.asarray(p, dtype=float)
    return np.zeros_like(p) if math.isinf(f) else float(f) ** -p


def parse_target_scale(text: str, d_num50: float, reference_scale: float, source: str) -> float:
    """The target scale f of `--target-scale` / heap.target_scale: 'reference' (the reference
    scale), 'limit' (infinity), a number f >= the reference scale, or the lab heap's pedestal
    radius as '<R>mm' (f = R / d_num50, d_num50 in m). Bad input: a one-line ConfigError."""
    allowed = (
        f"'reference', 'limit', a size factor >= the reference scale {reference_scale:g}, or "
        "a pedestal radius such as '25mm'"
    )
    value = str(text).strip().lower()
    try:
        if value == "reference":
            return float(reference_scale)
        if value == "limit":
            return math.inf
        f = float(value[:-2]) * 1e-3 / d_num50 if value.endswith("mm") else float(value)
    except ValueError:
        raise ConfigError(source, "target_scale", text, allowed) from None
    if not (math.isfinite(f) and f >= reference_scale):
        raise ConfigError(source, "target_scale", text, allowed)
    return f


class TargetScale:
    """Maps a combination's calibration- and reference-scale AoR to the target scale f_t."""

    def __init__(
        self,
        calibration_scale: float,
        reference_scale: float,
        target_scale: float,
        exponent: float = P_MEAN,
        exponent_std: float = P_STD,
    ):
        if not target_scale >= reference_scale:
            raise ValueError(
                f"target scale {target_scale} below the reference scale {reference_scale}"
            )
        self.f_cal, self.f_ref, self.f_t = map(float, (calibration_scale, reference_scale,
                                                       target_scale))  # fmt: skip
        self.p, self.p_std = float(exponent), float(exponent_std)

    def ratio(self, p) -> np.ndarray:
        """r(p) = (x_ref - x_t) / (x_cal - x_ref)."""
        x_cal, x_ref, x_t = (scale_x(f, p) for f in (self.f_cal, self.f_ref, self.f_t))
        return (x_ref - x_t) / (x_cal - x_ref)

    def _tan_target(self, g_cal, g_ref, p):
        t_cal, t_ref = np.tan(np.radians(g_cal)), np.tan(np.radians(g_ref))
        return t_ref - self.ratio(p) * (t_cal - t_ref)

    def _linearised(self, g_cal, g_ref):
        """(g_t, dg_t/dg_cal, dg_t/dg_ref, std of g_t from the exponent's std), in degrees."""
        g_cal, g_ref = np.asarray(g_cal, dtype=float), np.asarray(g_ref, dtype=float)
        tan_t = self._tan_target(g_cal, g_ref, self.p)
        r = self.ratio(self.p)
        d_t = 1.0 / (1.0 + tan_t**2)  # d atan / d tan
        d_cal = -d_t * r / np.cos(np.radians(g_cal)) ** 2
        d_ref = d_t * (1.0 + r) / np.cos(np.radians(g_ref)) ** 2
        step = 1e-4
        dtan_dp = (self._tan_target(g_cal, g_ref, self.p + step)
                   - self._tan_target(g_cal, g_ref, self.p - step)) / (2 * step)  # fmt: skip
        s_p = np.degrees(np.abs(d_t * dtan_dp)) * self.p_std
        return np.degrees(np.arctan(tan_t)), d_cal, d_ref, s_p

    def predict(self, g_cal, s_cal, g_ref, s_off) -> tuple[np.ndarray, np.ndarray]:
        """Target-scale AoR mean and std (deg) from the models: the calibration-scale mean
        g_cal with the emulator's std s_cal (which moves g_cal and g_ref together), the
        reference-scale mean g_ref and the offset's std s_off (which moves g_ref alone)."""
        g_t, d_cal, d_ref, s_p = self._linearised(g_cal, g_ref)
        s_model = ((d_cal + d_ref) * np.asarray(s_cal)) ** 2 + (d_ref * np.asarray(s_off)) ** 2
        return g_t, np.sqrt(s_model + s_p**2)

    def from_means(self, g_cal, se_cal, g_ref, se_ref) -> tuple[np.ndarray, np.ndarray]:
        """Target-scale AoR mean and std (deg) of a combination run at both scales: its seed
        means and their independent standard errors (0 where unknown)."""
        g_t, d_cal, d_ref, s_p = self._linearised(g_cal, g_ref)
        s_seeds = (d_cal * np.asarray(se_cal)) ** 2 + (d_ref * np.asarray(se_ref)) ** 2
        return g_t, np.sqrt(s_seeds + s_p**2)

    def summary(self) -> dict:
        return {
            "law": "tan(AoR_f) = a + b f^-p, continued from each combination's f_cal and f_ref AoR",
            "target_scale": "limit" if math.isinf(self.f_t) else self.f_t,
            "exponent": self.p,
            "exponent_std": self.p_std,
            "ratio": float(self.ratio(self.p)),
        }


def fit_exponent(f: Sequence[float], aor: Sequence[float], se: Sequence[float]) -> dict:
    """Weighted least squares of tan(AoR) = a + b f^-p over seed means `aor` (deg) at scales
    `f` with standard errors `se` (deg): a, b, p, the large-heap limit atan(a) (deg) and the
    reduced chi^2 (in units of the seed errors)."""
    f, aor, se = (np.asarray(v, dtype=float) for v in (f, aor, se))
    if len(np.unique(f)) < 4:
        raise ValueError(f"the exponent needs points at four scales at least, got f = {f}")

    def residual(x):
        return (np.degrees(np.arctan(x[0] + x[1] * f ** -x[2])) - aor) / se

    fit = least_squares(residual, [0.5, 2.0, 1.0], bounds=([-2.0, 0.0, 0.05], [3.0, 50.0, 3.0]))
    a, b, p = map(float, fit.x)
    return {
        "a": a,
        "b": b,
        "p": p,
        "limit": math.degrees(math.atan(a)),
        "chi2_per_dof": float(np.sum(fit.fun**2) / (len(f) - 3)) if len(f) > 3 else None,
        "points": len(f),
    }
