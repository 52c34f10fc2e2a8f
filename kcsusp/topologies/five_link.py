"""Five-link (multi-link) suspension template.

Five two-point links join the knuckle to the chassis: upper front, upper rear, lower
front, lower rear (carrying the coil spring) and the tie rod on the steering rack. Each
link has a bushing or a rigid joint at either end (see
:func:`kcsusp.topologies.base.add_two_point_link`). Left-side hardpoint names as in
CONVENTIONS.md; global ISO frame.
"""

from __future__ import annotations

from .. import errors
from ..spec import check_distinct
from ..urdf import UrdfBuilder
from . import base

NAME = "five_link"

#: link body -> (inner / chassis-end hardpoint, outer / knuckle-end hardpoint)
LINKS = {
    "upper_front": ("upper_front_inner", "upper_front_outer"),
    "upper_rear": ("upper_rear_inner", "upper_rear_outer"),
    "lower_front": ("lower_front_inner", "lower_front_outer"),
    "lower_rear": ("lower_rear_inner", "lower_rear_outer"),
    "tierod": ("tierod_inner", "tierod_outer"),
}
HARDPOINTS = tuple(p for pair in LINKS.values() for p in pair) + (
    "spring_upper", "spring_lower", "wheel_centre")
BUSHING_SITES = tuple(p for pair in LINKS.values() for p in pair)


def build(spec) -> str:
    """URDF text of a five-link corner from its hardpoint spec."""
    base.check_known_hardpoints(spec, HARDPOINTS, errors)
    for name in spec.bushings:
        if name not in BUSHING_SITES:
            raise errors.ModelFileError(
                f"bushing '{name}' is not at a link end of template '{NAME}' "
                f"(bushing sites: {', '.join(BUSHING_SITES)})", source=spec.source)
    check_distinct(spec.hardpoints, [(link, a, b) for link, (a, b) in LINKS.items()],
                   what="link", source=spec.source)
    check_distinct(spec.hardpoints, [("spring", "spring_upper", "spring_lower")],
                   what="spring", source=spec.source)
    b = UrdfBuilder(spec.name)
    b.extension("model", name=spec.name, template=NAME, side=spec.side)
    base.add_knuckle(b, spec)
    base.add_rack(b, spec, "tierod_inner")
    for link, (inner, outer) in LINKS.items():
        parent = base.RACK if link == "tierod" else base.CHASSIS
        base.add_two_point_link(b, spec, link, inner, outer, parent=parent)
    base.add_spring(b, spec)
    return b.to_xml(comment=f"kcsusp {NAME} model '{spec.name}' ({spec.side}), generated from "
                            f"{spec.source or 'a hardpoint spec'}; SI units")
