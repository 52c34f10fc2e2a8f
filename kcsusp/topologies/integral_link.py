"""Integral-link suspension template (the thesis's chapter 6).

A camber link and a toe link (tie rod on the rack) with bushings at their chassis ends; a
trapezoidal lower platform on two chassis pivots with a ball joint to the knuckle and the
spring seat; the short integral link between the knuckle (``integral_link_upper``) and the
platform (``integral_link_lower``).
"""

from __future__ import annotations

from .generic import Arm, Layout, Link, build as build_layout

NAME = "integral_link"

LAYOUT = Layout(
    arms=(Arm("lower_arm", "lower_arm_front", "lower_arm_rear", "lower_arm_outer"),),
    links=(Link("camber_link", "camber_link_inner", "camber_link_outer"),
           Link("tierod", "tierod_inner", "tierod_outer", parent="rack"),
           Link("integral_link", "integral_link_lower", "integral_link_upper", parent="lower_arm")),
    rack_at="tierod_inner",
)
HARDPOINTS = LAYOUT.required_hardpoints()


def build(spec) -> str:
    return build_layout(spec, LAYOUT, template=NAME)
