"""planner.curve_refine on the shipped grasp model's graph: the field's Jacobian and the energy's
gradient against finite differences, the block tridiagonal solve against a dense one, and the
refinement itself: end points kept, energy lowered, a hard keep-out not entered, the planner's
geodesic shortened where the grid's directions had made it long."""

from __future__ import annotations

import numpy as np
import pytest

from model.dataset import load_dataset
from planner.ambient import sphere_arrays
from planner.curve_length import segment_lengths
from planner.curve_refine import (
    _decode_with_jacobian,
    _energy,
    _evaluate,
    _normal_equations,
    _solve_step,
    refine_curve,
)
from planner.decoded_field import decode_on_field
from planner.geodesic import GeodesicPlanner
from tests.planner.conftest import PRETRAINED
from tests.planner.metric_spheres import metric


@pytest.fixture(scope="module")
def curve(grasp_graph) -> np.ndarray:
    """A latent polyline (40, 2) across the grasp graph's box, bent, inside it."""
    lo, hi = grasp_graph.lo, grasp_graph.hi
    t = np.linspace(0.0, 1.0, 40)
    z = lo + (hi - lo) * np.stack([0.2 + 0.6 * t, 0.3 + 0.4 * t + 0.1 * np.sin(3 * t)], 1)
    return np.ascontiguousarray(z)


def test_jacobian_matches_finite_differences(grasp_graph, curve):
    field, m, lo, scale, P, Q = grasp_graph._field_args()
    f, jac, w = np.empty(field.shape[1]), np.empty((field.shape[1], 2)), np.empty((4, 4))
    h = 1e-6
    for z in curve[::5] + 0.37 * grasp_graph.spacing:  # off the grid's nodes
        _decode_with_jacobian(field, m, lo, scale, P, Q, z[0], z[1], f, jac, w)
        np.testing.assert_allclose(f, decode_on_field(field, m, lo, scale, z[None], P, Q)[0],
                                   rtol=1e-12, atol=1e-14)  # fmt: skip
        for d in range(2):
            e = np.zeros(2)
            e[d] = h
            hi, lo_ = (decode_on_field(field, m, lo, scale, (z + s * e)[None], P, Q)[0]
                       for s in (1.0, -1.0))  # fmt: skip
            np.testing.assert_allclose(jac[:, d], (hi - lo_) / (2 * h), rtol=1e-4, atol=1e-6)


def test_gradient_matches_finite_differences_with_obstacles(grasp_graph, curve):
    """The exact gradient, the ambient factor's own dependence included (two spheres on the
    decoded curve)."""
    field, m, lo, scale, P, Q = grasp_graph._field_args()
    mid = grasp_graph.interpolate(curve[[15, 28]]).mu
    centres, sq, eta = sphere_arrays(*metric((mid[0], 0.05, 20.0), (mid[1], 0.03, 5.0)), P)
    sub, N, C = 3, len(curve), field.shape[1]
    S = (N - 1) * sub + 1
    F, J, w, gm = np.empty((S, C)), np.empty((S, C, 2)), np.empty((4, 4)), np.empty(P)

    def energy(z: np.ndarray) -> float:
        _evaluate(field, m, lo, scale, P, Q, z, sub, F, J, w)
        return _energy(F, P, sub, centres, sq, eta, gm)

    energy(curve)
    diag, off, grad = np.empty((N, 2, 2)), np.empty((N - 1, 2, 2)), np.empty((N, 2))
    _normal_equations(F, J, N, sub, P, centres, sq, eta, diag, off, grad)
    h = 1e-6
    for i in (1, 15, 16, 28, 38):
        for d in range(2):
            zp, zm = curve.copy(), curve.copy()
            zp[i, d] += h
            zm[i, d] -= h
            fd = (energy(zp) - energy(zm)) / (2 * h)
            assert grad[i, d] == pytest.approx(fd, rel=1e-4, abs=1e-7 * abs(grad).max())


def test_block_solve_matches_dense_solve():
    rng = np.random.default_rng(1)
    N, lam = 12, 0.3
    diag = np.empty((N, 2, 2))
    for i in range(N):
        a = rng.normal(size=(3, 2))
        diag[i] = a.T @ a + np.eye(2)
    off = 0.2 * rng.normal(size=(N - 1, 2, 2))
    grad = rng.normal(size=(N, 2))
    step = np.empty((N, 2))
    _solve_step(diag, off, grad, lam, step)
    n = N - 2  # the inner points
    H = np.zeros((2 * n, 2 * n))
    for k in range(n):
        block = diag[k + 1].copy()
        block[[0, 1], [0, 1]] *= 1.0 + lam
        H[2 * k : 2 * k + 2, 2 * k : 2 * k + 2] = block
        if k < n - 1:
            H[2 * k : 2 * k + 2, 2 * k + 2 : 2 * k + 4] = off[k + 1]
            H[2 * k + 2 : 2 * k + 4, 2 * k : 2 * k + 2] = off[k + 1].T
    expect = np.linalg.solve(H, -grad[1:-1].ravel()).reshape(n, 2)
    np.testing.assert_allclose(step[1:-1], expect, rtol=1e-9, atol=1e-12)
    assert np.all(step[[0, -1]] == 0.0)


def test_refinement_keeps_the_ends_lowers_the_energy_and_stays_in_the_box(grasp_graph, curve):
    field_args = grasp_graph._field_args()
    none = sphere_arrays(*metric(), 3)
    z, e0, e1, kept = refine_curve(*field_args, curve, 2, grasp_graph.lo, grasp_graph.hi, *none,
                                   np.empty(0), 20, 1e-6)  # fmt: skip
    assert kept > 0 and e1 < 0.9 * e0
    np.testing.assert_array_equal(z[[0, -1]], curve[[0, -1]])
    assert np.all(z >= grasp_graph.lo) and np.all(z <= grasp_graph.hi)


def _dense(z: np.ndarray, sub: int) -> np.ndarray:
    frac = np.arange(sub) / sub
    run = z[:-1, None] * (1.0 - frac)[:, None] + z[1:, None] * frac[:, None]
    return np.vstack([run.reshape(-1, 2), z[-1:]])


def test_refinement_stays_out_of_a_hard_keep_out(grasp_graph, curve):
    """A keep-out where the freely refined curve goes (centred on its middle sample) and the
    given curve does not come: refined again with it, the samples stay outside (eta 0: only the
    keep-out holds them off)."""
    P = grasp_graph.vae.position_dim
    args = (*grasp_graph._field_args(), curve, 2, grasp_graph.lo, grasp_graph.hi)
    free, _, _, _ = refine_curve(*args, *sphere_arrays(*metric(), P), np.empty(0), 20, 1e-6)
    centre = grasp_graph.interpolate(free[20:21]).mu[0]
    dist = np.linalg.norm(grasp_graph.interpolate(_dense(curve, 2)).mu - centre, axis=1)
    reach = 0.8 * dist.min()
    centres, sq, eta = sphere_arrays(*metric((centre, 0.03, 0.0)), P)
    z, e0, e1, kept = refine_curve(*args, centres, sq, eta, np.array([reach**2]), 20, 1e-6)
    assert kept > 0 and e1 < e0
    assert np.linalg.norm(grasp_graph.interpolate(_dense(z, 2)).mu - centre, axis=1).min() >= reach


def test_planner_geodesic_shortened_by_the_refinement(grasp_graph, grasp_mirror):
    """The grasp pair whose graph geodesic was 12.9% longer than the spline-energy one (the
    valley runs at a slant to the grid): refined, shorter by a tenth, measured on the model's
    decoder at 5 times the samples."""
    vae = grasp_graph.vae
    ds = load_dataset(PRETRAINED / "grasp.npz")
    a, b = np.random.default_rng(0).choice(len(ds.position), size=(10, 2), replace=False)[5]
    start, goal = (np.r_[ds.position[k], ds.orientation[k]] for k in (a, b))

    def length(iterations: int) -> float:
        planner = GeodesicPlanner(vae, grasp_graph, mirror=grasp_mirror,
                                  refine_iterations=iterations)  # fmt: skip
        planner.set_obstacles()
        z = planner.plan(start, goal).latent
        t = np.linspace(0.0, 1.0, 5 * len(z))
        fine = np.stack([np.interp(t, np.linspace(0, 1, len(z)), z[:, k]) for k in range(2)], 1)
        return float(segment_lengths(vae.decode(fine)).sum())

    before, after = length(0), length(10)
    assert after < 0.93 * before
