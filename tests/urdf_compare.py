"""Compare two URDF texts as models, not as text: the same elements, attributes and
names exactly, and every number equal to a relative tolerance.

Why not text: the last digit of a computed number (a bushing axis from a cross product,
an rpy from atan2) differs between numpy/BLAS builds, so a byte comparison fails across
machines while the models are the same to 1e-15. 1e-12 relative (with 1e-12 absolute for
numbers near zero, in SI: 1e-9 mm, 1e-12 rad) is far below anything that changes a result
and far above floating-point noise.
"""

import xml.etree.ElementTree as ET

import numpy as np

RTOL = 1e-12
ATOL = 1e-12


def _numbers(text):
    try:
        return np.array([float(x) for x in text.split()])
    except ValueError:
        return None


def assert_same_model(a: str, b: str, *, label: str = ""):
    """Raise AssertionError naming the first element or attribute where ``a`` and ``b`` differ."""
    ra, rb = ET.fromstring(a), ET.fromstring(b)
    _compare(ra, rb, f"{label}<{ra.tag}>")


def _compare(x, y, where):
    assert x.tag == y.tag, f"{where}: element {x.tag} != {y.tag}"
    assert list(x.attrib) == list(y.attrib), f"{where}: attributes {list(x.attrib)} != {list(y.attrib)}"
    for key, va in x.attrib.items():
        vb = y.attrib[key]
        na, nb = _numbers(va), _numbers(vb)
        if na is not None and nb is not None and na.size and na.shape == nb.shape:
            assert np.allclose(na, nb, rtol=RTOL, atol=ATOL), f"{where} {key}: {va} != {vb}"
        else:
            assert va == vb, f"{where} {key}: {va!r} != {vb!r}"
    cx, cy = list(x), list(y)
    assert len(cx) == len(cy), f"{where}: {len(cx)} children != {len(cy)}"
    for i, (ex, ey) in enumerate(zip(cx, cy)):
        _compare(ex, ey, f"{where}/{ex.tag}[{i}]{'(' + ex.get('name') + ')' if ex.get('name') else ''}")
