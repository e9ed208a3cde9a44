"""Rotation matrix and angle-wrap properties (hypothesis)."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from dpexp.physics.vessel import rotation, rotation_T_dpsi, wrap

angles = st.floats(-50.0, 50.0, allow_nan=False)


@given(angles)
def test_rotation_is_orthogonal_with_unit_determinant(psi):
    J = rotation(psi)
    np.testing.assert_allclose(J.T @ J, np.eye(3), atol=1e-14)
    assert abs(np.linalg.det(J) - 1.0) < 1e-14


@given(angles, angles)
def test_rotation_composes(a, b):
    np.testing.assert_allclose(rotation(a) @ rotation(b), rotation(a + b), atol=1e-12)


@given(angles)
def test_rotation_derivative_matches_finite_difference(psi):
    h = 1e-6
    fd = (rotation(psi + h).T - rotation(psi - h).T) / (2 * h)
    np.testing.assert_allclose(rotation_T_dpsi(psi), fd, atol=1e-9)


@given(st.floats(-1e4, 1e4, allow_nan=False))
def test_wrap_range_and_equivalence(a):
    w = float(wrap(a))
    assert -np.pi <= w < np.pi
    assert abs(np.sin(w) - np.sin(a)) < 1e-9 and abs(np.cos(w) - np.cos(a)) < 1e-9
