"""Exceptions of kcsusp.

Every exception names the element, hardpoint or input at fault, and lists the valid
choices where there is a finite set of them, so that a user can fix the file without
reading a traceback.
"""

from __future__ import annotations


class KcsuspError(Exception):
    """Base class of every error kcsusp raises on purpose."""


class ModelFileError(KcsuspError):
    """A model file (hardpoint table or URDF) is malformed or inconsistent."""

    def __init__(self, message: str, *, source: str | None = None):
        self.source = source
        super().__init__(f"{source}: {message}" if source else message)


class MissingHardpoint(ModelFileError):
    """A hardpoint the template needs is not in the file."""

    def __init__(self, name: str, available, *, template: str, source: str | None = None):
        self.name = name
        self.available = sorted(available)
        super().__init__(
            f"hardpoint '{name}' is missing: template '{template}' needs it "
            f"(the file gives: {', '.join(self.available) or 'none'})",
            source=source,
        )


class UnknownHardpoint(ModelFileError):
    """The file gives a hardpoint the template does not know."""

    def __init__(self, name: str, known, *, template: str, source: str | None = None):
        self.name = name
        self.known = sorted(known)
        super().__init__(
            f"unknown hardpoint '{name}' for template '{template}' "
            f"(known: {', '.join(self.known)}; an extra point on a body is listed in [hardpoint_bodies])",
            source=source,
        )


class UnknownTemplate(ModelFileError):
    def __init__(self, name: str, known, *, source: str | None = None):
        self.name = name
        self.known = sorted(known)
        super().__init__(
            f"unknown template '{name}' (known: {', '.join(self.known)})", source=source
        )


class UnitsError(ModelFileError):
    """Units missing or not understood."""


class GeometryError(ModelFileError):
    """Hardpoints that do not make a mechanism: coincident points, a link that cannot close."""


class SolveError(KcsuspError):
    """A static solve that did not give an equilibrium."""


class NoEquilibrium(SolveError):
    """No equilibrium was found for the requested inputs.

    ``result`` is the last equilibrium reached (or the last iterate when none was),
    with its residuals, so the caller can see how far the solve got.
    """

    def __init__(self, message: str, result=None):
        self.result = result
        super().__init__(message)


class LockUp(SolveError):
    """The mechanism locked up: the constraint Jacobian lost rank (a dead point)."""

    def __init__(self, where: str, margin: float, result=None):
        self.where = where
        self.margin = margin
        self.result = result
        super().__init__(f"mechanism lock-up near {where} (constraint rank margin {margin:.3g})")


class InputError(KcsuspError):
    """A solve or test input that is out of range or malformed (names the input)."""
