"""What every tests/walk module shares: where the checkout is, and whether blc runs here."""
import os

import pytest

from sim_harness.controller import ControllerError, find_blc

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

try:
    find_blc()
    HAVE_BLC = True
except ControllerError:
    HAVE_BLC = False
needs_blc = pytest.mark.skipif(not HAVE_BLC, reason="blc is not installed")
