"""The compiled checks of the control step against the numpy expressions they replace."""

from __future__ import annotations

import numpy as np

from controller.kernels import all_finite, impedance_torque, rotation_log, valid_obstacles

BAD = (np.nan, np.inf, -np.inf)


def test_all_finite_is_numpys_isfinite_all():
    rng = np.random.default_rng(0)
    for trial in range(500):
        shape = [(7,), (4, 3), (0,), (2, 3, 2)][trial % 4]
        a = rng.normal(size=shape)
        if a.size and trial % 3:
            a.flat[rng.integers(a.size)] = BAD[trial % 3]
        assert all_finite(a) == bool(np.isfinite(a).all()), (trial, a)


def test_valid_obstacles_is_the_feeds_five_numpy_checks():
    rng = np.random.default_rng(1)
    for trial in range(500):
        k = 1 + trial % 5
        p, v, a = (rng.normal(size=(k, 3)) for _ in range(3))
        r = rng.uniform(0.01, 0.1, k)
        which = trial % 6
        if which < 3:
            (p, v, a)[which][rng.integers(k), rng.integers(3)] = BAD[trial % 3]
        elif which == 3:
            r[rng.integers(k)] = [0.0, -0.02, np.nan][trial % 3]
        expected = bool(np.isfinite(p).all() and np.isfinite(v).all() and np.isfinite(a).all()
                        and (r > 0).all() and np.isfinite(r).all())  # fmt: skip
        assert valid_obstacles(p, v, a, r) == expected, trial


def test_rotation_log_is_pinocchios_log3():
    """The impedance kernel's rotation error is pinocchio.log3, at angles from 1e-9 rad to
    within 1e-9 of pi (both of the kernel's branches and the switch between them)."""
    import pinocchio as pin
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(4)
    angles = np.concatenate([10.0 ** rng.uniform(-9, 0, 200), rng.uniform(0, np.pi, 300),
                             np.pi - 10.0 ** rng.uniform(-9, -1, 200)])  # fmt: skip
    out = np.zeros(3)
    for angle in angles:
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R = Rotation.from_rotvec(angle * axis).as_matrix()
        rotation_log(R, out)
        want = pin.log3(R)
        if angle > np.pi - 1e-6:  # +-axis: the same rotation
            assert min(np.linalg.norm(out - want), np.linalg.norm(out + want)) < 1e-6
        else:
            np.testing.assert_allclose(out, want, atol=1e-9)


def test_impedance_torque_is_the_documented_formula():
    """The loop-and-Cholesky kernel against the formula in numpy (matrix inverses), on random
    positive definite mass matrices and Jacobians."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        A = rng.normal(size=(7, 7))
        M = A @ A.T + 0.5 * np.eye(7)
        J = rng.normal(size=(6, 7))
        nle, q, dq, posture = (rng.normal(size=7) for _ in range(4))
        e, v_d, a_d = (rng.normal(size=6) for _ in range(3))
        K = rng.uniform(10.0, 2000.0, 6)
        zeta, Kn, Dn, damping = 1.0, 10.0, 6.3, 1e-4
        tau, metric = impedance_torque(J, M, nle, q, dq, e, v_d, a_d, K, zeta, Kn, Dn, posture,
                                       damping)  # fmt: skip
        Minv = np.linalg.inv(M)
        Lam = np.linalg.inv(J @ Minv @ J.T + damping * np.eye(6))
        D = 2.0 * zeta * np.sqrt(K * np.diag(Lam))
        wrench = K * e + D * (v_d - J @ dq) + Lam @ a_d
        tp = Kn * (posture - q) - Dn * dq
        want = J.T @ wrench + tp - J.T @ Lam @ J @ Minv @ tp + nle
        np.testing.assert_allclose(tau, want, rtol=1e-9, atol=1e-9 * np.abs(want).max())
        np.testing.assert_allclose(metric, J.T @ Lam @ J, rtol=1e-9, atol=1e-9)
