"""tests/walk's fixtures: controllers/walk.bl compiled once a module (each test clones it)."""
import os

import pytest

from sim_harness.controller import load_program

from .common import ROOT


@pytest.fixture(scope="module")
def walk():
    return load_program(os.path.join(ROOT, "controllers", "walk.bl"))
