"""Suspension templates: hardpoint names and which joint or bushing sits at each.

A template knows names, never numbers (those live in model files) and never the solver:
it turns a :class:`~kcsusp.spec.SuspensionSpec` into a URDF with the kcsusp extension.
"""

from __future__ import annotations

from ..errors import UnknownTemplate
from . import five_link

TEMPLATES = {five_link.NAME: five_link}


def template(name: str, *, source: str | None = None):
    try:
        return TEMPLATES[name]
    except KeyError:
        raise UnknownTemplate(name, TEMPLATES, source=source) from None


def build_urdf(spec) -> str:
    """URDF text (tree + kcsusp extension) of a hardpoint spec."""
    return template(spec.template, source=spec.source).build(spec)
