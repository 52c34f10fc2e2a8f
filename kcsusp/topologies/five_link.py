"""Five-link (multi-link) suspension template.

Five two-point links join the knuckle to the chassis: upper front, upper rear, lower
front, lower rear (carrying the coil spring) and the tie rod on the steering rack. Each
link has a bushing or a rigid joint at either end (see
:func:`kcsusp.topologies.base.add_two_point_link`). Left-side hardpoint names as in
CONVENTIONS.md; global ISO frame.
"""

from __future__ import annotations

from .generic import Layout, Link, build as build_layout

NAME = "five_link"

#: link body -> (inner / chassis-end hardpoint, outer / knuckle-end hardpoint)
LINKS = {
    "upper_front": ("upper_front_inner", "upper_front_outer"),
    "upper_rear": ("upper_rear_inner", "upper_rear_outer"),
    "lower_front": ("lower_front_inner", "lower_front_outer"),
    "lower_rear": ("lower_rear_inner", "lower_rear_outer"),
    "tierod": ("tierod_inner", "tierod_outer"),
}

LAYOUT = Layout(
    links=tuple(Link(body, inner, outer, parent="rack" if body == "tierod" else "chassis")
                for body, (inner, outer) in LINKS.items()),
    rack_at="tierod_inner",
)
HARDPOINTS = LAYOUT.required_hardpoints()


def build(spec) -> str:
    """URDF text of a five-link corner from its hardpoint spec."""
    return build_layout(spec, LAYOUT, template=NAME)
