"""The names of the standard K&C tests (a light module: the command line lists them without
importing the rig and its linear algebra)."""

CORNER_TESTS = ("bounce", "steer", "lateral", "braking", "traction", "aligning", "load_cases")
AXLE_TESTS = ("roll", "axle_steer", "axle_lateral", "axle_braking")
ALL_TESTS = CORNER_TESTS + AXLE_TESTS
#: tests run only when asked for by name (not in the default suite)
OPTIONAL_TESTS = ("toe_link",)
KNOWN_TESTS = ALL_TESTS + OPTIONAL_TESTS
