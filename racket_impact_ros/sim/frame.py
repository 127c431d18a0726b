"""The simulator's flexible racket frame: mass/EI/GJ distribution along the long axis.

The mass distribution is solved so that the beam's mass, centre of mass and
moment of inertia about the centre of mass equal the racket preset (the lab's
physical specification); stiffness comes from the simulator's own tables in
sim.yaml. Nothing here comes from the predictor.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Tuple, Union

import numpy as np

from racket_impact_ros.model.properties import Racket
from racket_impact_ros.sim.beam import assemble_bending, assemble_torsion, free_modes, hermite_row
from racket_impact_ros.sim.parameters import FrameModel


class FrameError(ValueError):
    """The frame's mass specification cannot be met with positive densities."""


def rim_half_width(racket: Racket, x: Union[float, np.ndarray]) -> np.ndarray:
    """Half width (m) of the strung face (ellipse) at long-axis position x; 0 outside."""
    u = (np.asarray(x, dtype=float) - racket.face_centre_from_grip_end_m) / racket.face_half_length_m
    return racket.face_half_width_m * np.sqrt(np.clip(1.0 - u * u, 0.0, None))


def _ellipse_arc(racket: Racket, xa: float, xb: float, samples: int = 400) -> float:
    """Length of the two rim sides between xa and xb (the hoop's material per axial length)."""
    x = np.linspace(xa, xb, samples)
    y = rim_half_width(racket, x)
    return 2.0 * float(np.sum(np.hypot(np.diff(x), np.diff(y))))


@dataclass
class Frame:
    racket: Racket
    model: FrameModel
    nodes: np.ndarray          # (N+1,) m from the grip end
    mass_per_len: np.ndarray   # (N,) kg/m per element
    ei: np.ndarray             # (N,) N m^2
    gj: np.ndarray             # (N,) N m^2/rad
    roll_inertia_per_len: np.ndarray  # (N,) kg m
    kb: np.ndarray
    mb: np.ndarray
    kt: np.ndarray
    mt: np.ndarray
    reserved_mass_kg: float = 0.0   # stringbed mass carried by the impact point, not by the beam

    @property
    def n_nodes(self) -> int:
        """Number of beam nodes (N+1)."""
        return len(self.nodes)

    def mass_properties(self) -> Tuple[float, float, float]:
        """(mass, CoM from the grip end, I about the CoM) of beam + stringbed mass at the face centre."""
        n = self.n_nodes
        trans = np.zeros(2 * n)
        trans[0::2] = 1.0
        rot = np.zeros(2 * n)
        rot[0::2] = self.nodes
        rot[1::2] = 1.0
        xc = self.racket.face_centre_from_grip_end_m
        mass = trans @ self.mb @ trans + self.reserved_mass_kg
        first = trans @ self.mb @ rot + self.reserved_mass_kg * xc
        second = rot @ self.mb @ rot + self.reserved_mass_kg * xc * xc
        com = first / mass
        return float(mass), float(com), float(second - mass * com * com)

    def bending_modes(self) -> Tuple[np.ndarray, np.ndarray]:
        """Free-free bending modes: (f Hz, mass-normalised shapes) incl. two rigid modes."""
        omega, phi = free_modes(self.kb, self.mb)
        return omega / (2 * np.pi), phi

    def torsion_modes(self) -> Tuple[np.ndarray, np.ndarray]:
        """Free-free torsion modes: (f Hz, mass-normalised shapes) incl. the rigid roll mode."""
        omega, phi = free_modes(self.kt, self.mt)
        return omega / (2 * np.pi), phi

    def deflection_shape(self, phi_col: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Bending deflection of the shape ``phi_col`` at long-axis positions x (m from the grip end)."""
        return np.array([hermite_row(self.nodes, xi) @ phi_col for xi in x])

    def mode_nodes(self, k: int = 0, samples: int = 700) -> np.ndarray:
        """Positions (m) of the nodes (zero crossings) of flexible bending mode k."""
        _, phi = self.bending_modes()
        x = np.linspace(0.0, self.racket.length_m, samples)
        w = self.deflection_shape(phi[:, 2 + k], x)
        idx = np.nonzero(np.sign(w[:-1]) * np.sign(w[1:]) < 0)[0]
        return x[idx] - w[idx] * (x[idx + 1] - x[idx]) / (w[idx + 1] - w[idx])


def build_frame(racket: Racket, model: FrameModel, reserved_mass_kg: float = 0.0) -> Frame:
    """Beam model; ``reserved_mass_kg`` of the strings is left out of the beam for the stringbed DOF."""
    n_el = int(model.n_elements)
    length = racket.length_m
    head_start = racket.face_centre_from_grip_end_m - racket.face_half_length_m
    handle = min(model.handle_length_m, head_start - 0.02)
    # node grid: the handle/throat and throat/head boundaries fall on nodes
    n_handle = max(2, int(round(n_el * handle / length)))
    n_head = max(4, int(round(n_el * (length - head_start) / length)))
    n_throat = max(2, n_el - n_handle - n_head)
    nodes = np.concatenate([np.linspace(0.0, handle, n_handle + 1)[:-1],
                            np.linspace(handle, head_start, n_throat + 1)[:-1],
                            np.linspace(head_start, length, n_head + 1)])
    le = np.diff(nodes)
    xm = 0.5 * (nodes[1:] + nodes[:-1])
    # shape functions per element (average density on the element)
    f_handle = (xm < handle).astype(float)
    f_throat = ((xm >= handle) & (xm < head_start)).astype(float)
    f_head = np.array([_ellipse_arc(racket, a, b) / (b - a) if a >= head_start - 1e-12 else 0.0
                       for a, b in zip(nodes[:-1], nodes[1:])])
    chord = np.array([np.mean(2.0 * rim_half_width(racket, np.linspace(a, b, 50)))
                      for a, b in zip(nodes[:-1], nodes[1:])])
    if not 0.0 <= reserved_mass_kg < max(model.strings_mass_kg, 1e-9):
        raise FrameError(f'{racket.name}: stringbed effective mass {reserved_mass_kg} kg must be below '
                         f'strings_mass_kg {model.strings_mass_kg} kg')
    strings = (model.strings_mass_kg - reserved_mass_kg) * chord / max(np.sum(chord * le), 1e-12)

    def moments(density):
        return np.array([np.sum(density * le), np.sum(density * le * xm),
                         np.sum(density * (le * xm * xm + le ** 3 / 12.0))])

    mass = racket.mass_kg
    com = racket.com_from_grip_end_m
    i_grip = racket.inertia_com_kgm2 + mass * com * com
    xc = racket.face_centre_from_grip_end_m
    point = reserved_mass_kg * np.array([1.0, xc, xc * xc])
    target = np.array([mass, mass * com, i_grip]) - moments(strings) - point
    basis = np.column_stack([moments(f_handle), moments(f_throat), moments(f_head)])
    coef = np.linalg.solve(basis, target)
    if np.any(coef <= 0):
        raise FrameError(f'{racket.name}: mass {mass} kg, CoM {com} m, I_G0 {racket.inertia_com_kgm2} kg m^2 '
                         f'need a non-positive handle/throat/head density {coef.round(4).tolist()} '
                         f'with handle_length_m {handle}')
    mass_per_len = coef[0] * f_handle + coef[1] * f_throat + coef[2] * f_head + strings
    frac = xm / length
    ei = np.interp(frac, model.ei_x_fraction, model.ei_nm2)
    if model.scale_ei_by_preset > 0:
        ei = ei * (racket.flexural_rigidity_nm2 / np.mean(model.ei_nm2)) ** model.scale_ei_by_preset
    gj = np.interp(frac, model.gj_x_fraction, model.gj_nm2)
    # roll inertia per length: handle/throat tube by radius of gyration, head hoop by the rim's
    # lateral position, strings by their chord (y^2 averaged over the chord = w^2/3)
    half = np.array([np.mean(rim_half_width(racket, np.linspace(a, b, 50))) for a, b in zip(nodes[:-1], nodes[1:])])
    hoop = coef[2] * f_head
    roll = (coef[0] * f_handle * model.handle_radius_of_gyration_m ** 2
            + coef[1] * f_throat * model.throat_radius_of_gyration_m ** 2
            + hoop * np.maximum(half, model.throat_radius_of_gyration_m) ** 2
            + strings * half ** 2 / 3.0)
    kb, mb = assemble_bending(nodes, ei, mass_per_len)
    kt, mt = assemble_torsion(nodes, gj, roll)
    return Frame(racket, model, nodes, mass_per_len, ei, gj, roll, kb, mb, kt, mt, reserved_mass_kg)
