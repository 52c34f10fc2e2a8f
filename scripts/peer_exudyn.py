"""A double-wishbone hardpoint file as an exudyn model, solved by exudyn's native static solver.

Independent of kcsusp: the model file is read with ``tomllib`` and built from exudyn's own
items, so that its answers are a check on kcsusp's, not a copy of them. It reads the
``double_wishbone`` template's hardpoints, the pivot bushings, the linear coil spring and the
wheel radius of a kcsusp model file (units as the file declares: mm, N, deg, N*mm/rad only).

The model (SI inside; global frame ISO 8855: x forward, y left, z up; left corner):

- three rigid bodies (Euler-parameter nodes): knuckle (node at the wheel centre), upper and
  lower A-arm (nodes at the centroid of their three hardpoints); no gravity, so masses and
  inertias do not enter the statics;
- spherical joints at ``uca_outer`` and ``lca_outer``; the tie rod as a distance constraint
  from ``tierod_inner`` (the rack held fixed) to ``tierod_outer`` on the knuckle (a link with a
  ball at each end, its spin left out, which is what the tie rod does to the knuckle);
- compliant mode: each arm on two 6-DoF ``RigidBodySpringDamper`` connectors at its chassis
  pivots, in the bushing frame of the file (``orientation_zyx``: yaw about z, pitch about the
  new y, roll about the new x), with the file's translational and rotational rates on the
  diagonal; by default exudyn's Tait-Bryan formulation (``intrinsic=False``): translation
  ``R_I^T (p_J - p_I)`` as in kcsusp, rotations as Rxyz angles (kcsusp: the rotation vector;
  the two agree to second order in the small rotations and exactly for a rotation about one
  axis, which the pivot rotation is); kinematic mode: a revolute joint about the
  ``front -> rear`` pivot axis instead;
- the coil spring as a ``SpringDamper`` from ``spring_upper`` (chassis) to ``spring_lower``
  (lower arm), free length and rate from the file;
- the wheel load [N, N*m] at the knuckle-fixed point that was the contact point at design
  (kcsusp's ``load_point="fixed"``), in global axes;
- optionally a rig: a coordinate constraint holding the knuckle node's z (the wheel centre
  height) at ``wheel_travel`` [m] above design (its multiplier is the rig force).
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np

UNITS = {"length": "mm", "force": "N", "angle": "deg", "rotational_stiffness": "N*mm/rad"}
MM = 1e-3              # m per mm
N_PER_MM = 1e3         # N/m per N/mm
NMM_PER_RAD = 1e-3     # N*m/rad per N*mm/rad


def _rotation_zyx(yaw_deg: float, pitch_deg: float, roll_deg: float) -> np.ndarray:
    """Rz(yaw) Ry(pitch) Rx(roll): the columns are the frame's axes in global axes."""
    y, p, r = (math.radians(a) for a in (yaw_deg, pitch_deg, roll_deg))
    cz, sz, cy, sy, cx, sx = math.cos(y), math.sin(y), math.cos(p), math.sin(p), math.cos(r), math.sin(r)
    Rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    Ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    return Rz @ Ry @ Rx


def read_double_wishbone(path) -> dict:
    """The numbers of a kcsusp ``double_wishbone`` model file, in SI: hardpoints [m], bushings
    (rates [N/m], [N*m/rad], frame rotation), spring (rate [N/m], free length [m]), wheel
    radius [m], toe and camber [rad]. Refuses what this peer model does not cover."""
    raw = tomllib.loads(Path(path).read_text())
    model = raw.get("model", {})
    if model.get("template") != "double_wishbone":
        raise ValueError(f"{path}: the exudyn peer covers template 'double_wishbone' only")
    units = model.get("units", {})
    if any(units.get(k) != v for k, v in UNITS.items()):
        raise ValueError(f"{path}: the exudyn peer reads units {UNITS} only, got {units}")
    if model.get("side", "left") != "left":
        raise ValueError(f"{path}: the exudyn peer builds the left corner only")
    hp = {k: np.asarray(v, float) * MM for k, v in raw["hardpoints"].items()}
    spring = raw["spring"]
    if (spring.get("body") != "lca" or "free_length" not in spring or "rate" not in spring
            or set(spring) - {"body", "rate", "free_length"}):
        raise ValueError(f"{path}: the exudyn peer needs a linear spring on the lca given by rate and "
                         "free_length only")
    if "stiffness" in raw.get("rack", {}):
        raise ValueError(f"{path}: the exudyn peer holds the rack rigidly: no [rack].stiffness")
    bushings = {}
    for name, b in raw.get("bushings", {}).items():
        if any(k.startswith("table") or k in ("z_axis", "x_axis", "radial_axis") for k in b):
            raise ValueError(f"{path}: bushing '{name}': the exudyn peer takes linear rates and orientation_zyx only")
        bushings[name] = {"k_trans": np.asarray(b["k_trans"], float) * N_PER_MM,
                          "k_rot": np.asarray(b["k_rot"], float) * NMM_PER_RAD,
                          "rotation": _rotation_zyx(*b.get("orientation_zyx", (0.0, 0.0, 0.0)))}
    pivots = {"uca_front", "uca_rear", "lca_front", "lca_rear"}
    if set(bushings) - pivots or (bushings and set(bushings) != pivots):
        raise ValueError(f"{path}: the exudyn peer needs bushings at all four arm pivots or none")
    for key in ("stops", "damper", "anti_roll_bar"):
        if key in raw:
            raise ValueError(f"{path}: the exudyn peer has no [{key}]")
    wheel = raw["wheel"]
    return {"hardpoints": hp, "bushings": bushings,
            "spring_rate": float(spring["rate"]) * N_PER_MM, "free_length": float(spring["free_length"]) * MM,
            "radius": float(wheel["radius"]) * MM, "toe": math.radians(wheel.get("toe", 0.0)),
            "camber": math.radians(wheel.get("camber", 0.0))}


def spin_axis_at_design(toe: float, camber: float) -> np.ndarray:
    """Left-wheel spin axis (outboard) of a static toe [rad, + toe-in] and camber [rad, + top out]:
    toe = atan2(a_x, a_y), camber = -asin(a_z)."""
    return np.array([math.sin(toe) * math.cos(camber), math.cos(toe) * math.cos(camber), -math.sin(camber)])


def contact_point(wc, a, radius):
    """Lowest point of the wheel circle: ``WC - R * normalize(z - (z.a) a)`` [m]."""
    z = np.array([0.0, 0.0, 1.0])
    d = z - a[2] * a
    return wc - radius * d / np.linalg.norm(d)


def _skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _log3(R) -> np.ndarray:
    """Rotation vector of a rotation matrix (angles below pi)."""
    c = float(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0))
    angle = math.acos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-8:
        return 0.5 * w
    return angle / (2.0 * math.sin(angle)) * w


def _jr_inverse(theta) -> np.ndarray:
    """Inverse right Jacobian of SO(3) at the rotation vector ``theta``."""
    angle = float(np.linalg.norm(theta))
    S = _skew(theta)
    if angle < 1e-6:
        return np.eye(3) + 0.5 * S + S @ S / 12.0
    return np.eye(3) + 0.5 * S + (1.0 / angle**2 - (1.0 + math.cos(angle)) / (2.0 * angle * math.sin(angle))) * S @ S


def rotation_vector_bushing(k_trans, k_rot):
    """A ``springForceTorqueUserFunction`` giving kcsusp's bushing law (CONVENTIONS.md):
    force ``Kt d`` and, with ``theta = log3(R_I^T R_J)``, the energy-consistent moment
    ``R_rel Jr^-T(theta) Kr theta`` in the frame I of marker 0 (the connector applies it with
    the opposite sign to marker 1, as its own law). Slow (a Python call per evaluation): a
    check of the bushing law, not for timing."""
    from exudyn.rigidBodyUtilities import RotXYZ2RotationMatrix

    kt, kr = np.asarray(k_trans, float), np.asarray(k_rot, float)

    def law(mbs, t, itemNumber, displacement, rotation, velocity, angularVelocity, stiffness, damping,
            rotJ0, rotJ1, offset):
        R_rel = RotXYZ2RotationMatrix(rotation)   # exudyn's Tait-Bryan angles of R_I^T R_J
        theta = _log3(R_rel)
        moment = R_rel @ _jr_inverse(theta).T @ (kr * theta)
        return list(kt * np.asarray(displacement)) + list(moment)

    return law


class ExudynCorner:
    """The double wishbone of a kcsusp model file as an exudyn system; static solves only.

    ``mode``: ``"compliant"`` (bushings) or ``"kinematic"`` (revolute pivots). ``rig``: add the
    wheel-centre height constraint (``set_wheel_travel``). ``intrinsic``: exudyn's intrinsic
    (SE(3) logarithm, mid-frame) bushing formulation instead of Tait-Bryan angles;
    ``rotation_vector``: kcsusp's bushing law as a Python user function of the connector
    (:func:`rotation_vector_bushing`) instead of exudyn's native law.
    ``tolerance``: the Newton solver's relative and absolute tolerance.
    """

    def __init__(self, path, *, mode: str = "compliant", rig: bool = False, intrinsic: bool = False,
                 rotation_vector: bool = False, tolerance: float = 1e-10):
        import exudyn as exu
        from exudyn.utilities import RigidBodyInertia

        if mode not in ("compliant", "kinematic"):
            raise ValueError(f"mode must be 'compliant' or 'kinematic', got {mode!r}")
        self.exu = exu
        self.data = d = read_double_wishbone(path)
        if mode == "compliant" and not d["bushings"]:
            raise ValueError(f"{path}: compliant mode needs the pivot bushings")
        hp = d["hardpoints"]
        self.mode = mode
        self.SC = exu.SystemContainer()
        self.mbs = mbs = self.SC.AddSystem()
        ground = mbs.CreateGround(referencePosition=[0.0, 0.0, 0.0])
        self.design_wc = hp["wheel_centre"].copy()
        self.a0 = spin_axis_at_design(d["toe"], d["camber"])

        def body(name, origin, mass, inertia):
            return mbs.CreateRigidBody(name=name, referencePosition=origin.tolist(),
                                       inertia=RigidBodyInertia(mass=mass, inertiaTensor=np.diag(inertia)),
                                       nodeType=exu.NodeType.RotationEulerParameters, returnDict=True)

        # masses and inertias do not enter a static solve without gravity: Chrono's masses,
        # round inertias
        kn = body("knuckle", hp["wheel_centre"], 34.2, [0.2, 0.2, 0.2])
        arms = {}
        for arm, mass, inertia in (("uca", 5.8, [0.05, 0.05, 0.05]), ("lca", 24.0, [0.5, 0.5, 0.5])):
            centroid = (hp[f"{arm}_front"] + hp[f"{arm}_rear"] + hp[f"{arm}_outer"]) / 3.0
            arms[arm] = (body(arm, centroid, mass, inertia), centroid)
        self.knuckle = kn["bodyNumber"]
        self.knuckle_node = kn["nodeNumber"]

        def local(point, origin):
            return (point - origin).tolist()

        for arm, (b, origin) in arms.items():
            obj = b["bodyNumber"]
            if mode == "compliant":
                for pivot in (f"{arm}_front", f"{arm}_rear"):
                    bu = d["bushings"][pivot]
                    K = np.diag(np.concatenate([bu["k_trans"], bu["k_rot"]]))
                    law = rotation_vector_bushing(bu["k_trans"], bu["k_rot"]) if rotation_vector else 0
                    mbs.CreateRigidBodySpringDamper(name=pivot, itemNumbers=[ground, obj],
                                                    localPosition0=hp[pivot].tolist(),
                                                    localPosition1=local(hp[pivot], origin), stiffness=K,
                                                    rotationMatrixJoint=bu["rotation"], useGlobalFrame=True,
                                                    useIntrinsicFormulation=intrinsic,
                                                    springForceTorqueUserFunction=law, show=False)
            else:
                axis = hp[f"{arm}_rear"] - hp[f"{arm}_front"]
                mbs.CreateRevoluteJoint(name=f"{arm}_pivot", itemNumbers=[ground, obj],
                                        position=hp[f"{arm}_front"].tolist(), axis=(axis / np.linalg.norm(axis)).tolist(),
                                        useGlobalFrame=True, show=False)
            mbs.CreateSphericalJoint(name=f"{arm}_outer", itemNumbers=[obj, self.knuckle],
                                     position=hp[f"{arm}_outer"].tolist(), useGlobalFrame=True, show=False)
        mbs.CreateDistanceConstraint(name="tierod", itemNumbers=[ground, self.knuckle],
                                     localPosition0=hp["tierod_inner"].tolist(),
                                     localPosition1=local(hp["tierod_outer"], hp["wheel_centre"]), show=False)
        lca, lca_origin = arms["lca"]
        mbs.CreateSpringDamper(name="spring", itemNumbers=[ground, lca["bodyNumber"]],
                               localPosition0=hp["spring_upper"].tolist(),
                               localPosition1=local(hp["spring_lower"], lca_origin),
                               referenceLength=d["free_length"], stiffness=d["spring_rate"], show=False)
        cp0 = contact_point(hp["wheel_centre"], self.a0, d["radius"])
        self.force = mbs.CreateForce(name="tyre_force", itemNumber=self.knuckle, loadVector=[0.0, 0.0, 0.0],
                                     localPosition=local(cp0, hp["wheel_centre"]), show=False)
        self.torque = mbs.CreateTorque(name="tyre_moment", itemNumber=self.knuckle, loadVector=[0.0, 0.0, 0.0],
                                       show=False)
        self.rig = None
        if rig:
            self.rig = mbs.CreateCoordinateConstraint(name="rig", itemNumbers=[None, self.knuckle_node],
                                                      coordinates=[None, 2], offset=0.0, show=False)
        mbs.Assemble()
        s = self.settings = exu.SimulationSettings()
        st = s.staticSolver
        st.verboseMode = 0
        st.newton.relativeTolerance = tolerance
        st.newton.absoluteTolerance = tolerance
        st.newton.maxIterations = 50
        st.numberOfLoadSteps = 1
        st.useLoadFactor = False           # total loads from the start: a warm start is one solve
        st.adaptiveStep = True
        s.solution.file.write = False      # no solution files: statics in memory only
        s.solution.sensors.active = False
        self.solver = exu.MainSolverStatic()
        self.iterations = 0

    # ------------------------------------------------------------------ inputs
    def set_load(self, force, moment=(0.0, 0.0, 0.0)):
        """Total wheel load: ``force`` [N] at the design contact point (knuckle-fixed) and
        ``moment`` [N*m], global axes."""
        self.mbs.SetLoadParameter(self.force, "loadVector", [float(x) for x in force])
        self.mbs.SetLoadParameter(self.torque, "loadVector", [float(x) for x in moment])

    def set_wheel_travel(self, dz: float):
        """Rig: hold the wheel centre ``dz`` [m] above its design height (needs ``rig=True``)."""
        if self.rig is None:
            raise ValueError("this model has no rig: build it with rig=True")
        self.mbs.SetObjectParameter(self.rig, "offset", float(dz))

    # ------------------------------------------------------------------ state
    def state(self):
        """The current coordinates (ODE2 displacements, algebraic multipliers)."""
        sd, cur = self.mbs.systemData, self.exu.ConfigurationType.Current
        return sd.GetODE2Coordinates(configuration=cur), sd.GetAECoordinates(configuration=cur)

    def set_start(self, state):
        """Start the next solve from ``state`` (a warm start)."""
        sd, ini = self.mbs.systemData, self.exu.ConfigurationType.Initial
        q, lam = state
        sd.SetODE2Coordinates(q, configuration=ini)
        sd.SetAECoordinates(lam, configuration=ini)

    def reset(self):
        """Start the next solve from the design configuration (a cold start)."""
        q, lam = self.state()
        self.set_start((np.zeros_like(q), np.zeros_like(lam)))

    # ------------------------------------------------------------------ solve
    def solve(self) -> bool:
        """Static equilibrium from the start set by ``set_start`` / ``reset`` (or the
        initial values); True when the Newton iteration converged. Newton iterations of
        this solve in ``iterations``."""
        ok = self.solver.SolveSystem(self.mbs, self.settings)
        self.iterations = int(self.solver.it.newtonStepsCount)
        return bool(ok)

    # ------------------------------------------------------------------ outputs
    def wheel_centre(self) -> np.ndarray:
        """Wheel centre [m, global]."""
        return np.asarray(self.mbs.GetNodeOutput(self.knuckle_node, self.exu.OutputVariableType.Position))

    def spin_axis(self) -> np.ndarray:
        R = np.asarray(self.mbs.GetNodeOutput(self.knuckle_node, self.exu.OutputVariableType.RotationMatrix))
        return R.reshape(3, 3) @ self.a0

    def toe(self) -> float:
        """Toe [rad], positive toe-in (left wheel: atan2(a_x, a_y))."""
        a = self.spin_axis()
        return math.atan2(a[0], a[1])

    def camber(self) -> float:
        """Camber [rad], positive top outboard (-asin(a_z))."""
        return -math.asin(float(np.clip(self.spin_axis()[2], -1.0, 1.0)))
