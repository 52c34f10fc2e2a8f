"""What a converged point is: stable, at a fold, locked up, and on which assembly branch.

Functions of a suspension, a configuration's :class:`~kcsusp.model.Kinematics` and the
exact tangent ``H`` / constraint Jacobian ``J`` of the solve (tangent coordinates, SI,
global axes). They know elements and constraints only through the suspension's data.

- **Reduced stiffness**: ``Z^T H Z`` on the null space ``Z`` of the scaled constraint
  Jacobian (rotational coordinates scaled by ``L_REF`` so that N/m and N*m/rad compare).
  Its smallest eigenvalue is the stiffness margin; a negative one is an unstable
  equilibrium, and the eigenvector names the motion (body and kind).
- **Rank margin**: smallest singular value of the scaled constraint Jacobian over the
  largest (or over 1, when the largest is smaller); below the lock-up tolerance the
  constraints no longer determine the motion (a dead centre).
- **Verdicts first** (:class:`Reduced`): whether a point is locked up or unstable is
  decided from a Cholesky lower bound on the rank margin and the inertia of the scaled KKT
  matrix (an LDL^T factorisation: ``m`` negative pivots exactly when the reduced stiffness
  has none); the eigen-decomposition, the SVD and the modes are computed only when a
  number is read or a verdict is close, and then give the same verdict as the definitions.
- **Assembly sign**: the sign of ``det A`` of the square matrix of the kinematic
  mechanism with every corner's wheel-centre height and the rack held (in compliant mode
  also each bushing's directions that are rigid in kinematic mode). ``det A`` is a
  continuous function of the configuration that vanishes only at a singular pose, so the
  sign is the same on one assembly branch and differs on the mirror assembly.
"""

from __future__ import annotations

import math
import numpy as np

from ._lapack import dgetrf as _getrf, dpotrf as _potrf, dsytrf as _sytrf, dtrtri as _trtri, qr_full as _qr_full

from .kinematics import cross3, point_jacobian, skew


class Reduced:
    """The reduced tangent at a point, computed as far as a question needs it.

    The verdicts come first and cheaply: :meth:`locked` from the eigenvalues of the scaled
    rows' Gram matrix ``A A^T`` [m, m], :meth:`unstable` from the inertia of the scaled
    symmetric KKT matrix ``[Hs A^T; A 0]`` (one symmetric-indefinite LDL^T factorisation,
    LAPACK ``dsytrf``): with ``A`` of full rank ``m`` it has exactly ``m`` negative
    eigenvalues plus one for each negative eigenvalue of ``Z^T Hs Z`` (Sylvester's law of
    inertia on the null-space basis). Only when a verdict is close (a negative pivot
    beyond the ``m``, or a Gram estimate of the rank margin below ``RANK_SAFE``) is it
    decided by the exact definitions below, which are also what the numbers are:
    ``eigenvalues`` [N/m, scaled] of ``Z^T Hs Z`` (QR null space ``Z``, ascending),
    ``rank_margin`` (the smallest singular value of the scaled rows over max(largest, 1)),
    ``left_null`` (the row combination of that singular value) and ``modes`` (scaled
    tangent directions, one per eigenvalue), each computed when first read."""

    __slots__ = ("nv", "m", "_A", "_Hs", "_ev", "_rank", "_left", "_Z", "_Hr", "_modes", "_negatives",
                 "_rank_estimate")

    def __init__(self, H, rows, scale):
        self.nv = H.shape[0]
        self.m = rows.shape[0]
        self._A = rows * scale[None, :]
        Hs = H * scale[:, None] * scale[None, :]
        self._Hs = 0.5 * (Hs + Hs.T)
        self._ev = self._rank = self._left = self._Z = self._Hr = self._modes = None
        self._negatives = self._rank_estimate = None

    @property
    def free_motions(self) -> int:
        """How many motions the rows leave free (``nv - m``, at least 0)."""
        return max(self.nv - self.m, 0)

    # ---------------------------------------------------------------- exact (on demand)
    def _null_space(self):
        if self._Z is None:
            A, m = self._A, self.m
            if m == 0:
                self._Z = np.eye(self.nv)
                self._rank, self._left = 1.0, np.zeros(0)
            else:
                # A^T = Q R: the singular values of R are those of A; Q's last columns span null(A)
                Q, R = _qr_full(A.T)
                _, sv, vt = np.linalg.svd(R[:m], full_matrices=False)
                # dimensionless (rows [m], rotations scaled by L_REF): a single row that vanishes
                # at a dead centre counts, as a ratio of singular values would not
                self._rank = float(sv[-1] / max(sv[0], 1.0))
                self._left = vt[-1]  # A = R^T Q^T, R = U S V^T: A's left singular vectors are V's columns
                self._Z = Q[:, m:]
        return self._Z

    @property
    def rank_margin(self) -> float:
        """Smallest singular value of the scaled rows / max(largest, 1)."""
        self._null_space()
        return self._rank

    @property
    def left_null(self) -> np.ndarray:
        """The row combination of the smallest singular value [m]."""
        self._null_space()
        return self._left

    @property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the symmetric reduced tangent [N/m, scaled], ascending."""
        if self._ev is None:
            Z = self._null_space()
            if Z.shape[1] == 0:
                self._Hr, self._ev = np.zeros((0, 0)), np.zeros(0)
            else:
                self._Hr = Z.T @ self._Hs @ Z
                self._ev = np.linalg.eigvalsh(self._Hr)
        return self._ev

    @property
    def modes(self) -> np.ndarray:
        """[nv, k] scaled tangent directions, one per eigenvalue (computed when asked)."""
        if self._modes is None:
            self.eigenvalues
            Z = self._Z
            if Z.shape[1] == 0:
                self._modes = np.zeros((Z.shape[0], 0))
            else:
                _, vec = np.linalg.eigh(self._Hr)
                self._modes = Z @ vec
        return self._modes

    # ---------------------------------------------------------------- verdicts
    def rank_bound(self) -> float:
        """A lower bound on the rank margin from the Cholesky factor ``L`` of ``A A^T``:
        ``sigma_min >= 1 / ||L^-1||_F`` and ``sigma_max <= ||A||_F`` (loose by at most a
        factor ``m``; 0 when the Gram matrix is not numerically positive definite)."""
        if self._rank_estimate is None:
            if self.m == 0:
                self._rank_estimate = 1.0
            else:
                G = self._A @ self._A.T
                c, info = _potrf(G, lower=1)
                bound = 0.0
                if info == 0:
                    inv, info = _trtri(c, lower=1)
                    if info == 0:
                        low = inv[_lower_triangle(self.m)]
                        top = math.sqrt(max(float(np.trace(G)), 0.0))
                        bound = 1.0 / math.sqrt(float(low @ low)) / max(top, 1.0)
                self._rank_estimate = bound if math.isfinite(bound) else 0.0
        return self._rank_estimate

    def locked(self, tolerance: float) -> bool:
        """``rank_margin < tolerance``, decided by the Cholesky bound when it is far above."""
        if self._rank is None and tolerance <= 1e-2 * RANK_SAFE and self.rank_bound() > RANK_SAFE:
            return False
        return self.rank_margin < tolerance

    def negative_pivots(self) -> int:
        """Negative eigenvalues of the scaled symmetric KKT matrix (its LDL^T inertia)."""
        if self._negatives is None:
            nv, m = self.nv, self.m
            K = np.zeros((nv + m, nv + m))
            K[:nv, :nv] = self._Hs
            K[nv:, :nv] = self._A
            K[:nv, nv:] = self._A.T
            self._negatives = kkt_negative_pivots(K)
        return self._negatives

    def unstable(self, tolerance: float) -> bool:
        """A negative reduced stiffness beyond ``tolerance`` relative to the largest
        (:func:`is_unstable`); decided by the KKT inertia when it has exactly ``m``
        negative pivots and the rows are clearly of full rank."""
        if self.free_motions == 0:
            return False
        if (self._ev is None and self.m <= self.nv and self.rank_bound() > RANK_SAFE
                and self.negative_pivots() == self.m):
            return False
        ev = self.eigenvalues
        return bool(len(ev) and ev[0] < -tolerance * max(abs(ev[-1]), 1.0))


#: a lower bound on the rank margin above this decides "full rank" without the SVD, for a
#: lock-up tolerance up to 1e-2 of it (the bound's round-off is below 1e-7 of the largest
#: singular value); typical margins are 5e-3..5e-2
RANK_SAFE = 1e-4


_TRIL = {}


def _lower_triangle(m):
    """``numpy.tril_indices(m)`` (cached: it costs more than the factorisation it reads)."""
    idx = _TRIL.get(m)
    if idx is None:
        idx = _TRIL[m] = np.tril_indices(m)
    return idx


def kkt_negative_pivots(K) -> int:
    """The number of negative eigenvalues of a symmetric matrix ``K`` from its
    Bunch-Kaufman LDL^T factorisation (LAPACK ``dsytrf``: 1x1 and 2x2 diagonal blocks)."""
    ldu, ipiv, info = _sytrf(K, lower=1)
    if info < 0:
        raise ValueError(f"dsytrf: argument {-info} is invalid")
    piv, d = ipiv.tolist(), ldu.diagonal().tolist()  # plain floats: cheaper than array ops at this size
    neg, k, n = 0, 0, len(piv)
    while k < n:
        if piv[k] > 0:  # a 1x1 block
            neg += d[k] < 0.0
            k += 1
        else:  # a 2x2 block: one negative eigenvalue when det < 0, two when det > 0 and trace < 0
            a, c, b = d[k], d[k + 1], float(ldu[k + 1, k])
            det = a * c - b * b
            neg += 1 if det < 0.0 else (2 if det > 0.0 and a + c < 0.0 else 0)
            k += 2
    return int(neg)


def reduced_tangent(H, rows, scale) -> Reduced:
    """The reduced tangent of ``H`` [nv, nv] on the null space of the scaled constraint rows
    ``rows`` [m, nv] (``scale`` [nv]); its quantities are computed as they are read."""
    return Reduced(H, rows, scale)


def stiffness_margin(red: Reduced) -> float:
    """Smallest reduced stiffness [N/m] (scaled); ``nan`` when no motion is free (the rig
    and the rack hold every motion: there is nothing that could be unstable)."""
    return float(red.eigenvalues[0]) if len(red.eigenvalues) else float("nan")


def is_unstable(red: Reduced, tolerance: float) -> bool:
    """A negative reduced stiffness below ``-tolerance * max(|largest|, 1)``."""
    return red.unstable(tolerance)


# ---------------------------------------------------------------------- naming motions

def describe_mode(susp, kin, mode_scaled) -> tuple:
    """Which body moves in a tangent direction (scaled coordinates), and how: ``("the
    lower_rear spins about its own axis (97 % of the mode)", "rotation")``."""
    v = np.asarray(mode_scaled, float) * susp.coordinate_scale
    model = susp.model
    best, best_j = -1.0, 0
    share = np.zeros(model.njoints)
    vs = np.asarray(mode_scaled, float)
    for j in range(1, model.njoints):
        i, n = model.idx_vs[j], model.nvs[j]
        share[j] = float(vs[i:i + n] @ vs[i:i + n])
    # a massless cross of a universal joint belongs to its link
    owner = {}
    for j in range(1, model.njoints):
        name = susp.body_names.get(j)
        owner[j] = j if name is not None else _named_child(susp, j)
    acc = {}
    for j in range(1, model.njoints):
        acc[owner[j]] = acc.get(owner[j], 0.0) + share[j]
    for j, s in acc.items():
        if s > best:
            best, best_j = s, j
    name = susp.body_names.get(best_j, f"joint {best_j}")
    U, W = kin.body(best_j)
    omega = W @ v
    points = [kin.oMf[f].translation for f in _body_frames(susp, best_j)]
    vel = [point_jacobian(U, W, p) @ v for p in points] or [U @ v]
    rot = float(np.linalg.norm(omega)) * 0.3  # [m/s-equivalent at L_REF]
    trans = max(float(np.linalg.norm(x)) for x in vel)
    total = 100.0 * best / max(float(vs @ vs), 1e-300)
    if rot > 2.0 * trans and len(points) >= 2:
        a, b = _farthest_pair(points)
        axis = (b - a) / max(np.linalg.norm(b - a), 1e-12)
        ang = math.degrees(math.acos(min(1.0, abs(float(axis @ omega)) / max(np.linalg.norm(omega), 1e-300))))
        if ang < 15.0:
            return f"the {name} spins about its own axis ({total:.0f} % of the mode)", "rotation"
        return (f"the {name} rotates about an axis {ang:.0f} deg off its own ({total:.0f} % of the mode)",
                "rotation")
    if rot > 2.0 * trans:
        k = int(np.argmax(np.abs(omega)))
        return f"the {name} rotates about {'xyz'[k]} ({total:.0f} % of the mode)", "rotation"
    u = vel[int(np.argmax([np.linalg.norm(x) for x in vel]))]
    k = int(np.argmax(np.abs(u)))
    return f"the {name} moves along {'xyz'[k]} ({total:.0f} % of the mode)", "translation"


def _named_child(susp, j):
    model = susp.model
    for c in range(j + 1, model.njoints):
        if model.parents[c] == j and susp.body_names.get(c) is not None:
            return c
    return j


def _body_frames(susp, joint):
    return [f for f in susp.hardpoints.values() if susp.model.frames[f].parentJoint == joint]


def _farthest_pair(points):
    best, pair = -1.0, (points[0], points[-1])
    for i in range(len(points)):
        for k in range(i + 1, len(points)):
            d = float(np.linalg.norm(points[i] - points[k]))
            if d > best:
                best, pair = d, (points[i], points[k])
    return pair


# ---------------------------------------------------------------------- assembly branch

def assembly_matrix(susp, kin, closure_rows) -> np.ndarray | None:
    """Rows of the kinematic mechanism with its free motions held: the closure rows
    ``closure_rows`` [k, nv] (as the solve assembled them), the rack, every wheel-centre
    height, and in compliant mode each bushing's rigid-in-kinematic-mode directions.
    None when the rows do not make a square matrix (a redundant closure)."""
    rows = [closure_rows]
    nv = susp.nv
    if susp.rack is not None:
        e = np.zeros((1, nv))
        e[0, susp.rack.idx_v] = 1.0
        rows.append(e)
    for c in susp.corners:
        U, W = kin.body(c.wheel.joint)
        rows.append(point_jacobian(U, W, kin.oMf[c.wheel.centre_frame].translation)[2:3])
    for b in susp.bushings:
        r = _bushing_rigid_rows(b, kin)
        if r is not None:
            rows.append(r)
    A = np.vstack(rows)
    if A.shape[0] != A.shape[1]:
        return None
    return A * susp.coordinate_scale[None, :]


class _AssemblyPlan:
    """What :func:`assembly_matrix` gathers, fixed per suspension: the rack column, the
    wheels, and every bushing with rigid-in-kinematic-mode directions stacked (frames I and
    J, joints, the selection rows padded to six)."""

    def __init__(self, susp):
        self.rack = susp.rack.idx_v if susp.rack is not None else None
        self.wheels = [(c.wheel.joint, c.wheel.centre_frame) for c in susp.corners]
        picked = [(b, _rigid_selection(b)) for b in susp.bushings]
        picked = [(b, S) for b, S in picked if S is not None]
        self.fi = np.array([b.frame_i for b, _ in picked], dtype=np.intp)
        self.fj = np.array([b.frame_j for b, _ in picked], dtype=np.intp)
        self.ja = np.array([b.joint_a for b, _ in picked], dtype=np.intp)
        self.jb = np.array([b.joint_b for b, _ in picked], dtype=np.intp)
        S = np.zeros((len(picked), 6, 6))
        valid = []
        for k, (_, Sk) in enumerate(picked):
            S[k, :len(Sk)] = Sk
            valid += range(6 * k, 6 * k + len(Sk))
        self.S, self.valid = S, np.array(valid, dtype=np.intp)
        self.nsel = np.array([len(Sk) for _, Sk in picked], dtype=np.intp)
        self.nrows = susp.nv - (self.rack is not None) - len(self.wheels) - len(self.valid)

    @classmethod
    def of(cls, susp) -> "_AssemblyPlan":
        plan = susp._support_cache.get("assembly_plan")
        if plan is None:
            plan = susp._support_cache["assembly_plan"] = cls(susp)
        return plan

    def matrix(self, susp, kin, closure_rows):
        """The same matrix as :func:`assembly_matrix`, the bushing rows in one batch."""
        if closure_rows.shape[0] != self.nrows:
            return None
        nv = susp.nv
        A = np.empty((nv, nv))
        k = closure_rows.shape[0]
        A[:k] = closure_rows
        if self.rack is not None:
            A[k] = 0.0
            A[k, self.rack] = 1.0
            k += 1
        for joint, frame in self.wheels:  # vertical velocity of the wheel centre c: u_z + (w x c)_z
            c = kin.oMf[frame].translation
            Jw = kin._J[joint]
            A[k] = Jw[2] + c[1] * Jw[3] - c[0] * Jw[4]
            k += 1
        if len(self.valid):
            from .batched import kernels

            K = kernels()
            if K is not None:  # the compiled rows (the numpy lines below are the reference)
                R, t = kin.placements()
                parent, local_R, local_t = susp.frame_locals()
                K.assembly_bushing_rows(A, k, kin._J, R, t, parent, local_R, local_t, self.fi, self.fj, self.ja,
                                        self.jb, self.S, self.nsel)
                A *= susp.coordinate_scale[None, :]
                return A
            RiT = kin.frame_rotations(self.fi).transpose(0, 2, 1)
            p = kin.frame_points(self.fj)
            d = kin._J[self.jb] - kin._J[self.ja]  # [nb, 6, nv]: relative twist columns
            dW = d[:, 3:]
            sk = np.zeros((len(p), 3, 3))
            sk[:, 0, 1], sk[:, 0, 2], sk[:, 1, 2] = -p[:, 2], p[:, 1], -p[:, 0]
            sk[:, 1, 0], sk[:, 2, 0], sk[:, 2, 1] = p[:, 2], -p[:, 1], p[:, 0]
            vel = d[:, :3] - sk @ dW  # relative velocity of the material points at p
            T = np.concatenate([RiT @ vel, RiT @ dW], axis=1)  # [nb, 6, nv] in frames I
            A[k:] = (self.S @ T).reshape(-1, nv)[self.valid]
        return A * susp.coordinate_scale[None, :]


def assembly_sign(susp, kin, closure_rows) -> int:
    """+1 / -1: the assembly branch (sign of ``det A``); 0 when undetermined (a singular
    pose, or no square matrix for this topology). ``A`` is :func:`assembly_matrix`'s,
    gathered in one batch (:class:`_AssemblyPlan`)."""
    A = _AssemblyPlan.of(susp).matrix(susp, kin, closure_rows)
    if A is None:
        return 0
    from .batched import kernels

    K = kernels()
    if K is not None:  # compiled (the LAPACK sign below is the reference)
        return int(K.det_sign(A))
    return _det_sign(A)


def _det_sign(A) -> int:
    """The sign of ``det A`` from its LU factorisation (LAPACK ``dgetrf``, as
    ``numpy.linalg.slogdet``): 0 when a pivot is zero or the matrix is not finite."""
    if not math.isfinite(float(np.add.reduce(A, axis=None))):  # a nan or inf anywhere (or overflow)
        return 0
    lu, piv, info = _getrf(A)
    if info != 0:  # info > 0: an exact zero pivot
        return 0
    odd = sum(1 for x in lu.diagonal().tolist() if x < 0.0)
    odd += sum(1 for i, p in enumerate(piv.tolist()) if p != i)  # row interchanges
    return -1 if odd % 2 else 1


def _bushing_rigid_rows(b, kin):
    """The bushing's relative velocity components (in its frame I) that its kinematic
    equivalent holds rigid: translations for a ball, plus the link spin for a universal
    joint, plus the two cross rotations for a revolute, all six for a fixed joint."""
    S = _rigid_selection(b)
    if S is None:
        return None
    Ri = kin.oMf[b.frame_i].rotation
    p = kin.oMf[b.frame_j].translation
    Ub, Wb = kin.body(b.joint_b)
    Ua, Wa = kin.body(b.joint_a)
    dW = Wb - Wa
    vel = (Ub - Ua) - skew(p) @ dW  # relative velocity of the material points at p
    return S[:, :3] @ (Ri.T @ vel) + S[:, 3:] @ (Ri.T @ dW)


def _rigid_selection(b):
    """[k, 6] rows picking (translation, rotation) components in frame I (cached on the bushing)."""
    cached = getattr(b, "_rigid_select", False)
    if cached is not False:
        return cached
    kind = getattr(b, "kinematic", None)
    axes = getattr(b, "kinematic_axes", ())
    eye = np.eye(6)
    if kind == "ball":
        S = eye[:3]
    elif kind == "fixed":
        S = eye
    elif kind == "universal":
        e = cross3(axes[0], axes[1])
        S = np.vstack([eye[:3], np.concatenate([np.zeros(3), e / np.linalg.norm(e)])])
    elif kind == "revolute":
        a = axes[0] / np.linalg.norm(axes[0])
        n1 = cross3(a, np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0]))
        n1 /= np.linalg.norm(n1)
        n2 = cross3(a, n1)
        S = np.vstack([eye[:3], np.concatenate([np.zeros(3), n1]), np.concatenate([np.zeros(3), n2])])
    else:
        S = None
    b._rigid_select = S
    return S


__all__ = ["Reduced", "reduced_tangent", "stiffness_margin", "is_unstable", "describe_mode",
           "assembly_matrix", "assembly_sign"]
