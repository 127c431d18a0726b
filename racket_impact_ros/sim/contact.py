"""Nonlinear ball contact integrated in time against a linear structure.

The structure is advanced exactly (complex modal exponentials, first-order
hold on the contact forces), the ball and the nonlinear forces with a
predictor-corrector (Heun) step, so the scheme is stiff-safe for the
structure's high modes and second order in the contact. No closed-form
impact theory is used.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Tuple

import numpy as np

from racket_impact_ros.sim.parameters import BallModel
from racket_impact_ros.sim.structure import ModalSystem


class HystereticBall:
    """One-sided hysteretic ball spring (see ``BallModel``)."""

    def __init__(self, model: BallModel, mass_kg: float, rim: bool = False):
        self.model = model
        self.mass = mass_kg
        self.k = model.stiffness_coefficient
        self.n = model.exponent
        self.rim = rim

    def loss_fraction(self, x_max: float) -> float:
        """Fraction (1) of the compression work lost for the largest compression x_max (m), rim loss included."""
        m = self.model
        loss = m.loss_small + (m.loss_large - m.loss_small) * x_max / (x_max + m.loss_scale_m)
        if self.rim:
            loss = loss + m.rim_extra_loss * (1.0 - loss)
        return min(loss, 0.995)

    def _q(self, x_max: float) -> float:
        loss = self.loss_fraction(x_max)
        return loss * (self.n + 1.0) / (1.0 - loss)

    def force(self, x: float, x_max: float) -> float:
        """Ball force (N) at compression x (m): loading law at or above x_max (m), unloading branch below,
        0 for x <= 0 (no contact)."""
        if x <= 0.0:
            return 0.0
        f = self.k * x ** self.n
        if x >= x_max:
            return f
        return f * (x / x_max) ** self._q(x_max)

    def stored_energy(self, x: float, x_max: float) -> float:
        """Elastic energy recoverable from compression x on the current unloading branch."""
        if x <= 0.0 or x_max <= 0.0:
            return 0.0
        n1 = self.n + 1.0
        if x >= x_max:
            return self.k * x ** n1 / n1
        q = self._q(x_max)
        return self.k * x ** (n1 + q) / ((n1 + q) * x_max ** q)


def _foh_weights(lam: np.ndarray, h: float):
    z = lam * h
    e = np.exp(z)
    small = np.abs(z) < 1e-4
    zs = np.where(small, 1.0, z)
    i0 = np.where(small, h * (1 + z / 2 + z * z / 6), (e - 1) / np.where(small, 1.0, lam))
    i1 = np.where(small, h * (0.5 + z / 6 + z * z / 24), (e - 1 - z) / (zs * np.where(small, 1.0, lam)))
    return e, i0 - i1, i1


@dataclass
class ContactHistory:
    """Time history of one contact (ball frame: +z along the ball's travel)."""

    t: np.ndarray              # s from first touch
    force: np.ndarray          # N, ball on structure
    ball_z: np.ndarray         # m
    ball_v: np.ndarray         # m/s
    surface_z: np.ndarray      # m
    surface_v: np.ndarray      # m/s
    compression: np.ndarray    # m, ball deformation
    string_forces: np.ndarray  # (N, n_strings) cubic string force increments
    y: Optional[np.ndarray]    # (N, 2n) complex modal states
    u: np.ndarray              # (N, n_inputs)
    x_max: float
    v_in: float
    ball: HystereticBall
    modal: Optional[ModalSystem]
    separated: bool
    extra: dict = field(default_factory=dict)

    @property
    def v_out(self) -> float:
        """Rebound speed of the ball (m/s, positive away from the structure)."""
        return float(-self.ball_v[-1])

    @property
    def cor(self) -> float:
        """Coefficient of restitution (1): rebound over incoming speed."""
        return self.v_out / self.v_in

    @property
    def contact_time(self) -> float:
        """Duration (s) of the contact: first to last step with a positive force, plus one step."""
        on = np.nonzero(self.force > 0.0)[0]
        if len(on) == 0:
            return 0.0
        return float(self.t[on[-1]] - self.t[on[0]] + (self.t[1] - self.t[0]))

    @property
    def peak_force(self) -> float:
        """Largest contact force (N)."""
        return float(self.force.max())

    def impulse(self) -> float:
        """Contact impulse (N s): the force integrated over the contact."""
        return float(np.trapezoid(self.force, self.t))

    def states(self) -> Tuple[np.ndarray, np.ndarray]:
        """Real (q, qdot) histories, each (N, n)."""
        m = self.modal
        x = (self.y @ m.v.T).real
        return x[:, :m.n], x[:, m.n:]

    def momentum_balance(self) -> dict:
        """Ball momentum lost, contact impulse, structure momentum gained and impulse to ground."""
        mb = self.ball.mass
        out = {'ball': mb * (self.v_in - self.ball_v[-1]), 'impulse': self.impulse()}
        if self.modal is None:
            out.update(structure=0.0, ground=out['impulse'])
            return out
        s = self.modal.structure
        q, qd = self.states()
        out['structure'] = float(s.translation @ s.m @ qd[-1])
        g = 0.0
        for row, kv, cv in s.ground:
            g += np.trapezoid(kv * (q @ row) + cv * (qd @ row), self.t)
        out['ground'] = float(g)
        return out

    def energy_balance(self) -> dict:
        """Initial ball KE vs final ball KE + ball loss + structural damping + energy stored in the structure."""
        mb = self.ball.mass
        out = {'initial': 0.5 * mb * self.v_in ** 2, 'ball_final': 0.5 * mb * self.ball_v[-1] ** 2}
        work = np.trapezoid(self.force, self.compression)
        out['ball_loss'] = float(work - self.ball.stored_energy(self.compression[-1], self.x_max))
        out['ball_stored'] = self.ball.stored_energy(self.compression[-1], self.x_max)
        if self.modal is None:
            out.update(damping=0.0, structure=0.0)
        else:
            s = self.modal.structure
            q, qd = self.states()
            diss = np.einsum('ij,jk,ik->i', qd, s.c, qd)
            out['damping'] = float(np.trapezoid(diss, self.t))
            kin = 0.5 * qd[-1] @ s.m @ qd[-1]
            pot = 0.5 * q[-1] @ s.k @ q[-1] + sum(0.25 * law.k3 * (law.row @ q[-1]) ** 4 for law in s.strings)
            out['structure'] = float(kin + pot)
            out['structure_kinetic'] = float(kin)
        out['final_total'] = out['ball_final'] + out['ball_loss'] + out['ball_stored'] + out['damping'] + out['structure']
        return out


def integrate_contact(modal: Optional[ModalSystem], ball: HystereticBall, v_rel: float, rate_hz: float,
                      max_time_s: float = 0.02, keep_states: bool = True) -> ContactHistory:
    """Ball arriving at v_rel (m/s) on a structure at rest (``modal`` None = rigid wall)."""
    h = 1.0 / rate_hz
    steps_max = int(max_time_s * rate_hz) + 2
    mb = ball.mass
    if modal is not None:
        s = modal.structure
        e, p0, p1 = _foh_weights(modal.lam, h)
        g0 = p0[:, None] * modal.g
        g1 = p1[:, None] * modal.g
        ws = modal.disp_rows(s.surface)[0]
        wsv = modal.vel_rows(s.surface)[0]
        wstr = modal.disp_rows(np.array([law.row for law in s.strings])) if s.strings else np.zeros((0, 2 * s.n))
        k3 = np.array([law.k3 for law in s.strings])
        y = np.zeros(2 * s.n, dtype=complex)
        n_in = 1 + len(s.strings)
    else:
        n_in = 1
        y = None
    zb, vb, xm = 0.0, float(v_rel), 0.0

    def inputs(yv, z):
        if modal is None:
            sz = 0.0
        else:
            sz = float((ws @ yv).real)
        x = z - sz
        xmax = max(xm, x)
        f = ball.force(x, xmax)
        if modal is not None and len(k3):
            d = (wstr @ yv).real
            return np.concatenate(([f], k3 * d ** 3)), x, sz
        return np.array([f]), x, sz

    rec_t, rec_u, rec_zb, rec_vb, rec_s, rec_sv, rec_x, rec_y = [], [], [], [], [], [], [], []
    u0 = np.zeros(n_in)
    x0 = 0.0
    touched = False
    separated = False
    for i in range(steps_max):
        rec_t.append(i * h)
        rec_u.append(u0)
        rec_zb.append(zb)
        rec_vb.append(vb)
        rec_x.append(x0)
        if modal is not None:
            rec_s.append(float((ws @ y).real))
            rec_sv.append(float((wsv @ y).real))
            if keep_states:
                rec_y.append(y)
        else:
            rec_s.append(0.0)
            rec_sv.append(0.0)
        if u0[0] > 0.0:
            touched = True
        if touched and i > 2 and x0 <= 0.0 and u0[0] == 0.0:
            separated = True
            break
        f0 = u0[0]
        # predictor (zero-order hold)
        if modal is not None:
            base = e * y + g0 @ u0
            y_p = base + g1 @ u0
        zb_p = zb + h * vb - 0.5 * h * h * f0 / mb
        u_p, _, _ = inputs(y_p if modal is not None else None, zb_p)
        # corrector (first-order hold between u0 and the predicted u1)
        if modal is not None:
            y = base + g1 @ u_p
        f1 = u_p[0]
        zb = zb + h * vb - h * h * (2 * f0 + f1) / (6 * mb)
        vb = vb - h * (f0 + f1) / (2 * mb)
        u0, x0, _ = inputs(y, zb)
        xm = max(xm, x0)
    hist = ContactHistory(
        t=np.array(rec_t), force=np.array([u[0] for u in rec_u]), ball_z=np.array(rec_zb), ball_v=np.array(rec_vb),
        surface_z=np.array(rec_s), surface_v=np.array(rec_sv), compression=np.array(rec_x),
        string_forces=np.array([u[1:] for u in rec_u]), y=np.array(rec_y) if (modal is not None and keep_states) else None,
        u=np.array(rec_u), x_max=xm, v_in=float(v_rel), ball=ball, modal=modal, separated=separated)
    hist.extra['y_end'] = y
    return hist
