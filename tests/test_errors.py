"""One family of errors: every error class of ours is a TotterError, and still the
built-in kind it was, so existing ``except ValueError`` clauses keep working."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

from totter.errors import InputError, MissingDependencyError, TotterError

PACKAGE = Path(__file__).resolve().parents[1] / "python" / "totter"
#: Classes named like errors that are signals, not errors shown to anyone.
SIGNALS = {"TrialInterruptedError"}


def error_classes() -> list[tuple[str, str]]:
    """(module, class name) of every class named ``...Error`` in the package."""
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            if isinstance(node, ast.ClassDef) and node.name.endswith("Error"):
                out.append((".".join(parts), node.name))
    return out


def test_there_are_errors_to_check():
    assert len(error_classes()) >= 20


@pytest.mark.parametrize(("module", "name"), error_classes())
def test_every_error_of_ours_is_a_totter_error(module, name):
    if name in SIGNALS:
        pytest.skip("a signal between our own functions, never shown")
    cls = getattr(importlib.import_module(module), name)
    assert issubclass(cls, TotterError), f"{module}.{name}"


def test_each_keeps_its_built_in_kind():
    from totter.browser.ocr import OcrUnavailableError
    from totter.cli.errors import UserError
    from totter.distributed.cluster import DaskNotInstalledError
    from totter.experiments.config import ConfigError
    from totter.experiments.store import StoreError
    from totter.search.runner import CheckpointError

    assert issubclass(ConfigError, InputError) and issubclass(ConfigError, ValueError)
    assert issubclass(CheckpointError, ValueError) and issubclass(UserError, InputError)
    assert issubclass(StoreError, RuntimeError) and not issubclass(StoreError, InputError)
    assert issubclass(DaskNotInstalledError, MissingDependencyError)
    assert issubclass(DaskNotInstalledError, ImportError)
    assert issubclass(OcrUnavailableError, MissingDependencyError)
    assert issubclass(OcrUnavailableError, RuntimeError)
    from totter.game import EngineError  # made by the native engine from the family

    assert issubclass(EngineError, TotterError) and issubclass(EngineError, RuntimeError)


#: The built-in errors a user must never meet bare: each raised on purpose for a user is
#: one of the family (which keeps the built-in kind).
BARE_KINDS = {"ValueError", "RuntimeError", "KeyError", "IndexError", "LookupError"}
#: Where bare ones are still raised, and how many: internal checks that mean a bug of ours
#: or of the calling code (a GA told twice, an engine that changed under us, a method
#: registered twice), and the browser player's page failures, which its command and its
#: evaluator catch by kind. This table may only shrink.
BARE_RAISES = {
    "browser/interface.py": 14,
    "browser/pages.py": 1,
    "evaluation/batches.py": 1,
    "fidelity.py": 1,
    "ga/base.py": 4,
    "gaits/controller.py": 1,
    "search/registry.py": 2,
    "search/runner.py": 1,
    "web/world.py": 1,
}


def bare_raises() -> dict[str, int]:
    """File (relative to the package) -> its ``raise ValueError(...)`` and the like."""
    out: dict[str, int] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            exc = node.exc if isinstance(node, ast.Raise) else None
            if isinstance(exc, ast.Call) and getattr(exc.func, "id", None) in BARE_KINDS:
                rel = str(path.relative_to(PACKAGE))
                out[rel] = out.get(rel, 0) + 1
    return out


def test_no_error_is_raised_bare_for_a_user():
    found = bare_raises()
    grown = {f: n for f, n in found.items() if n > BARE_RAISES.get(f, 0)}
    assert not grown, f"raise an error of the family (totter.errors) instead: {grown}"
    gone = {f: n for f, n in BARE_RAISES.items() if found.get(f, 0) < n}
    assert not gone, f"fewer bare raises than listed: lower BARE_RAISES to {found}"
