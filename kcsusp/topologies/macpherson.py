"""MacPherson strut template.

The strut is rigid on the knuckle and slides and turns in its top mount (a top-mount
bushing in compliant mode); a lower A-arm on two chassis pivots (two bushings in compliant
mode) with a ball joint to the knuckle; a tie rod on the rack; the spring on the strut
axis between ``spring_upper`` (top mount) and ``spring_lower`` (knuckle).
"""

from __future__ import annotations

import dataclasses

from . import base
from .generic import Arm, Layout, Link, Strut, build as build_layout

NAME = "macpherson"

LAYOUT = Layout(
    arms=(Arm("lca", "lca_front", "lca_rear", "lca_outer"),),
    links=(Link("tierod", "tierod_inner", "tierod_outer", parent="rack"),),
    strut=Strut("strut_top", "strut_lower"),
    knuckle_points=(),
    rack_at="tierod_inner",
)
HARDPOINTS = LAYOUT.required_hardpoints()


def layout_for(spec) -> Layout:
    """The layout of ``spec``: the spring seats on the top mount when the strut top is a bushing."""
    if "strut_top" in spec.bushings:
        return dataclasses.replace(LAYOUT, spring_upper_body=base.TOP_MOUNT)
    return LAYOUT


def build(spec) -> str:
    return build_layout(spec, layout_for(spec), template=NAME)
