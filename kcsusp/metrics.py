"""Pure geometry of the K&C metrics of CONVENTIONS.md: steer axis, offsets, roll centre, anti-pitch.

Global frame: ISO 8855 vehicle axes, x forward, y left, z up. ``side`` is +1 for the left
wheel and -1 for the right one. Every function takes plain numpy vectors in the global
frame and works in SI (m, rad, m/rad); only :func:`steer_geometry` converts to the
engineering units of a report (deg, mm), and says so in its keys.

The ground is the horizontal plane through the current contact point CP (a rig's pad moves
with the wheel): offsets at the ground and heights above ground are measured from it.

Nothing here knows about the solver: callers pass the wheel centre, the spin axis, the steer
axis (from two ball joints or from the knuckle's twist) and velocities they computed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .conventions import contact_point, heading, outboard_normal

#: below this |k_z| a steer axis counts as horizontal: it never meets a horizontal plane
_HORIZONTAL_KZ = 1e-9

AXLES = ("front", "rear")
MANOEUVRES = ("braking", "acceleration")
DRIVE_REACTIONS = ("chassis", "hub")


def _vector(x, name: str) -> np.ndarray:
    v = np.asarray(x, dtype=float)
    if v.shape != (3,):
        raise ValueError(f"{name} must be a 3-vector, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite, got {v}")
    return v


def _choice(value: str, name: str, choices) -> str:
    if value not in choices:
        raise ValueError(f"unknown {name} {value!r} (known: {', '.join(choices)})")
    return value


# --------------------------------------------------------------------------- steer axis


@dataclass(frozen=True, eq=False)
class SteerAxis:
    """Steer axis of a wheel: a line in the global frame, directed upward.

    CONVENTIONS: "steer axis ``k``: unit, pointing up. Two-ball-joint topologies (double
    wishbone, MacPherson): through the joints. Multi-link, integral, four-link: the
    instantaneous screw axis of the knuckle relative to the chassis for a rack input with
    the suspension's travel locked ...; report the axis's pitch too".

    point: a point on the axis [m]. direction: unit vector ``k`` along the axis, ``k_z >= 0``
    (normalised and flipped upward on construction). pitch: translation of the knuckle along
    ``k`` per radian of rotation about ``k`` [m/rad], positive right-handed (a right-hand
    screw); ``None`` when the axis was not derived from a twist (two ball joints).
    """

    point: np.ndarray
    direction: np.ndarray
    pitch: float | None = None

    def __post_init__(self):
        point = _vector(self.point, "steer axis point").copy()
        direction = _vector(self.direction, "steer axis direction")
        norm = np.linalg.norm(direction)
        if norm == 0.0:
            raise ValueError("steer axis direction is the zero vector")
        direction = direction / norm
        if direction[2] < 0.0:
            direction = -direction  # the contract's k points up; a line has no other sense
        point.flags.writeable = False
        direction.flags.writeable = False
        object.__setattr__(self, "point", point)
        object.__setattr__(self, "direction", direction)
        if self.pitch is not None:
            object.__setattr__(self, "pitch", float(self.pitch))

    @classmethod
    def from_two_points(cls, lower, upper) -> SteerAxis:
        """The line through two points [m] (ball joints, strut top), directed upward.

        ``point`` is ``lower``; ``pitch`` is ``None`` (a line, not a twist).
        """
        lower = _vector(lower, "lower point")
        upper = _vector(upper, "upper point")
        d = upper - lower
        if np.linalg.norm(d) < 1e-12:
            raise ValueError(f"steer axis points coincide: {lower} and {upper}")
        return cls(point=lower, direction=d)

    @classmethod
    def from_screw(cls, omega, v_at_origin, *, atol: float = 1e-12) -> SteerAxis:
        """Instantaneous screw axis of a twist (any consistent rate units).

        omega: angular velocity of the knuckle [rad per unit input]. v_at_origin: velocity
        of the knuckle point at the global origin [m per unit input]. The axis direction is
        ``omega / |omega|`` flipped to point up; ``point = omega x v / |omega|^2`` is the
        axis point closest to the origin; ``pitch = omega . v / |omega|^2`` [m/rad] (the same
        for either sense of the axis).

        Raises ValueError when ``|omega| <= atol``: a pure translation has no axis.
        """
        omega = _vector(omega, "omega")
        v = _vector(v_at_origin, "v_at_origin")
        w2 = float(omega @ omega)
        if not math.sqrt(w2) > atol:
            raise ValueError(
                f"twist has no screw axis: |omega| = {math.sqrt(w2):.3e} <= {atol:.1e} "
                f"(a pure translation, |v| = {np.linalg.norm(v):.3e}); the steer input does not "
                "rotate the knuckle"
            )
        return cls(point=np.cross(omega, v) / w2, direction=omega, pitch=float(omega @ v) / w2)


def caster(k) -> float:
    """Caster [rad] ``atan2(-k_x, k_z)``: positive when the steer axis top leans rearward.

    CONVENTIONS "caster"; the same word in Lotus and Adams/Car. ``k``: steer axis direction.
    """
    k = _vector(k, "k")
    return math.atan2(-k[0], k[2])


def kpi(k, side: int) -> float:
    """Kingpin inclination [rad] ``atan2(-s k_y, k_z)``: positive when the axis top leans inboard.

    CONVENTIONS "kingpin inclination (KPI)" (Lotus/Adams "kingpin inclination", also
    "steering axis inclination"). ``side``: +1 left, -1 right.
    """
    k = _vector(k, "k")
    return math.atan2(-side * k[1], k[2])


def _axis_at_height(axis: SteerAxis, z: float, what: str) -> np.ndarray:
    k = axis.direction
    if k[2] < _HORIZONTAL_KZ:
        raise ValueError(f"steer axis is horizontal (k = {k}): it does not meet the {what}")
    return axis.point + (z - axis.point[2]) / k[2] * k


def axis_ground_point(axis: SteerAxis, cp) -> np.ndarray:
    """``P_g`` [m]: where the steer axis meets the ground, the horizontal plane through CP.

    Raises ValueError for a horizontal axis.
    """
    cp = _vector(cp, "cp")
    return _axis_at_height(axis, cp[2], "horizontal plane through the contact point")


def axis_wheel_centre_point(axis: SteerAxis, wc) -> np.ndarray:
    """``P_w`` [m]: where the steer axis meets the horizontal plane through WC.

    Raises ValueError for a horizontal axis.
    """
    wc = _vector(wc, "wc")
    return _axis_at_height(axis, wc[2], "horizontal plane through the wheel centre")


def scrub_radius(axis: SteerAxis, cp, a) -> float:
    """Scrub radius [m] ``(CP - P_g) . n_out``: positive when ``P_g`` is inboard of CP.

    CONVENTIONS "scrub radius (kingpin offset at ground)"; Lotus "kingpin offset at ground".
    Measured along the outboard ground normal ``n_out`` of the wheel (not along global y:
    tools that use y agree at zero toe only). ``a``: spin axis, outboard.
    """
    cp = _vector(cp, "cp")
    return float((cp - axis_ground_point(axis, cp)) @ outboard_normal(_vector(a, "a")))


def mechanical_trail(axis: SteerAxis, cp, a, side: int) -> float:
    """Mechanical (caster) trail [m] ``(P_g - CP) . f``: positive when ``P_g`` is ahead of CP.

    CONVENTIONS "mechanical (caster) trail"; Lotus "castor offset at ground" (NOT Lotus's
    "mechanical trail", which is our :func:`normal_trail`). Measured along the wheel
    heading ``f``, in the ground plane.
    """
    cp = _vector(cp, "cp")
    return float((axis_ground_point(axis, cp) - cp) @ heading(_vector(a, "a"), side))


def kingpin_offset_wc(axis: SteerAxis, wc, a) -> float:
    """Kingpin offset at wheel centre [m] ``(WC - P_w) . n_out``: positive when the axis is inboard of WC.

    CONVENTIONS "kingpin offset at wheel centre"; Lotus "kingpin offset at wheel centre".
    ``P_w`` lies in the horizontal plane through WC.
    """
    wc = _vector(wc, "wc")
    return float((wc - axis_wheel_centre_point(axis, wc)) @ outboard_normal(_vector(a, "a")))


def normal_trail(axis: SteerAxis, cp) -> float:
    """Normal trail [m]: side-view (global x-z projection) perpendicular distance from CP to the steer axis.

    CONVENTIONS "normal trail"; Lotus "mechanical trail" (Lotus's "castor offset at ground"
    is our :func:`mechanical_trail`). Signed like mechanical trail: positive when the axis
    meets the ground ahead of CP (in global x). Equals ``(P_g - CP)_x cos(caster)``, hence
    ``mechanical trail * cos(caster)`` at zero toe.
    """
    cp = _vector(cp, "cp")
    k = axis.direction
    side_view = math.hypot(k[0], k[2])
    if k[2] < _HORIZONTAL_KZ:
        raise ValueError(f"steer axis is horizontal in side view (k = {k}): no normal trail")
    # 2-D cross product (P - CP) x k' in the x-z plane, with k' the unit side-view direction;
    # its sign is that of (P_g - CP)_x because k'_z > 0
    d = axis.point - cp
    return float((d[0] * k[2] - d[2] * k[0]) / side_view)


def steer_geometry(axis: SteerAxis, wc, a, side: int, radius: float) -> dict[str, float]:
    """Every steer-axis metric of CONVENTIONS.md in report units, keyed with their units.

    wc: wheel centre [m]; a: spin axis (outboard); side: +1 left, -1 right; radius: wheel
    radius R [m] (CP from :func:`kcsusp.conventions.contact_point`). Keys: ``caster_deg``,
    ``kpi_deg``, ``scrub_radius_mm``, ``mechanical_trail_mm``, ``normal_trail_mm``,
    ``kingpin_offset_wc_mm`` (signs as in each metric's function) and
    ``steer_axis_pitch_mm_per_rad`` (NaN when the axis came from two points).
    """
    wc = _vector(wc, "wc")
    a = _vector(a, "a")
    cp = contact_point(wc, a, radius)
    k = axis.direction
    return {
        "caster_deg": math.degrees(caster(k)),
        "kpi_deg": math.degrees(kpi(k, side)),
        "scrub_radius_mm": 1e3 * scrub_radius(axis, cp, a),
        "mechanical_trail_mm": 1e3 * mechanical_trail(axis, cp, a, side),
        "normal_trail_mm": 1e3 * normal_trail(axis, cp),
        "kingpin_offset_wc_mm": 1e3 * kingpin_offset_wc(axis, wc, a),
        "steer_axis_pitch_mm_per_rad": math.nan if axis.pitch is None else 1e3 * axis.pitch,
    }


# --------------------------------------------------------------------------- roll centre


def roll_centre_z(cp, v_cp) -> float:
    """Kinematic roll centre, global z [m]: ``RC_z = CP_z + v_y CP_y / v_z``.

    CONVENTIONS "Kinematic roll centre height (single corner, symmetric axle)": ``v_cp`` is
    the CP velocity for unit wheel travel (any scale: only its direction matters); the
    line through CP normal to ``v`` in the front view, evaluated at the centreline y = 0.
    Raises ValueError when ``v_z`` is ~0 (CP does not move vertically with travel).
    """
    cp = _vector(cp, "cp")
    return float(cp[2] + roll_centre_height_above_ground(cp, v_cp))


def roll_centre_height_above_ground(cp, v_cp) -> float:
    """Kinematic roll centre height above ground [m]: ``v_y CP_y / v_z`` (= ``RC_z - CP_z``).

    CONVENTIONS: heights above ground are measured from the horizontal plane through the
    current contact point. Positive when the roll centre is above that plane.
    """
    cp = _vector(cp, "cp")
    v = _vector(v_cp, "v_cp")
    if abs(v[2]) <= 1e-12 * max(1.0, np.linalg.norm(v)):
        raise ValueError(f"contact point velocity has no vertical component (v = {v}): no roll centre")
    return float(v[1] * cp[1] / v[2])


# --------------------------------------------------------------------------- anti-pitch


def anti_pitch_percent(dz_f: float, dz_w: float) -> float:
    """Anti-dive / anti-lift / anti-squat [%] ``-100 dz_f / dz_w``; 100 % means no pitch deflection.

    CONVENTIONS "Anti-dive / anti-lift / anti-squat", ISO axes. ``dz_w`` [m]: WC vertical
    displacement under the per-wheel weight transfer (:func:`per_wheel_weight_transfer`,
    a vertical force at CP); ``dz_f`` [m]: WC vertical displacement under the per-wheel
    longitudinal force (:func:`per_wheel_longitudinal_force`, at the point it names), both
    per unit total longitudinal force of the manoeuvre and from the same model. Positive
    when the longitudinal force moves WC against the weight-transfer deflection. (Adams
    writes the same formula with x rearward: port signs, not symbols.)
    """
    if dz_w == 0.0 or not math.isfinite(dz_w):
        raise ValueError(f"weight-transfer deflection dz_w = {dz_w}: anti-pitch is undefined")
    return -100.0 * dz_f / dz_w


def per_wheel_weight_transfer(h: float, L: float, axle: str, manoeuvre: str) -> float:
    """Per-wheel vertical load change per unit total longitudinal force [-] (N per N).

    CONVENTIONS: ``+h / (2 L)`` on the front wheels and ``-h / (2 L)`` on the rear under
    braking; the opposite under acceleration. Positive pushes the wheel up (bump), ``Fz``
    at the contact point. h: CG height [m]; L: wheelbase [m]; axle ``"front"``/``"rear"``;
    manoeuvre ``"braking"``/``"acceleration"``.
    """
    _choice(axle, "axle", AXLES)
    _choice(manoeuvre, "manoeuvre", MANOEUVRES)
    if not (h > 0.0 and L > 0.0):
        raise ValueError(f"CG height h = {h} m and wheelbase L = {L} m must be positive")
    transfer = h / (2.0 * L)
    sign = 1.0 if (axle == "front") == (manoeuvre == "braking") else -1.0
    return sign * transfer


def per_wheel_longitudinal_force(fraction: float, manoeuvre: str, *,
                                 drive: str = "chassis") -> tuple[float, str]:
    """Per-wheel longitudinal force per unit total force [-] and where it acts.

    CONVENTIONS: braking ``Fx = -beta / 2`` at the contact point (``beta`` the axle's brake
    fraction, outboard brakes); traction on an independent suspension with the drive torque
    reacted by the chassis (``drive="chassis"``) ``Fx = +delta / 2`` at the wheel centre
    (``delta`` the axle's drive fraction); with hub-mounted drive (``drive="hub"``) the same
    force at the contact point. ``Fx`` positive forward (ISO). Returns ``(Fx, point)`` with
    point ``"contact_point"`` or ``"wheel_centre"``. ``drive`` is ignored under braking.
    """
    _choice(manoeuvre, "manoeuvre", MANOEUVRES)
    _choice(drive, "drive", DRIVE_REACTIONS)
    if not 0.0 <= fraction <= 1.0:
        raise ValueError(f"brake/drive fraction of the axle must be in [0, 1], got {fraction}")
    if manoeuvre == "braking":
        return -0.5 * fraction, "contact_point"
    return 0.5 * fraction, "wheel_centre" if drive == "chassis" else "contact_point"


__all__ = [
    "SteerAxis", "caster", "kpi", "axis_ground_point", "axis_wheel_centre_point", "scrub_radius",
    "mechanical_trail", "kingpin_offset_wc", "normal_trail", "steer_geometry", "roll_centre_z",
    "roll_centre_height_above_ground", "anti_pitch_percent", "per_wheel_weight_transfer",
    "per_wheel_longitudinal_force", "AXLES", "MANOEUVRES", "DRIVE_REACTIONS",
]
