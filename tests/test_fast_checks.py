"""The cheap forms of the path's checks against their reference definitions.

- the KKT inertia count (LDL^T pivots) against the eigenvalues of the same matrix;
- the stability and lock-up verdicts of :class:`kcsusp.stability.Reduced` (Cholesky bound,
  KKT inertia) against the definitions (eigenvalues of the reduced stiffness on the QR null
  space, smallest singular value of the rows), on stable, unstable and nearly rank-deficient
  cases, and the lazy margins against the eager computation;
- the batched assembly matrix against the row-by-row one, and its determinant sign;
- the stacked joint Jacobians and frame placements of a Kinematics snapshot against
  Pinocchio's own per-joint and per-frame values.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg as sla

import kcsusp
import kcsusp.batched as B
from kcsusp import stability as S
from kcsusp.shipped import model_files


def _models():
    return model_files()[:4]


def test_kkt_inertia_counts_negative_eigenvalues():
    rng = np.random.default_rng(3)
    for n in (1, 2, 7, 30, 49):
        for _ in range(60):
            K = rng.normal(size=(n, n))
            K = K + K.T
            if n > 3:
                K[: n // 3, : n // 3] = 0.0  # a KKT-like zero block forces 2x2 pivots
            assert S.kkt_negative_pivots(K) == int(np.sum(np.linalg.eigvalsh(K) < 0.0))


def _exact(H, A, scale, stab_tol, lock_tol):
    """The definitions, written out: QR null space, SVD rank margin, reduced eigenvalues."""
    As = A * scale[None, :]
    Hs = H * scale[:, None] * scale[None, :]
    Hs = 0.5 * (Hs + Hs.T)
    m = As.shape[0]
    Q, R = sla.qr(As.T, mode="full")
    sv = np.linalg.svd(R[:m], compute_uv=False)
    rank = sv[-1] / max(sv[0], 1.0)
    Z = Q[:, m:]
    ev = np.linalg.eigvalsh(Z.T @ Hs @ Z)
    return rank < lock_tol, bool(len(ev) and ev[0] < -stab_tol * max(abs(ev[-1]), 1.0)), ev, rank


@pytest.mark.parametrize("case", ["stable", "unstable", "near-lockup", "lockup"])
def test_reduced_verdicts_match_the_definitions(case):
    rng = np.random.default_rng({"stable": 1, "unstable": 2, "near-lockup": 3, "lockup": 4}[case])
    nv, m = 20, 8
    scale = np.where(np.arange(nv) % 2, 0.3, 1.0)
    for trial in range(25):
        A = rng.normal(size=(m, nv))
        B = rng.normal(size=(nv, nv))
        H = B @ B.T * 1e6 + rng.normal(size=(nv, nv)) * 1e3  # not symmetric away from equilibrium
        if case == "unstable":
            Z = sla.null_space(A)
            z = Z @ rng.normal(size=Z.shape[1])
            H -= 5e6 * (trial + 1) * np.outer(z, z) / (z @ z) * np.linalg.norm(B) ** 2 / nv
        if case in ("near-lockup", "lockup"):
            A[-1] = A[0] + (1e-5 if case == "near-lockup" else 1e-9) * rng.normal(size=nv)
        red = S.Reduced(H, A, scale)
        locked, unstable, ev, rank = _exact(H, A, scale, 1e-7, 1e-6)
        assert red.locked(1e-6) == locked
        if not locked:
            assert red.unstable(1e-7) == unstable
        # the numbers, computed when read, are the definitions'
        np.testing.assert_allclose(red.eigenvalues, ev, rtol=1e-9, atol=1e-9 * abs(ev).max())
        assert red.rank_margin == pytest.approx(rank, rel=1e-9)
        assert red.free_motions == nv - m
    if case == "unstable":
        assert unstable  # the family is unstable (checked by the definitions)
    if case == "lockup":
        assert locked


@pytest.mark.parametrize("path", _models(), ids=lambda p: p.stem)
def test_batched_assembly_matrix_equals_rows(path):
    for mode in ("kinematic", "compliant"):
        susp = kcsusp.load_model(path, mode=mode)
        nclos = sum(c.size for c in susp.closures)
        for seed in range(3):
            dq = np.random.default_rng(seed).normal(size=susp.nv) * 0.05
            kin = susp.kinematics(pin.integrate(susp.model, susp.neutral(), dq))
            rows = np.vstack([c.evaluate(kin)[1] for c in susp.closures]) if nclos else np.zeros((0, susp.nv))
            ref = S.assembly_matrix(susp, kin, rows)
            fast = S._AssemblyPlan.of(susp).matrix(susp, kin, rows)  # compiled rows where numba is
            with B.numpy_path():
                plain = S._AssemblyPlan.of(susp).matrix(susp, kin, rows)
            assert (ref is None) == (fast is None) == (plain is None)
            if ref is None:
                continue
            # the batch sums the same products in another order: round-off of the entries
            np.testing.assert_allclose(fast, ref, rtol=0, atol=1e-12 * max(1.0, np.abs(ref).max()))
            np.testing.assert_allclose(plain, ref, rtol=0, atol=1e-12 * max(1.0, np.abs(ref).max()))
            sign, _ = np.linalg.slogdet(ref)
            assert S.assembly_sign(susp, kin, rows) == int(sign)


def test_det_sign_matches_slogdet():
    rng = np.random.default_rng(5)
    for n in (1, 4, 33):
        for _ in range(50):
            A = rng.normal(size=(n, n))
            assert S._det_sign(A) == int(np.linalg.slogdet(A)[0])
    assert S._det_sign(np.ones((3, 3))) == 0
    assert S._det_sign(np.full((2, 2), np.nan)) == 0
    assert S._det_sign(np.array([[1.0, np.inf], [0.0, 1.0]])) == 0
    for perm, sign in (([1, 0, 2], -1), ([1, 2, 0], 1), ([2, 1, 0], -1)):  # row interchanges only
        assert S._det_sign(np.eye(3)[perm]) == sign
        assert S._det_sign(-np.eye(3)[perm]) == -sign


def test_compiled_det_sign_matches_lapack():
    """The compiled sign (what the branch check uses with numba) equals the LAPACK one on
    random, permuted, singular and non-finite matrices, and leaves its input alone."""
    from kcsusp import batched

    K = batched._K
    if K is None:
        pytest.skip("numba is not installed: the LAPACK sign is the only one")
    rng = np.random.default_rng(9)
    cases = [rng.normal(size=(n, n)) for n in (1, 2, 5, 21, 33, 49) for _ in range(40)]
    cases += [np.ones((3, 3)), np.zeros((4, 4)), np.full((2, 2), np.nan), np.array([[1.0, np.inf], [0.0, 1.0]]),
              np.array([[0.0, 1.0], [1.0, 0.0]]), np.diag([1.0, -2.0, 3.0])]
    cases += [s * np.eye(3)[perm] for perm in ([1, 0, 2], [1, 2, 0], [2, 1, 0]) for s in (1.0, -1.0)]
    for A in cases:
        before = A.copy()
        assert int(K.det_sign(A)) == S._det_sign(A)
        np.testing.assert_array_equal(A, before)


@pytest.mark.parametrize("path", _models(), ids=lambda p: p.stem)
def test_kinematics_snapshot_equals_pinocchio(path):
    susp = kcsusp.load_model(path, mode="compliant")
    q = pin.integrate(susp.model, susp.neutral(), np.random.default_rng(0).normal(size=susp.nv) * 0.1)
    data = susp.model.createData()
    kin = susp.kinematics(q, data)
    ref = susp.model.createData()
    pin.computeJointJacobians(susp.model, ref, q)
    pin.updateFramePlacements(susp.model, ref)
    for j in range(1, susp.model.njoints):
        Jj = pin.getJointJacobian(susp.model, ref, j, pin.ReferenceFrame.WORLD).reshape(6, susp.nv)
        assert np.array_equal(kin._J[j], Jj)
    assert not np.any(kin._J[0])
    frames = np.arange(susp.model.nframes)
    P, R = kin.frame_points(frames), kin.frame_rotations(frames)
    for f in range(susp.model.nframes):
        np.testing.assert_allclose(P[f], ref.oMf[f].translation, rtol=0, atol=1e-14)
        np.testing.assert_allclose(R[f], ref.oMf[f].rotation, rtol=0, atol=1e-14)
    # the Jacobian stack is a copy: reusing the Data for another configuration leaves it
    J_before = kin._J.copy()
    susp.kinematics(susp.neutral(), data)
    assert np.array_equal(kin._J, J_before)


@pytest.mark.parametrize("path", _models(), ids=lambda p: p.stem)
def test_compiled_step_limits_equal_numpy(path):
    """The path's step limits (largest hardpoint speed and body angular speed along a
    tangent) from the compiled kernel and from the numpy reference agree to round-off."""
    from kcsusp import path as P

    for mode in ("kinematic", "compliant"):
        susp = kcsusp.load_model(path, mode=mode)
        rng = np.random.default_rng(7)
        kin = susp.kinematics(pin.integrate(susp.model, susp.neutral(), rng.normal(size=susp.nv) * 0.05))
        pose = P._pose(susp, kin)
        for _ in range(3):
            tv = rng.normal(size=susp.nv)
            fast = P._rate_limits(susp, kin, tv, pose)
            with B.numpy_path():
                ref = P._rate_limits(susp, kin, tv, pose)
            assert fast[1] > 0.0
            np.testing.assert_allclose(fast, ref, rtol=1e-13, atol=0.0)
