"""One compiled call for the common elements of a problem (a speed path, same numbers).

A problem's tangent is the sum of its elements' terms. Evaluated one group at a time, most of
an assembly's time goes to the interpreter: reading each frame's placement from Pinocchio,
gathering Jacobian columns, scattering blocks. :class:`FusedCore` takes the linear bushings,
ball joints, point-on-line rows, coil springs and wheel loads of a problem (the elements most
shipped layouts are made of) and evaluates all of them in one call of a compiled kernel
(:func:`kcsusp._kernels.fused_assembly`), each on the tangent columns of its own bodies, from
the joint placements and the stacked WORLD joint Jacobians of the
:class:`~kcsusp.model.Kinematics` snapshot. The other elements and rows (stops, tables, rig
and rack rows, ...) are added by the assembler as before.

The formulas are those of the element classes, written out as loops on each element's own
columns, and the numpy element-by-element assembly stays the reference:
``tests/test_fused.py`` checks the two against each other on every shipped model. Used only
when the compiled kernels are there (:func:`kcsusp.batched.kernels`); set :data:`ENABLED`
False to assemble without it.
"""

from __future__ import annotations

import numpy as np

from . import batched
from .constraints import BallJoint, PointOnLine
from .elements import Bushing, CoilSpring

#: set False to assemble without the fused call (tests compare the two)
ENABLED = True


def split(prob):
    """``(FusedCore, other element evaluators, other constraint evaluators)`` of a problem
    (``_Problem`` of :mod:`kcsusp.solve`), or None when nothing of it can be fused or the
    compiled kernels are not there."""
    if not ENABLED or batched.kernels() is None:
        return None
    bushings, springs, rest_e = [], [], []
    for e, sj in prob._element_eval:
        if isinstance(e, batched.ChassisBushingBatch) and all(type(b) is Bushing for b in e.items):
            bushings += e.items  # linear bushings only: a subclass (a table bushing) has its own law
        elif type(e) is Bushing:
            bushings.append(e)
        elif type(e) is CoilSpring:
            springs.append(e)
        else:
            rest_e.append((e, sj))
    balls, lines, rest_c = [], [], []
    for c, rows, sj in prob._constraint_eval:
        if isinstance(c, batched.BallJointBatch) and all(type(b) is BallJoint for b in c.items):
            balls += [(b, int(r)) for b, r in zip(c.items, rows[0::3])]
        elif type(c) is BallJoint:
            balls.append((c, int(rows[0])))
        elif type(c) is PointOnLine:
            lines.append((c, int(rows[0])))
        else:
            rest_c.append((c, rows, sj))
    if not (bushings or balls or lines or springs):
        return None
    static = _static(prob.susp, bushings, balls, lines, springs)
    fsp = np.array([[s.rate, s.free_length] for s in springs], dtype=float).reshape(-1, 2)
    iw = static.iw.copy()
    fw = np.zeros((len(prob.susp.corners), 16))
    for k, (corner, load) in enumerate(zip(prob.susp.corners, prob.inputs.loads)):
        wheel = corner.wheel
        iw[k, 3] = 1 if load.load_point == "moving" else 0
        fw[k, 0:3] = wheel.spin_axis_local
        fw[k, 3:6] = wheel.design_contact_local
        fw[k, 6] = wheel.radius
        fw[k, 7:10] = load.force
        fw[k, 10:13] = load.moment
        fw[k, 13:16] = load.wc_total
    return FusedCore(static, fsp, iw, fw, prob.m), rest_e, rest_c


class _Static:
    """The integer tables and support sets of the fused elements (cached on the suspension)."""

    __slots__ = ("sup_cols", "sup_w", "ib", "fb", "ic", "ipl", "isp", "iw", "O", "parent", "local_R", "local_t")


def _static(susp, bushings, balls, lines, springs) -> _Static:
    key = ("fused", tuple(id(b) for b in bushings), tuple((id(b), r) for b, r in balls),
           tuple((id(c), r) for c, r in lines), tuple((s.frame1, s.frame2, s.joint_a, s.joint_b) for s in springs))
    cache = susp._support_cache
    hit = cache.get(key)
    if hit is not None:
        return hit[0]
    sets, cols = {}, []

    def set_of(joints):
        joints = tuple(sorted(set(int(j) for j in joints)))
        if joints not in sets:
            sets[joints] = len(cols)
            cols.append(susp.support(joints)[0])
        return sets[joints]

    st = _Static()
    st.ib = np.array([[b.frame_i, b.frame_j, b.joint_a, b.joint_b, set_of((b.joint_a, b.joint_b))]
                      for b in bushings], dtype=np.int64).reshape(-1, 5)
    st.fb = np.array([list(b.k_trans) + list(b.k_rot) for b in bushings], dtype=float).reshape(-1, 6)
    st.ic = np.array([[b.frame1, b.frame2, b.joint_a, b.joint_b, set_of((b.joint_a, b.joint_b)), r]
                      for b, r in balls], dtype=np.int64).reshape(-1, 6)
    st.ipl = np.array([[c.point_frame, c.line_frame, c.joint_a, c.joint_b, set_of((c.joint_a, c.joint_b)), r]
                       for c, r in lines], dtype=np.int64).reshape(-1, 6)
    st.isp = np.array([[s.frame1, s.frame2, s.joint_a, s.joint_b, set_of((s.joint_a, s.joint_b))]
                       for s in springs], dtype=np.int64).reshape(-1, 5)
    st.iw = np.array([[c.wheel.joint, c.wheel.centre_frame, set_of((c.wheel.joint,)), 0] for c in susp.corners],
                     dtype=np.int64).reshape(-1, 4)
    maxw = max([len(c) for c in cols] + [1])
    st.sup_cols = np.zeros((max(len(cols), 1), maxw), dtype=np.int64)
    st.sup_w = np.zeros(max(len(cols), 1), dtype=np.int64)
    for s, c in enumerate(cols):
        st.sup_cols[s, :len(c)] = c
        st.sup_w[s] = len(c)
    st.O = np.ascontiguousarray(susp.order, dtype=float)
    parent, local_R, local_t = susp.frame_locals()
    st.parent = np.ascontiguousarray(parent, dtype=np.int64)
    st.local_R, st.local_t = np.ascontiguousarray(local_R), np.ascontiguousarray(local_t)
    cache[key] = (st, list(bushings), [b for b, _ in balls], [c for c, _ in lines])  # the members kept alive with their ids
    return st


class FusedCore:
    """The fused elements of one problem: :meth:`evaluate` gives the start of its assembly."""

    __slots__ = ("st", "fsp", "iw", "fw", "m")

    def __init__(self, st: _Static, fsp, iw, fw, m: int):
        self.st, self.fsp, self.iw, self.fw, self.m = st, fsp, iw, fw, m

    def evaluate(self, kin, lam, hessian: bool):
        """``(V, g, H, phi, J)`` of the fused elements at the snapshot ``kin``, SI (J, N or
        N*m per tangent coordinate, m for the constraint rows), global axes (the other rows
        of ``phi`` and ``J`` zero, ``H`` None without ``hessian``), or None when the kernels
        are switched off or a bushing is turned near a half turn (then the caller assembles
        on the reference path)."""
        K = batched.kernels()
        if K is None:
            return None
        st = self.st
        nv = kin.nv
        R, t = kin.placements()
        g = np.zeros(nv)
        H = np.zeros((nv, nv)) if hessian else np.zeros((0, 0))
        phi = np.zeros(self.m)
        J = np.zeros((self.m, nv))
        lam = np.zeros(self.m) if lam is None else np.ascontiguousarray(lam, dtype=float)
        V, ok = K.fused_assembly(np.ascontiguousarray(R), np.ascontiguousarray(t), kin._J, st.O, st.parent,
                                 st.local_R, st.local_t, st.sup_cols, st.sup_w, st.ib, st.fb, st.ic, st.ipl, lam, st.isp,
                                 self.fsp, self.iw, self.fw, g, H, phi, J, hessian)
        if not ok:
            return None
        return V, g, (H if hessian else None), phi, J
