"""Fuzzing the model-file loaders: mutations of the shipped model files and URDFs (a value replaced by
one of the wrong type, size or finiteness, a key dropped, misspelt or added, a table made
a list, bytes flipped or the file cut short) give either a model that solves (or reports
not converging) or exit 1 with one line naming the file, never an exception that escapes
the command line. Bounded: a fixed number of examples, derandomized so that every machine
runs the same ones (about 10 s)."""

import copy
import json
import math
import re
import tomllib
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kcsusp.cli import main
from kcsusp.shipped import model_files

from conftest import ROOT

MODELS = model_files(ROOT / "models")
RAW = {p.name: tomllib.loads(p.read_text()) for p in MODELS}

junk = st.one_of(
    st.integers(min_value=-(10 ** 30), max_value=10 ** 30),
    st.just(10 ** 400),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -1.0, 1e308, -1e308, 5e-324, 180.0, 1e6]),
    st.text(max_size=12),
    st.sampled_from(["", "left", "right", "chassis", "knuckle", "mm", "m", "../x", "R&D", "a b", "nope"]),
    st.booleans(),
    st.lists(st.floats(allow_nan=True), max_size=4),
    st.lists(st.integers(), max_size=4),
    st.lists(st.text(max_size=6), max_size=3),
    st.just([[1.0, 2.0, 3.0]]),
    st.just({}),
    st.just({"x": 1}),
    st.just([{"body": "b"}]),
)


def paths(obj, prefix=()):
    """Every (path, value) inside a parsed TOML document."""
    out = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out.append((prefix + (k,), v))
            out += paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out.append((prefix + (i,), v))
            out += paths(v, prefix + (i,))
    return out


def parent_of(doc, path):
    node = doc
    for p in path[:-1]:
        node = node[p]
    return node


@st.composite
def mutated_document(draw):
    name = draw(st.sampled_from(sorted(RAW)))
    doc = json.loads(json.dumps(RAW[name]))  # a deep copy
    for _ in range(draw(st.integers(1, 3))):
        items = paths(doc)
        if not items:
            break
        path, _ = draw(st.sampled_from(items))
        parent, last = parent_of(doc, path), path[-1]
        action = draw(st.sampled_from(["replace", "replace", "replace", "delete", "rename", "add"]))
        if action == "replace":
            parent[last] = copy.deepcopy(draw(junk))  # st.just values are shared between draws
        elif action == "delete":
            del parent[last]
        elif action == "rename" and isinstance(parent, dict):
            parent[last + draw(st.sampled_from(["s", "_", "x"]))] = parent.pop(last)
        elif action == "add" and isinstance(parent, dict):
            parent[draw(st.sampled_from(["extra", "travel_limits", "sides", "points", "axis"]))] = copy.deepcopy(draw(junk))
    return name, doc


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{json.dumps(k)} = {toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(type(v))


def to_toml(doc: dict) -> str:
    """A TOML text of ``doc``: scalars first, then one [table] per top-level table with
    inline values inside."""
    head = [f"{json.dumps(k)} = {toml_value(v)}" for k, v in doc.items() if not isinstance(v, dict)]
    body = []
    for k, v in doc.items():
        if isinstance(v, dict):
            body.append(f"[{json.dumps(k)}]")
            body += [f"{json.dumps(kk)} = {toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(head + body) + "\n"


def check_cli(path: Path, capsys):
    """Run ``kcsusp solve`` on the file: exit 0 or 2 (a model), or 1 with one line naming it."""
    code = main(["solve", str(path), "--mode", "kinematic", "--fz", "3000", "--json"])
    err = capsys.readouterr().err
    assert code in (0, 1, 2), (code, err)
    if code == 1:
        assert err.count("\n") == 1 and err.startswith("kcsusp: error: ") and str(path) in err, err
        assert "internal error" not in err and "Traceback" not in err, err


SETTINGS = dict(deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


def test_round_trip_of_the_writer():
    """The fuzz test's TOML writer reproduces every shipped file's content (so mutations are
    mutations of the real files)."""
    for name, doc in RAW.items():
        assert tomllib.loads(to_toml(doc)) == doc, name


@settings(max_examples=90, **SETTINGS)
@given(case=mutated_document())
def test_mutated_documents(case, tmp_path_factory, capsys):
    name, doc = case
    path = tmp_path_factory.mktemp("fuzz") / f"mutant_{name}"
    path.write_text(to_toml(doc))
    check_cli(path, capsys)


@settings(max_examples=40, **SETTINGS)
@given(name=st.sampled_from(sorted(RAW)), data=st.data())
def test_mutated_bytes(name, data, tmp_path_factory, capsys):
    raw = bytearray((ROOT / "models" / name).read_bytes())
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(raw) - 1))
        raw[i] = data.draw(st.sampled_from([0x00, 0xE9, 0xFF, ord("["), ord("]"), ord('"'), ord("="),
                                            ord("-"), ord("9"), ord("\n")]))
    if data.draw(st.booleans()):
        raw = raw[:data.draw(st.integers(0, len(raw)))]
    path = tmp_path_factory.mktemp("fuzzb") / f"bytes_{name}"
    path.write_bytes(bytes(raw))
    check_cli(path, capsys)


URDFS = {p.name: p.read_text() for p in sorted((ROOT / "models" / "urdf").glob("*.urdf"))}
ATTR = re.compile(r'(\w+(?::\w+)?)="([^"]*)"')


@settings(max_examples=40, **SETTINGS)
@given(name=st.sampled_from(sorted(URDFS)), data=st.data())
def test_mutated_urdf(name, data, tmp_path_factory, capfd):
    """A shipped URDF with attribute values replaced (numbers made text, non-finite, wrong
    count; names made unknown) or an element line dropped: a model or one line on the
    process's stderr (the URDF parser's own console messages are caught too)."""
    text = URDFS[name]
    for _ in range(data.draw(st.integers(1, 2))):
        attrs = list(ATTR.finditer(text))
        m = attrs[data.draw(st.integers(0, len(attrs) - 1))]
        value = data.draw(st.sampled_from(["nan", "inf", "-1", "0", "abc", "", "1 2", "1e400", "knuckle",
                                           "chassis", "x@y", "1 2 3 4", "right", "1e-300 0 0"]))
        text = text[:m.start(2)] + value + text[m.end(2):]
    if data.draw(st.booleans()):
        lines = text.splitlines()
        del lines[data.draw(st.integers(2, len(lines) - 2))]
        text = "\n".join(lines)
    path = tmp_path_factory.mktemp("fuzzu") / f"mutant_{name}"
    path.write_text(text)
    code = main(["solve", str(path), "--mode", "kinematic", "--fz", "3000", "--json"])
    err = capfd.readouterr().err
    assert code in (0, 1, 2), (code, err)
    if code == 1:
        assert err.count("\n") == 1 and err.startswith("kcsusp: error: ") and str(path) in err, err
