"""Suspension templates: hardpoint names and which joint or bushing sits at each.

A template knows names, never numbers (those live in model files) and never the solver:
it turns a :class:`~kcsusp.spec.SuspensionSpec` into a URDF with the kcsusp extension.
Every template is a thin layer over :mod:`kcsusp.topologies.generic`.
"""

from __future__ import annotations

from ..errors import UnknownTemplate
from . import double_wishbone, five_link, four_link, generic, integral_link, macpherson

TEMPLATES = {m.NAME: m for m in (five_link, four_link, integral_link, double_wishbone, macpherson)}


def template(name: str, *, source: str | None = None):
    if name == generic.NAME:
        return generic
    try:
        return TEMPLATES[name]
    except KeyError:
        raise UnknownTemplate(name, list(TEMPLATES) + [generic.NAME], source=source) from None


def build_urdf(spec) -> str:
    """URDF text (tree + kcsusp extension) of a hardpoint spec."""
    mod = template(spec.template, source=spec.source)
    if mod is generic:
        return generic.build_generic(spec)
    return mod.build(spec)
