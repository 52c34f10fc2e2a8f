"""Four-link suspension template (the thesis's chapter 5).

An upper A-arm on two chassis pivots (bushings in compliant mode) meets the knuckle in one
ball joint; two lower two-point links, one of them (``[spring].body``, normally
``lower_rear``) carrying the spring; a toe link (tie rod) on the rack.
"""

from __future__ import annotations

from .generic import Arm, Layout, Link, build as build_layout

NAME = "four_link"

LAYOUT = Layout(
    arms=(Arm("upper_arm", "upper_arm_front", "upper_arm_rear", "upper_arm_outer"),),
    links=(Link("lower_front", "lower_front_inner", "lower_front_outer"),
           Link("lower_rear", "lower_rear_inner", "lower_rear_outer"),
           Link("tierod", "tierod_inner", "tierod_outer", parent="rack")),
    rack_at="tierod_inner",
)
HARDPOINTS = LAYOUT.required_hardpoints()


def build(spec) -> str:
    return build_layout(spec, LAYOUT, template=NAME)
