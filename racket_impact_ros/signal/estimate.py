"""The result record of one inverse estimate (``racket_impact_ros.signal.inverse``). No ROS imports."""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any, Dict, Optional, Sequence, Tuple

import numpy as np


@dataclass
class Estimate:
    """Result of one inverse estimate. Lengths in m from the grip end, speeds
    in m/s, times in s; NaN where nothing could be estimated.

    covariance: 3x3 over (location_m, relative_speed_mps, onset_shift_s).
    onset_shift_s: contact start = detected onset + onset_shift_s.
    relative_residual: per sensor, rms(residual) / rms(processed signal).
    alternatives: other competitive solutions (dicts with location_m,
    relative_speed_mps, onset_shift_s, delta_chi2) when ``multimodal``.
    """

    location_m: float
    location_sigma_m: float
    relative_speed_mps: float
    relative_speed_sigma_mps: float
    onset_shift_s: float
    onset_shift_sigma_s: float
    residual_rms_mps2: Dict[str, float]
    covariance: np.ndarray
    converged: bool
    n_evaluations: int
    method: str
    flags: Tuple[str, ...] = ()
    relative_residual: Dict[str, float] = field(default_factory=dict)
    sensors_used: Tuple[str, ...] = ()
    alternatives: Tuple[Dict[str, float], ...] = ()
    chi2_per_dof: float = math.nan
    correlation_time_samples: Dict[str, float] = field(default_factory=dict)
    elapsed_s: float = math.nan
    nuisance: Dict[str, float] = field(default_factory=dict)
    #: the roll correction of an off-axis hit (``signal.roll.RollCorrection.to_dict``), None
    #: where none was made
    roll: Optional[Dict[str, Any]] = None
    #: 3x3 covariance of the fit alone, before the consistency check's systematic term (None
    #: when not estimated); sets the difference steps of the prediction's sigma. Not in the record.
    statistical_covariance: Optional[np.ndarray] = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        """Converged, finite, none of the flags that make the numbers unusable, and no sensor
        both clipped and badly explained (``clipped_misfit``)."""
        bad = {'insufficient_data', 'not_converged', 'ill_conditioned'}
        return (self.converged and math.isfinite(self.location_m) and math.isfinite(self.relative_speed_mps)
                and not bad.intersection(self.flags) and not self.clipped_misfit)

    @property
    def clipped_misfit(self) -> Tuple[str, ...]:
        """Sensors flagged both ``saturated:<s>`` and ``high_residual:<s>``: the model explains
        less than half of what is left of a clipped sensor's signal. Each clipped run hides an
        area the fit takes as a free velocity step, and with the rest unexplained the fit
        settles where its covariance does not show how wrong it is (the ``noisy`` preset,
        seeds 1-8: all 5 such string hits 5.6-76 sigma off in location, +17 to +109 % in
        speed), so no prediction is made from it."""
        sensors = [f.split(':', 1)[1] for f in self.flags if f.startswith('saturated:')]
        return tuple(s for s in sensors if f'high_residual:{s}' in self.flags)

    def to_dict(self) -> Dict[str, Any]:
        """JSON-friendly dict (NaN/inf become None)."""
        def clean(value):
            if isinstance(value, float):
                return value if math.isfinite(value) else None
            if isinstance(value, np.ndarray):
                return [clean(float(v)) for v in value.ravel()] if value.ndim == 1 else [clean(row) for row in value]
            if isinstance(value, dict):
                return {k: clean(v) for k, v in value.items()}
            if isinstance(value, (list, tuple)):
                return [clean(v) for v in value]
            if isinstance(value, (np.floating, np.integer)):
                return clean(float(value))
            return value
        # a shallow walk (clean() copies every container): asdict's deep copies cost 0.4 ms per record
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != 'statistical_covariance'}
        out['covariance'] = np.asarray(self.covariance, dtype=float)
        return {k: clean(v) for k, v in out.items()}


def nan_estimate(method: str, flags: Sequence[str], sensors: Sequence[str], elapsed: float) -> Estimate:
    """An unconverged Estimate with every number NaN (``flags`` de-duplicated, order kept), a NaN
    residual per sensor in ``sensors`` and ``elapsed`` (s) as its ``elapsed_s``."""
    return Estimate(math.nan, math.nan, math.nan, math.nan, math.nan, math.nan,
                    {s: math.nan for s in sensors}, np.full((3, 3), np.nan), False, 0, method,
                    tuple(dict.fromkeys(flags)), {}, (), (), math.nan, {}, elapsed, {})
