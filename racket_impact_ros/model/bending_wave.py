"""Travel time of the bending-wave front from the impact to the handle sensor.

The predictor's modal sum responds everywhere at once; a real frame does not.
The contact force starts a dispersive flexural wave that reaches the handle
accelerometer only after it has crossed the distance from the impact point.
An Euler-Bernoulli beam of flexural rigidity EI and mass per length mu obeys
omega = sqrt(EI/mu) k^2, so the wave group at angular frequency omega travels
at

    c_g(omega) = d omega / d k = 2 (EI/mu)^(1/4) sqrt(omega),

faster the higher the frequency.  The first departure a picker can see is
carried by the highest frequencies the sensor passes, so the front arrives
about d / c_g(2 pi f_b) after contact, f_b = the sensor's bandwidth (capped by
the sampling rate's Nyquist band).  Euler-Bernoulli theory overestimates c_g
where the wavelength nears the section's size (shear and rotary inertia,
Timoshenko): at 10 kHz a racket frame's bending wavelength is about 0.12 m,
five times the frame's depth, and for a hollow section (radius of gyration
about 9 mm, k r ~ 0.5) the true front is slower by very roughly 10-20 %, so
this delay is a lower bound for a real frame.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

#: fraction of the sampling rate up to which a sampled sensor passes frequencies
NYQUIST_FRACTION = 0.45


def dispersion_coefficient_m2ps(flexural_rigidity_nm2: float, mass_per_length_kgpm: float) -> float:
    """sqrt(EI / mu) (m^2/s): omega = this * k^2 for an Euler-Bernoulli beam."""
    return math.sqrt(flexural_rigidity_nm2 / mass_per_length_kgpm)


def group_velocity_mps(coefficient_m2ps: float, frequency_hz: float) -> float:
    """Bending-wave group velocity (m/s) at ``frequency_hz`` for dispersion coefficient sqrt(EI/mu)."""
    return 2.0 * math.sqrt(coefficient_m2ps * 2.0 * math.pi * frequency_hz)


@dataclass(frozen=True)
class WaveTravel:
    """Front travel from a typical impact point to one sensor of a racket.

    distance_m: impact point (face centre) to sensor along the long axis (m);
    spread_m: half-length of the region the impacts spread over (m), for the
    uncertainty; coefficient_m2ps: sqrt(EI/mu) (m^2/s); bandwidth_hz: the
    sensor's own -3 dB bandwidth (Hz).
    """

    distance_m: float
    spread_m: float
    coefficient_m2ps: float
    bandwidth_hz: float

    def __post_init__(self):
        for name in ('distance_m', 'spread_m', 'coefficient_m2ps', 'bandwidth_hz'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or value < 0 or (name in ('coefficient_m2ps', 'bandwidth_hz') and value == 0):
                raise ValueError(f'WaveTravel.{name} must be a finite number >= 0 (> 0 for coefficient and '
                                 f'bandwidth), got {value!r}')

    @classmethod
    def for_racket(cls, flexural_rigidity_nm2: float, mass_kg: float, length_m: float, impact_from_grip_end_m: float,
                   sensor_from_grip_end_m: float, spread_m: float, bandwidth_hz: float) -> 'WaveTravel':
        """From racket properties (EI N m^2, mass kg, length m; uniform-beam mass per length)."""
        return cls(abs(impact_from_grip_end_m - sensor_from_grip_end_m), spread_m,
                   dispersion_coefficient_m2ps(flexural_rigidity_nm2, mass_kg / length_m), bandwidth_hz)

    def front_frequency_hz(self, sample_rate_hz: float) -> float:
        """Highest frequency the sampled sensor passes (Hz)."""
        return min(self.bandwidth_hz, NYQUIST_FRACTION * sample_rate_hz)

    def front_speed_mps(self, sample_rate_hz: float) -> float:
        """Group velocity (m/s) of the fastest front the sampled sensor passes."""
        return group_velocity_mps(self.coefficient_m2ps, self.front_frequency_hz(sample_rate_hz))

    def delay_s(self, sample_rate_hz: float) -> float:
        """Front arrival after contact (s) at the sensor sampled at ``sample_rate_hz``."""
        return self.distance_m / self.front_speed_mps(sample_rate_hz)

    def sigma_s(self, sample_rate_hz: float) -> float:
        """Standard deviation (s) of the delay for impacts spread uniformly over +-spread_m."""
        return self.spread_m / math.sqrt(3.0) / self.front_speed_mps(sample_rate_hz)
