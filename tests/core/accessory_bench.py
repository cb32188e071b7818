"""Test helper: bench/accessory_registration.py (heads, perturbations, glasses) as a module."""

import importlib.util

from testdata import ROOT


def bench():
    spec = importlib.util.spec_from_file_location("accessory_registration", ROOT / "bench" / "accessory_registration.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
