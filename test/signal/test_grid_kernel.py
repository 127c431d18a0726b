"""The compiled start grid's moments against the same quantities written out in numpy:
the model evaluated sample by sample, its baseline projected out, and the profiled
amplitude's numerator and denominator as plain dot products."""
import numpy as np
import pytest

from racket_impact_ros.signal.grid_kernel import grid_moments, packed_outer


def reference_moments(table, c, t, y, q, alphas, shifts, t0, inv_dt, nt):
    """num, den (nv, na, ns, ng): <m, y> and |m - q q^T m|^2 for every grid point."""
    _, nv, rank2 = table.shape
    rank = rank2 // 2
    ng = c.shape[1]
    num = np.zeros((nv, alphas.size, shifts.size, ng))
    den = np.zeros_like(num)
    for ia, alpha in enumerate(alphas):
        for js, shift in enumerate(shifts):
            tt = (alpha * (t - shift) - t0) * inv_dt
            k = np.clip(np.trunc(tt).astype(int), 0, nt - 2)
            frac = tt - k
            for v in range(nv):
                basis = table[k, v, :rank] + table[k, v, rank:] * frac[:, None]     # (N, R)
                for g in range(ng):
                    m = basis @ c[v, g]
                    resid = m - q @ (q.T @ m)
                    num[v, ia, js, g] = m @ y
                    den[v, ia, js, g] = resid @ resid
    return num, den


@pytest.fixture(name='problem')
def fixture_problem():
    rng = np.random.default_rng(5)
    nt, nv, rank, n, ng = 300, 4, 3, 40, 7
    table = rng.normal(size=(nt, nv, 2 * rank))
    table[-1, :, rank:] = 0.0
    c = rng.normal(size=(nv, ng, rank))
    dt = 1e-4
    t0 = -0.005
    # from before the table's start to past its end: both extrapolations are exercised
    t = np.linspace(t0 - 0.002, t0 + nt * dt + 0.002, n)
    q = np.linalg.qr(np.vander(np.linspace(-1.0, 1.0, n), 2))[0]
    y = rng.normal(size=n)
    y -= q @ (q.T @ y)
    return dict(table=table, c=c, t=t, y=y, q=q, alphas=np.array([1.0, 1.07]),
                shifts=np.linspace(-3e-4, 3e-4, 5), t0=t0, inv_dt=1.0 / dt, nt=nt)


def test_moments_match_the_written_out_model(problem):
    p = problem
    num_ref, den_ref = reference_moments(**p)
    nv, na, ns, ng = num_ref.shape
    num = np.full((nv, na, ns, ng), 0.5)        # the kernel adds: start from a known offset
    den = np.full_like(num, 0.5)
    weight = 3.0
    c = p['c']
    grid_moments(p['table'], np.ascontiguousarray(c.transpose(0, 2, 1)),
                 np.ascontiguousarray(packed_outer(c).transpose(0, 2, 1)), p['t'], p['y'], p['q'], weight,
                 p['alphas'], p['shifts'], p['t0'], p['inv_dt'], p['nt'], num, den)
    np.testing.assert_allclose(num, 0.5 + weight * num_ref, rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(den, 0.5 + weight * den_ref, rtol=1e-11, atol=1e-11)
    assert np.all(den_ref > 0)


def test_packed_outer_gives_the_quadratic_form():
    rng = np.random.default_rng(2)
    c = rng.normal(size=(3, 5))
    a = rng.normal(size=(5, 5))
    gram = a @ a.T
    iu = np.triu_indices(5)
    packed = packed_outer(c) @ gram[iu]
    np.testing.assert_allclose(packed, np.einsum('ir,rs,is->i', c, gram, c), rtol=1e-12)
