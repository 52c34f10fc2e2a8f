"""Hardpoint files of analytic test cases, shared by the topology and K&C tests."""

#: double wishbone with equal, parallel arms and a tie rod parallel and equal to them:
#: the knuckle translates without rotating (zero camber and toe change in bump)
PARALLELOGRAM = """
[model]
template = "double_wishbone"
name = "parallelogram"
side = "left"
units = { length = "mm", force = "N", angle = "deg", rotational_stiffness = "N*mm/rad" }
[hardpoints]
wheel_centre = [0.0, 760.0, 0.0]
uca_front    = [150.0, 400.0, 200.0]
uca_rear     = [-150.0, 400.0, 200.0]
uca_outer    = [0.0, 700.0, 200.0]
lca_front    = [150.0, 400.0, -150.0]
lca_rear     = [-150.0, 400.0, -150.0]
lca_outer    = [0.0, 700.0, -150.0]
tierod_inner = [-150.0, 400.0, 20.0]
tierod_outer = [-150.0, 700.0, 20.0]
spring_upper = [0.0, 600.0, 400.0]
spring_lower = [0.0, 600.0, -150.0]
damper_upper = [10.0, 600.0, 400.0]
damper_lower = [10.0, 600.0, -150.0]
[wheel]
radius = 320.0
[spring]
body = "lca"
rate = 30.0
design_load = 4000.0
"""

#: a double wishbone whose arm lines (front view) both pass through (y = 0, z = 100 mm): the
#: knuckle swings about that point, a swing axle with its pivot on the centreline
SWING_PIVOT_Z_MM = 100.0
SWING = """
[model]
template = "double_wishbone"
name = "swing_axle"
side = "left"
units = { length = "mm", force = "N", angle = "deg", rotational_stiffness = "N*mm/rad" }
[hardpoints]
wheel_centre = [0.0, 760.0, 0.0]
uca_front    = [150.0, 400.0, 160.0]
uca_rear     = [-150.0, 400.0, 160.0]
uca_outer    = [0.0, 700.0, 205.0]
lca_front    = [150.0, 400.0, -40.0]
lca_rear     = [-150.0, 400.0, -40.0]
lca_outer    = [0.0, 700.0, -145.0]
tierod_inner = [-150.0, 400.0, 60.0]
tierod_outer = [-150.0, 700.0, 45.0]
spring_upper = [0.0, 600.0, 400.0]
spring_lower = [0.0, 600.0, -75.0]
damper_upper = [10.0, 600.0, 400.0]
damper_lower = [10.0, 600.0, -75.0]
[wheel]
radius = 320.0
[spring]
body = "lca"
rate = 30.0
design_load = 4000.0
"""
