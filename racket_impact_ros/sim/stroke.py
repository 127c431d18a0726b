"""One impact: build the structure, integrate the contact, then the free response.

All quantities in the racket's co-moving frame at impact (structure at rest,
ball arriving at the relative speed); +z along the incoming ball's travel.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Dict, Optional, Tuple, Union

import numpy as np

from racket_impact_ros.config import resolve
from racket_impact_ros.model.properties import Arm, Ball, Racket, SensorLayout, Strings
from racket_impact_ros.sim._blas import single_threaded
from racket_impact_ros.sim.contact import ContactHistory, HystereticBall, integrate_contact
from racket_impact_ros.sim.frame import Frame, build_frame
from racket_impact_ros.sim.parameters import SimParameters, load_sim_parameters
from racket_impact_ros.sim.structure import ModalSystem, Structure, build_structure

CHANNELS = ('grip_z', 'grip_y', 'wrist_z', 'elbow_z')


def _preset(kind: str, value):
    if value is None or isinstance(value, str):
        return resolve(kind, value)
    return value


@lru_cache(maxsize=16)
def _frame_cached(racket: Racket, params_source: str) -> Frame:
    params = load_sim_parameters(params_source)
    return build_frame(racket, params.frame_for(racket.name), params.stringbed.effective_mass_kg)


def sim_frame(racket: Union[str, Racket, None] = None, params: Optional[SimParameters] = None) -> Frame:
    """The simulator's beam model of a racket preset."""
    params = params or load_sim_parameters()
    return _frame_cached(_preset('racket', racket), params.source)


def classify_impact(racket: Racket, x: float, y: float) -> Tuple[bool, Tuple[float, float]]:
    """(frame_hit, contact point): a ball centre outside the strung ellipse strikes the rim."""
    u = (x - racket.face_centre_from_grip_end_m) / racket.face_half_length_m
    v = y / racket.face_half_width_m
    r = float(np.hypot(u, v))
    if r <= 1.0:
        return False, (x, y)
    px = racket.face_centre_from_grip_end_m + racket.face_half_length_m * u / r
    py = racket.face_half_width_m * v / r
    return True, (min(px, racket.length_m), py)


@dataclass
class StrokeResult:
    """Detailed outcome of one simulated impact."""

    contact: ContactHistory
    structure: Structure
    modal: ModalSystem
    config: str
    location_m: float
    lateral_m: float
    frame_hit: bool
    contact_point: Tuple[float, float]
    ball_speed_in: float
    racket_speed: float
    tension_lb: float
    response_t: np.ndarray                 # s from first contact, uniform at response_rate_hz
    response: Dict[str, np.ndarray]        # structural acceleration per channel (m/s^2)
    response_rate_hz: float
    timings: dict = field(default_factory=dict)

    @property
    def relative_speed(self) -> float:
        """Closing speed of ball and racket V_B0 + V_R0 (m/s), the contact's incoming speed."""
        return self.ball_speed_in + self.racket_speed

    @property
    def e(self) -> float:
        """Rebound power coefficient -(V_B - V_R0)/(V_B0 - V_R0) (co-moving frame)."""
        return self.contact.cor

    @property
    def ball_speed_out(self) -> float:
        """World-frame rebound speed |V_B| = e (V_B0 + V_R0) + V_R0 (m/s), from the simulated velocities."""
        return self.contact.v_out + self.racket_speed


def simulate_stroke(location_m: Optional[float] = None, lateral_m: float = 0.0, ball_speed_mps: float = 30.0,
                    racket_speed_mps: float = 0.0, tension_lb: Optional[float] = None, *,
                    racket: Union[str, Racket, None] = None, ball: Union[str, Ball, None] = None,
                    strings: Union[str, Strings, None] = None, arm: Union[str, Arm, None] = None,
                    layout: Union[str, SensorLayout, None] = None, config: str = 'hand',
                    params: Optional[SimParameters] = None, window_s: Optional[float] = None,
                    response_rate_hz: Optional[float] = None, mount_height_m: Optional[float] = None,
                    frame_hit: Optional[bool] = None) -> StrokeResult:
    """Simulate one impact at ``location_m`` (from the grip end; default the face centre).

    ``config``: 'hand' (hand-held, arm chain), 'free' (freely suspended racket).
    Speeds are magnitudes: the ball travels +z at ``ball_speed_mps``, the racket
    -z at ``racket_speed_mps``; only their sum matters for the contact.
    """
    t0 = time.perf_counter()
    params = params or load_sim_parameters()
    racket_p = _preset('racket', racket)
    ball_p = _preset('ball', ball)
    strings_p = _preset('strings', strings)
    arm_p = _preset('arm', arm)
    layout_p = _preset('layout', layout)
    frame = _frame_cached(racket_p, params.source)
    x = racket_p.face_centre_from_grip_end_m if location_m is None else float(location_m)
    y = float(lateral_m)
    tension = strings_p.tension_lb if tension_lb is None else float(tension_lb)
    hit, point = classify_impact(racket_p, x, y)
    if frame_hit is not None:
        hit = bool(frame_hit)
    bm = params.ball_for(ball_p.name)
    ball_model = HystereticBall(bm, bm.mass_kg if bm.mass_kg > 0 else ball_p.mass_kg, rim=hit)
    if mount_height_m is None:
        mount_height_m = params.sensor_set('lab').grip.mount_height_m
    structure = build_structure(frame, config, x=x, y=y, frame_hit=hit, strings=strings_p,
                                stringbed=params.stringbed, tension_lb=tension, arm=arm_p, layout=layout_p,
                                attach=params.arm, rim_point=point, mount_height_m=mount_height_m)
    modal = structure.modal()
    t1 = time.perf_counter()
    integ = params.integration
    rate = integ.contact_rate_hz
    v_rel = float(ball_speed_mps) + float(racket_speed_mps)
    if v_rel <= 0:
        raise ValueError(f'relative speed {v_rel} m/s: the ball must approach the racket')
    hist = integrate_contact(modal, ball_model, v_rel, rate, integ.max_contact_s)
    t2 = time.perf_counter()
    window = integ.response_window_s if window_s is None else float(window_s)
    resp_t, resp = free_response(modal, hist, rate, window, integ.mode_cutoff_hz, integ.taper_s)
    t3 = time.perf_counter()
    return StrokeResult(hist, structure, modal, config, x, y, hit, point, float(ball_speed_mps),
                        float(racket_speed_mps), tension, resp_t, resp, rate,
                        {'assemble_s': t1 - t0, 'contact_s': t2 - t1, 'response_s': t3 - t2})


def free_response(modal: ModalSystem, hist: ContactHistory, rate: float, window_s: float, cutoff_hz: float,
                  taper_s: float) -> Tuple[np.ndarray, Dict[str, np.ndarray]]:
    """Structural accelerations at the output channels from first touch to window_s, at ``rate``."""
    s = modal.structure
    names = [c for c in CHANNELS if c in s.outputs]
    rows = np.array([s.outputs[c] for c in names])
    wacc = modal.vel_rows(rows)                            # (n_out, 2n): qdd rows = W (lam y + G u)
    lam = modal.lam
    # during contact: exact accelerations including the direct force feed-through
    ydot = hist.y * lam[None, :] + hist.u @ modal.g.T      # (Nc, 2n)
    with single_threaded():
        a_contact = (ydot @ wacc.T).real                   # (Nc, n_out)
    n_total = max(int(round(window_s * rate)), len(hist.t) + 1)
    n_free = n_total - len(hist.t)
    y_end = hist.y[-1]
    # free phase: sum of complex modes (conjugate pairs counted once, doubled)
    keep = (np.abs(lam) < 2 * np.pi * cutoff_hz) & (lam.imag >= -1e-12)
    weight = np.where(lam[keep].imag > 1e-9, 2.0, 1.0)
    coef = (wacc[:, keep] * (lam[keep] * y_end[keep] * weight)[None, :]).T  # (k, n_out)
    tau = (np.arange(1, n_free + 1) / rate)
    a_free = np.empty((n_free, len(names)))
    chunk = 4096
    lk = lam[keep]
    with single_threaded():
        base = np.exp(np.outer(tau[:chunk], lk))          # exp(lam tau) for the first block
        step = np.exp(lk * (chunk / rate))
        shift = np.ones_like(lk)
        for i in range(0, n_free, chunk):
            m = min(chunk, n_free - i)
            a_free[i:i + m] = ((base[:m] * shift[None, :]) @ coef).real
            shift = shift * step
    acc = np.vstack([a_contact, a_free])
    t = np.arange(n_total) / rate
    if taper_s > 0:
        n_tap = min(int(taper_s * rate), n_total // 2)
        if n_tap > 1:
            acc[-n_tap:] *= (0.5 * (1 + np.cos(np.linspace(0, np.pi, n_tap))))[:, None]
    return t, {c: acc[:, i] for i, c in enumerate(names)}
