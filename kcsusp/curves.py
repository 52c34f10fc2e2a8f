"""C1 force curves from tables: monotone cubic Hermite interpolation and its exact integral.

A force element given by a table (bump stop force against compression, bushing force
against deflection, spring force against deflection) needs a force ``F(x)``, its rate
``F'(x)`` and its energy ``E(x) = integral_0^x F``. :class:`HermiteCurve` interpolates the
table with a cubic Hermite spline whose knot slopes are the Fritsch-Carlson (PCHIP) slopes:
the curve passes through every point, is C1 (so the tangent stiffness ``F'`` is continuous
and Newton keeps its quadratic rate), and is monotone wherever the table is. Outside the
table it continues as the straight line of its end slope (still C1). Units are the
caller's (SI inside kcsusp: m or rad against N or N*m).
"""

from __future__ import annotations

import bisect
import math

import numpy as np


DEFAULT_BLEND = 1e-3  # [m] width over which a stop's force rises from zero to its table


def pchip_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Fritsch-Carlson knot slopes of a monotone cubic Hermite interpolant (the slopes
    SciPy's ``PchipInterpolator`` uses): zero at a local extremum of the data, the weighted
    harmonic mean of the neighbouring secants elsewhere, a shape-preserving three-point
    formula at the two ends. A two-point table gives the straight line."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    h = np.diff(x)
    delta = np.diff(y) / h
    n = len(x)
    d = np.zeros(n)
    if n == 2:
        d[:] = delta[0]
        return d
    for k in range(1, n - 1):
        a, b = delta[k - 1], delta[k]
        if a * b > 0.0:
            w1, w2 = 2.0 * h[k] + h[k - 1], h[k] + 2.0 * h[k - 1]
            d[k] = (w1 + w2) / (w1 / a + w2 / b)
    d[0] = _end_slope(h[0], h[1], delta[0], delta[1])
    d[-1] = _end_slope(h[-1], h[-2], delta[-1], delta[-2])
    return d


def _end_slope(h0, h1, m0, m1):
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if np.sign(d) != np.sign(m0):
        return 0.0
    if np.sign(m0) != np.sign(m1) and abs(d) > abs(3.0 * m0):
        return 3.0 * m0
    return d


class HermiteCurve:
    """A C1 cubic Hermite curve through knots ``x`` (increasing) with values ``y`` and knot
    slopes ``d``, straight lines of the end slopes beyond the first and last knots.

    ``value(x)`` returns ``(F, F', E)`` with ``E = integral_{x_ref}^{x} F`` (``x_ref``
    defaults to the first knot).
    """

    def __init__(self, x, y, d, *, x_ref: float | None = None):
        self.x = np.asarray(x, float)
        self.y = np.asarray(y, float)
        self.d = np.asarray(d, float)
        n = len(self.x)
        if n < 2 or self.y.shape != (n,) or self.d.shape != (n,) or not np.all(np.diff(self.x) > 0):
            raise ValueError("a curve needs two or more knots with increasing abscissae")
        self._xs = self.x.tolist()
        # integral of F from x[0] to each knot
        cum = [0.0]
        for k in range(n - 1):
            cum.append(cum[-1] + self._segment_integral(k, 1.0))
        self._cum = cum
        self._ref = float(self.x[0] if x_ref is None else x_ref)
        self._e0 = 0.0
        self._e0 = self.value(self._ref)[2]

    @classmethod
    def pchip(cls, x, y, **kw) -> "HermiteCurve":
        """The monotone cubic (PCHIP) interpolant of the table ``(x, y)``."""
        return cls(x, y, pchip_slopes(x, y), **kw)

    def _segment_integral(self, k: int, t: float) -> float:
        h = self._xs[k + 1] - self._xs[k]
        y0, y1, d0, d1 = self.y[k], self.y[k + 1], self.d[k], self.d[k + 1]
        t2, t3, t4 = t * t, t * t * t, t * t * t * t
        return h * (y0 * (t - t3 + 0.5 * t4) + h * d0 * (0.5 * t2 - 2.0 * t3 / 3.0 + 0.25 * t4)
                    + y1 * (t3 - 0.5 * t4) + h * d1 * (-t3 / 3.0 + 0.25 * t4))

    def value(self, x: float):
        """``(F, dF/dx, E)`` at ``x``."""
        xs = self._xs
        if x <= xs[0]:
            s = x - xs[0]
            y0, d0 = float(self.y[0]), float(self.d[0])
            return y0 + d0 * s, d0, y0 * s + 0.5 * d0 * s * s - self._e0
        if x >= xs[-1]:
            s = x - xs[-1]
            yn, dn = float(self.y[-1]), float(self.d[-1])
            return yn + dn * s, dn, self._cum[-1] + yn * s + 0.5 * dn * s * s - self._e0
        k = bisect.bisect_right(xs, x) - 1
        h = xs[k + 1] - xs[k]
        t = (x - xs[k]) / h
        y0, y1, d0, d1 = float(self.y[k]), float(self.y[k + 1]), float(self.d[k]), float(self.d[k + 1])
        t2, t3 = t * t, t * t * t
        F = (y0 * (2 * t3 - 3 * t2 + 1) + h * d0 * (t3 - 2 * t2 + t) + y1 * (-2 * t3 + 3 * t2)
             + h * d1 * (t3 - t2))
        dF = (y0 * (6 * t2 - 6 * t) + h * d0 * (3 * t2 - 4 * t + 1) + y1 * (-6 * t2 + 6 * t)
              + h * d1 * (3 * t2 - 2 * t)) / h
        return F, dF, self._cum[k] + self._segment_integral(k, t) - self._e0

    def scaled(self, factor: float) -> "HermiteCurve":
        """The same curve with every ordinate multiplied by ``factor``."""
        return HermiteCurve(self.x, factor * self.y, factor * self.d, x_ref=self._ref)

    def flipped(self) -> "HermiteCurve":
        """The point mirror ``G(x) = -F(-x)`` (a bushing direction seen from the mirrored side)."""
        return HermiteCurve(-self.x[::-1], -self.y[::-1], self.d[::-1], x_ref=-self._ref)

    def to_table(self) -> list:
        """Knots as ``[[x, y, slope], ...]``."""
        return [[float(a), float(b), float(c)] for a, b, c in zip(self.x, self.y, self.d)]


def check_table(points, *, what: str, monotone: bool = True):
    """``(x, y)`` arrays of a table ``[[x, y], ...]`` (at least two rows, increasing ``x``,
    finite, ``y`` non-decreasing when ``monotone``); ``ValueError`` naming ``what`` otherwise."""
    if not isinstance(points, (list, tuple)) or len(points) < 2:
        raise ValueError(f"{what} must be a table of two or more [x, y] rows, got {points!r}")
    rows = []
    for i, row in enumerate(points):
        if (not isinstance(row, (list, tuple)) or len(row) != 2
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in row)
                or not all(math.isfinite(float(v)) for v in row)):
            raise ValueError(f"{what}: row {i + 1} must be two finite numbers, got {row!r}")
        rows.append((float(row[0]), float(row[1])))
    x = np.array([r[0] for r in rows])
    y = np.array([r[1] for r in rows])
    if not np.all(np.diff(x) > 0):
        raise ValueError(f"{what}: the first column must increase strictly, got {x.tolist()}")
    if monotone and not np.all(np.diff(y) >= 0):
        raise ValueError(f"{what}: the force must not decrease along the table (a falling force "
                         f"has a negative rate and no stable equilibrium), got {y.tolist()}")
    return x, y


def stop_curve(x, y, *, blend: float = DEFAULT_BLEND, what: str = "stop") -> HermiteCurve:
    """The C1 force curve of a stop from its table: compression beyond contact ``x`` [m]
    (starting at 0) against force ``y`` [N] (starting at 0).

    Over ``0 <= u <= blend`` the force is the cubic that leaves zero with zero slope and
    meets the table's monotone cubic (PCHIP) interpolant with its value and slope at
    ``blend``; beyond ``blend`` it is that interpolant exactly, beyond the table a
    straight line of the last slope. ``blend`` must lie inside the first table interval."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if x[0] != 0.0 or y[0] != 0.0:
        raise ValueError(f"{what}: the table must start at [0, 0] (contact, no force), "
                         f"it starts at [{x[0] * 1e3:.4g} mm, {y[0]:.4g} N]")
    if not 0.0 < blend < x[1]:
        raise ValueError(f"{what}: the blend width {blend * 1e3:.4g} mm must be positive and smaller "
                         f"than the first table interval ({x[1] * 1e3:.4g} mm)")
    table = HermiteCurve.pchip(x, y)
    fw, dw, _ = table.value(blend)
    if dw > 3.0 * fw / blend + 1e-12 * abs(dw):
        raise ValueError(f"{what}: the table is too steep at its start for a {blend * 1e3:.4g} mm blend "
                         "(the blended force would not be monotone): give a smaller blend width")
    return HermiteCurve(np.r_[0.0, blend, x[1:]], np.r_[0.0, fw, y[1:]], np.r_[0.0, dw, table.d[1:]],
                        x_ref=0.0)
