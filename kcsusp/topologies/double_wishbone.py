"""Double-wishbone suspension template.

Upper and lower A-arms, each on two chassis pivots (a revolute pivot axis in kinematic
mode, two bushings in compliant mode) with a ball joint to the knuckle; a tie rod on the
rack; the spring (and, when given, the damper mount) on the lower arm.
"""

from __future__ import annotations

from .generic import Arm, Layout, Link, build as build_layout

NAME = "double_wishbone"

LAYOUT = Layout(
    arms=(Arm("uca", "uca_front", "uca_rear", "uca_outer"),
          Arm("lca", "lca_front", "lca_rear", "lca_outer")),
    links=(Link("tierod", "tierod_inner", "tierod_outer", parent="rack"),),
    rack_at="tierod_inner",
    # the damper mounts are optional: points for views and clearance, no element
    optional_points=(("damper_upper", "chassis"), ("damper_lower", "lca")),
)
HARDPOINTS = LAYOUT.required_hardpoints()


def build(spec) -> str:
    return build_layout(spec, LAYOUT, template=NAME)
