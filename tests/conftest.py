"""Shared fixtures: the shipped five-link model in both modes, both sides."""

from pathlib import Path

import pytest

import kcsusp

ROOT = Path(__file__).resolve().parents[1]
FIVE_LINK_TOML = ROOT / "models" / "five_link.toml"
FIVE_LINK_URDF = ROOT / "models" / "urdf" / "five_link.urdf"


@pytest.fixture(scope="session")
def compliant():
    return kcsusp.load_model(FIVE_LINK_TOML, mode="compliant")


@pytest.fixture(scope="session")
def kinematic():
    return kcsusp.load_model(FIVE_LINK_TOML, mode="kinematic")


@pytest.fixture(scope="session")
def compliant_right():
    return kcsusp.load_model(FIVE_LINK_TOML, mode="compliant", side="right")


@pytest.fixture(scope="session")
def kinematic_right():
    return kcsusp.load_model(FIVE_LINK_TOML, mode="kinematic", side="right")
