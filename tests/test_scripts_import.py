"""Every script in scripts/ imports (its module level runs): a script that imports a name
the package no longer has fails here, not when a user runs it (scripts/rig_file.py imported
jsonio.write_json after the one-output-layer change moved it to outputs)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

SCRIPTS = sorted((Path(__file__).resolve().parents[1] / "scripts").glob("*.py"))


@pytest.mark.parametrize("path", SCRIPTS, ids=[p.name for p in SCRIPTS])
def test_the_script_imports(path, monkeypatch):
    monkeypatch.syspath_prepend(str(path.parent))  # scripts import each other
    spec = importlib.util.spec_from_file_location(f"_script_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, module)  # dataclasses look themselves up
    spec.loader.exec_module(module)  # the module level only: main() is not called
    assert callable(getattr(module, "main", None)), f"{path.name} has no main()"
