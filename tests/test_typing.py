"""The package type-checks with the mypy configuration of pyproject.toml (strict for
optimize/ and geometry/; the modules not yet clean are listed there), so a new type
error fails the suite, not only .ci/run."""

from pathlib import Path

import pytest

api = pytest.importorskip("mypy.api")

ROOT = Path(__file__).resolve().parent.parent


def test_mypy_reports_no_errors(monkeypatch):
    monkeypatch.chdir(ROOT)
    report, errors, status = api.run(["--config-file", str(ROOT / "pyproject.toml")])
    assert status == 0, report + errors
