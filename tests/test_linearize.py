"""Linearisation about upright (Eq. 3.26-3.29) and of the PFL system (Eq. 3.30-3.33)."""

import numpy as np
import pytest

from plant import Acrobot, linearize_pfl, linearize_upright, numerical_jacobian


@pytest.fixture
def model():
    return Acrobot()


def test_upright_matches_numerical_jacobian(model):
    A, B = linearize_upright(model)
    An, Bn = numerical_jacobian(lambda x, u: model.derivative(x, u), np.zeros(4), 0.0)
    np.testing.assert_allclose(A, An, atol=1e-7)
    np.testing.assert_allclose(B, Bn, atol=1e-7)


def test_upright_entries_eq_3_28(model):
    """Printed entries of Eq. 3.28a/b, with A(4,2) of opposite sign to the print (erratum 1)."""
    p = model.params
    A, B = linearize_upright(model)
    assert A[2, 0] == pytest.approx(p.g / p.r_b, rel=1e-12)
    assert A[2, 1] == pytest.approx(-p.m_p * p.l * p.g / (p.m_b * p.r_b**2), rel=1e-12)
    assert A[3, 0] == pytest.approx(-p.g * (p.r_p - p.r_b + p.l) / (p.r_b * p.r_p), rel=1e-12)
    a42 = p.g * (p.m_b * p.r_b**2 + p.m_p * p.l**2 + p.m_p * p.r_p * p.l) / (p.m_b * p.r_p * p.r_b**2)
    assert A[3, 1] == pytest.approx(+a42, rel=1e-12)
    assert A[3, 1] == pytest.approx(81.68, abs=0.005)
    assert B[2, 0] == pytest.approx(-(p.l + p.r_p) / (p.m_b * p.r_p * p.r_b**2), rel=1e-12)
    b4 = (p.m_b * p.r_b**2 + p.m_p * p.l**2 + p.m_p * p.r_p**2 + 2 * p.m_p * p.l * p.r_p) / (
        p.m_b * p.m_p * p.r_b**2 * p.r_p**2)
    assert B[3, 0] == pytest.approx(b4, rel=1e-12)


def test_upright_eigenvalues_eq_3_29(model):
    A, _ = linearize_upright(model)
    eig = np.sort(np.linalg.eigvals(A).real)
    np.testing.assert_allclose(eig, [-9.4193, -4.1809, 4.1809, 9.4193], atol=5e-5)


def test_printed_sign_of_a42_does_not_give_eq_3_29(model):
    """The anti-test of erratum 1: with A(4,2) as printed the eigenvalues are not ±9.4193, ±4.1809."""
    A, _ = linearize_upright(model)
    A[3, 1] = -A[3, 1]
    eig = np.sort_complex(np.linalg.eigvals(A))
    assert not np.allclose(np.sort(np.abs(eig)), [4.1809, 4.1809, 9.4193, 9.4193], atol=1e-2)


def test_pfl_matches_numerical_jacobian(model):
    A, B = linearize_pfl(model)
    An, Bn = numerical_jacobian(lambda x, u: model.pfl_derivative(x, u), np.zeros(4), 0.0)
    np.testing.assert_allclose(A, An, atol=1e-7)
    np.testing.assert_allclose(B, Bn, atol=1e-9)


def test_pfl_entries_and_eigenvalues_eq_3_32_3_33(model):
    p = model.params
    A, B = linearize_pfl(model)
    den = p.m_b * p.r_b**2 + p.m_p * p.r_p**2 + p.m_p * p.l**2 + 2 * p.m_p * p.r_p * p.l
    assert A[2, 0] == pytest.approx(p.g * (p.m_b * p.r_b + p.m_p * p.r_p + p.m_p * p.l) / den, rel=1e-12)
    assert A[2, 1] == pytest.approx(p.m_p * p.r_p * p.g / den, rel=1e-12)
    assert B[2, 0] == pytest.approx(-(p.m_p * p.r_p**2 + p.m_p * p.r_p * p.l) / den, rel=1e-12)
    assert B[3, 0] == 1.0
    eig = np.sort(np.linalg.eigvals(A).real)
    np.testing.assert_allclose(eig, [-4.2610, 0.0, 0.0, 4.2610], atol=5e-5)
