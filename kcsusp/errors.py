"""Exceptions of kcsusp.

Every exception names the element, hardpoint or input at fault, and lists the valid
choices where there is a finite set of them, so that a user can fix the file without
reading a traceback.
"""

from __future__ import annotations

import difflib


def did_you_mean(name: str, known) -> str:
    """' (did you mean 'x'?)' for the closest known name, or ''."""
    match = difflib.get_close_matches(str(name), list(known), n=1, cutoff=0.6)
    return f" (did you mean '{match[0]}'?)" if match else ""


class KcsuspError(Exception):
    """Base class of every error kcsusp raises on purpose."""


class ModelFileError(KcsuspError):
    """A model file (hardpoint table or URDF) is malformed or inconsistent."""

    def __init__(self, message: str, *, source: str | None = None):
        self.source = source
        super().__init__(f"{source}: {message}" if source else message)


class MissingHardpoint(ModelFileError):
    """A hardpoint the template needs is not in the file."""

    def __init__(self, name: str, available, *, template: str, source: str | None = None, unknown=()):
        self.name = name
        self.available = sorted(available)
        # a name the template does not know that is close to the missing one: a typo
        match = difflib.get_close_matches(name, list(unknown), n=1, cutoff=0.6)
        hint = f"; the file gives '{match[0]}': misspelt?" if match and match[0] != name else ""
        super().__init__(
            f"hardpoint '{name}' is missing: template '{template}' needs it{hint} "
            f"(the file gives: {', '.join(self.available) or 'none'})",
            source=source,
        )


class UnknownHardpoint(ModelFileError):
    """The file gives a hardpoint the template does not know."""

    def __init__(self, name: str, known, *, template: str, source: str | None = None):
        self.name = name
        self.known = sorted(known)
        super().__init__(
            f"unknown hardpoint '{name}' for template '{template}'{did_you_mean(name, self.known)} "
            f"(known: {', '.join(self.known)}; an extra point on a body is listed in [hardpoint_bodies])",
            source=source,
        )


class UnknownTemplate(ModelFileError):
    def __init__(self, name: str, known, *, source: str | None = None):
        self.name = name
        self.known = sorted(known)
        super().__init__(
            f"unknown template '{name}'{did_you_mean(name, self.known)} (known: {', '.join(self.known)})",
            source=source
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
