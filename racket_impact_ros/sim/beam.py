"""Finite elements for the simulator's flexible frame (no predictor code).

Euler-Bernoulli bending elements (DOFs w, theta = dw/dx per node, consistent
mass) and St Venant torsion elements (DOF phi per node, consistent rotary
inertia), both piecewise constant per element along the long axis x.
"""
from __future__ import annotations

from typing import Sequence, Tuple

import numpy as np
from scipy.linalg import eigh


def bending_element(ei: float, m_per_len: float, length: float) -> Tuple[np.ndarray, np.ndarray]:
    """Stiffness and consistent mass of one Euler-Bernoulli element (w1, t1, w2, t2)."""
    l = length
    k = ei / l ** 3 * np.array([[12, 6 * l, -12, 6 * l],
                               [6 * l, 4 * l * l, -6 * l, 2 * l * l],
                               [-12, -6 * l, 12, -6 * l],
                               [6 * l, 2 * l * l, -6 * l, 4 * l * l]])
    m = m_per_len * l / 420.0 * np.array([[156, 22 * l, 54, -13 * l],
                                          [22 * l, 4 * l * l, 13 * l, -3 * l * l],
                                          [54, 13 * l, 156, -22 * l],
                                          [-13 * l, -3 * l * l, -22 * l, 4 * l * l]])
    return k, m


def torsion_element(gj: float, inertia_per_len: float, length: float) -> Tuple[np.ndarray, np.ndarray]:
    """Stiffness and consistent rotary inertia of one torsion element (phi1, phi2)."""
    k = gj / length * np.array([[1.0, -1.0], [-1.0, 1.0]])
    m = inertia_per_len * length / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    return k, m


def assemble_bending(nodes: np.ndarray, ei: Sequence[float],
                     m_per_len: Sequence[float]) -> Tuple[np.ndarray, np.ndarray]:
    """Global (2(N+1))^2 bending K, M for element-constant EI and mass per length."""
    n = len(nodes)
    kg = np.zeros((2 * n, 2 * n))
    mg = np.zeros((2 * n, 2 * n))
    for e in range(n - 1):
        ke, me = bending_element(ei[e], m_per_len[e], nodes[e + 1] - nodes[e])
        sl = slice(2 * e, 2 * e + 4)
        kg[sl, sl] += ke
        mg[sl, sl] += me
    return kg, mg


def assemble_torsion(nodes: np.ndarray, gj: Sequence[float],
                     inertia_per_len: Sequence[float]) -> Tuple[np.ndarray, np.ndarray]:
    """Global (N+1)^2 torsion K, M."""
    n = len(nodes)
    kg = np.zeros((n, n))
    mg = np.zeros((n, n))
    for e in range(n - 1):
        ke, me = torsion_element(gj[e], inertia_per_len[e], nodes[e + 1] - nodes[e])
        kg[e:e + 2, e:e + 2] += ke
        mg[e:e + 2, e:e + 2] += me
    return kg, mg


def hermite_row(nodes: np.ndarray, x: float) -> np.ndarray:
    """Row vector over bending DOFs giving w(x) (cubic Hermite interpolation)."""
    x = float(np.clip(x, nodes[0], nodes[-1]))
    e = int(np.clip(np.searchsorted(nodes, x, side='right') - 1, 0, len(nodes) - 2))
    l = nodes[e + 1] - nodes[e]
    s = (x - nodes[e]) / l
    row = np.zeros(2 * len(nodes))
    row[2 * e:2 * e + 4] = [1 - 3 * s * s + 2 * s ** 3, l * (s - 2 * s * s + s ** 3),
                            3 * s * s - 2 * s ** 3, l * (-s * s + s ** 3)]
    return row


def linear_row(nodes: np.ndarray, x: float) -> np.ndarray:
    """Row vector over torsion DOFs giving phi(x) (linear interpolation)."""
    x = float(np.clip(x, nodes[0], nodes[-1]))
    e = int(np.clip(np.searchsorted(nodes, x, side='right') - 1, 0, len(nodes) - 2))
    s = (x - nodes[e]) / (nodes[e + 1] - nodes[e])
    row = np.zeros(len(nodes))
    row[e] = 1 - s
    row[e + 1] = s
    return row


def free_modes(k: np.ndarray, m: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Undamped modes (omega rad/s ascending, mass-normalised shapes as columns)."""
    w2, phi = eigh(k, m)
    w2 = np.clip(w2, 0.0, None)
    return np.sqrt(w2), phi


def uniform_free_free_frequencies(length: float, ei: float, m_per_len: float, n_elements: int = 30,
                                  n_modes: int = 3) -> np.ndarray:
    """FE flexible-mode frequencies (Hz) of a uniform free-free beam (for checking the elements)."""
    nodes = np.linspace(0.0, length, n_elements + 1)
    kg, mg = assemble_bending(nodes, [ei] * n_elements, [m_per_len] * n_elements)
    omega, _ = free_modes(kg, mg)
    return omega[2:2 + n_modes] / (2 * np.pi)
