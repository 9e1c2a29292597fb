"""The mixed-mu upper bound (real and complex scalars, a full complex block)."""

import numpy as np
import pytest

pytest.importorskip("cvxpy")
dkpy = pytest.importorskip("dkpy")

from baselines.mixed_mu import mixed_mu_upper  # noqa: E402


def _dkpy_bound(M, n_scalar, full_shape=None):
    blocks = [dkpy.ComplexFullBlock(1, 1) for _ in range(n_scalar)]
    if full_shape is not None:
        blocks.append(dkpy.ComplexFullBlock(full_shape[1], full_shape[0]))
    return float(dkpy.SsvLmiBisection().compute_ssv(M[:, :, None], blocks)[0][0])


def test_without_real_blocks_it_is_the_complex_bound():
    rng = np.random.default_rng(1)
    for shape, full in (((4, 4), None), ((6, 5), (3, 2))):
        M = rng.normal(size=shape) + 1j * rng.normal(size=shape)
        n_scalar = shape[0] - (full[0] if full else 0)
        assert mixed_mu_upper(M, 0, n_scalar, full) == pytest.approx(
            _dkpy_bound(M, n_scalar, full), rel=3e-3)


def test_one_real_scalar():
    """mu of a scalar m for a real delta is |m| if m is real, else 0."""
    assert mixed_mu_upper(np.array([[2.0 + 0j]]), 1, 0) == pytest.approx(2.0, rel=2e-3)
    assert mixed_mu_upper(np.array([[1.0 + 1.0j]]), 1, 0) < 1e-5
    assert mixed_mu_upper(np.array([[1.0 + 1.0j]]), 0, 1) == pytest.approx(np.sqrt(2), rel=2e-3)


def test_real_blocks_never_raise_the_bound_and_diagonal_is_exact():
    rng = np.random.default_rng(2)
    M = rng.normal(size=(5, 5)) + 1j * rng.normal(size=(5, 5))
    assert mixed_mu_upper(M, 3, 2) <= mixed_mu_upper(M, 0, 5) * (1 + 3e-3)
    # a diagonal M: mu is the largest |m_ii| over the complex entries and the real
    # entries with a real value
    Md = np.diag([0.5 + 2j, 1.5 + 0j, 0.7 + 0.1j])
    assert mixed_mu_upper(Md, 2, 1) == pytest.approx(1.5, rel=3e-3)


def test_shape_mismatch_is_an_error():
    with pytest.raises(ValueError, match="does not fit"):
        mixed_mu_upper(np.eye(3), 2, 2)
