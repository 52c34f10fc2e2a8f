"""The model-file schema: the reference page is its regeneration, it covers every key of
the shipped files, and ``kcsusp new`` writes for every template an annotated starter file
that holds the same model as the shipped sample and solves as written."""

import json
import tomllib

import pytest

from kcsusp import schema
from kcsusp.cli import main
from kcsusp.shipped import STARTERS, model_files, shipped_models, starter_text
from kcsusp.topologies import TEMPLATES

from conftest import ROOT


def test_reference_page_is_its_regeneration():
    """docs/model-file.md equals what the schema generates (regenerate with
    ``python -m kcsusp.schema > docs/model-file.md``)."""
    assert (ROOT / "docs" / "model-file.md").read_text() == schema.reference_markdown()


def test_schema_names_every_template_and_starter():
    """The template key's meaning lists every template; every template has a starter."""
    meaning = schema.MODEL.key("template").meaning
    for name in list(TEMPLATES) + ["generic"]:
        assert name in meaning
        assert name in STARTERS


def test_every_shipped_key_is_declared():
    """Every block and key the shipped files use is in the schema (so the page documents it)."""
    for path in shipped_models().values():
        raw = tomllib.loads(path.read_text())
        for block, value in raw.items():
            b = schema.BY_NAME[block]
            tables = value.values() if b.form == "named" else [value] if b.form == "table" else []
            for table in tables:
                for key in table:
                    assert key in [k.name for k in b.keys], (path.name, block, key)


@pytest.mark.parametrize("template", sorted(STARTERS))
def test_starter_holds_the_sample_and_solves(capsys, tmp_path, template):
    """``kcsusp new TEMPLATE --out FILE``: the file parses to exactly the shipped sample's
    content (the annotations change nothing) and solves at its design load, converged."""
    out = tmp_path / f"{template}.toml"
    assert main(["new", template, "--out", str(out)]) == 0
    capsys.readouterr()
    text = out.read_text()
    assert text == starter_text(template)
    sample = shipped_models()[STARTERS[template]]
    assert tomllib.loads(text) == tomllib.loads(sample.read_text())
    assert text.count("#") > 20  # annotated
    fz = tomllib.loads(text)["spring"]["design_load"]
    for mode in ("kinematic", "compliant"):
        code = main(["solve", str(out), "--fz", str(fz), "--mode", mode, "--json"])
        d = json.loads(capsys.readouterr().out)
        assert code == 0 and d["converged"], (template, mode)


def test_new_refuses_to_overwrite(capsys, tmp_path):
    out = tmp_path / "mine.toml"
    out.write_text("my own model\n")
    assert main(["new", "five_link", "--out", str(out)]) == 1
    assert "exists" in capsys.readouterr().err and out.read_text() == "my own model\n"
    assert main(["new", "five_link", "--out", str(out), "--force"]) == 0
    assert main(["new", "six_link"]) == 1
    assert "templates: five_link" in capsys.readouterr().err


def test_models_lists_every_shipped_file(capsys):
    assert main(["models"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [l.split()[0] for l in lines] == [p.stem for p in model_files(ROOT / "models")]
    assert main(["models", "--path", "macpherson"]) == 0
    assert capsys.readouterr().out.strip() == str(ROOT / "models" / "macpherson.toml")
