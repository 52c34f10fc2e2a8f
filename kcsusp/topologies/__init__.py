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


def build_layout(spec):
    """The :class:`~kcsusp.urdf.UrdfBuilder` of a hardpoint spec (what :func:`build_urdf`
    writes as text): design placements of every body, joint and frame, world frame, SI."""
    mod = template(spec.template, source=spec.source)
    if mod is generic:
        return generic.layout_builder(spec, generic.layout_from_dict(spec.extra.get("layout"), source=spec.source),
                                      template=generic.NAME)
    layout = mod.layout_for(spec) if hasattr(mod, "layout_for") else mod.LAYOUT
    return generic.layout_builder(spec, layout, template=mod.NAME)
