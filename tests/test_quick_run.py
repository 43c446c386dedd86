"""The quick local run: ``slow`` tests are deselected unless CI is set or ``--run-slow`` is given.

A synthetic test folder with this repository's ``tests/conftest.py`` and one slow and one quick
test, run by pytest in a subprocess (no solver is imported: this takes a second or two).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

CONFTEST = Path(__file__).resolve().parent / "conftest.py"


@pytest.fixture
def folder(tmp_path):
    shutil.copy(CONFTEST, tmp_path / "conftest.py")
    (tmp_path / "pytest.ini").write_text("[pytest]\nmarkers =\n    slow: long\n")
    (tmp_path / "test_two.py").write_text(
        "import pytest\n\n"
        "@pytest.mark.slow\ndef test_long():\n    pass\n\n"
        "def test_short():\n    pass\n"
    )
    return tmp_path


def _outcome(folder: Path, *args: str, ci: str | None) -> tuple[int, int]:
    # neither this run's CI flag nor its options (.ci/run's PYTEST_ADDOPTS="-n 2 ...") reach
    # the inner pytest, whose own selection is what is checked
    env = {k: v for k, v in os.environ.items() if k not in ("CI", "PYTEST_ADDOPTS")}
    if ci is not None:
        env["CI"] = ci
    run = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *args],
        cwd=folder,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    passed = re.search(r"(\d+) passed", run.stdout)
    deselected = re.search(r"(\d+) deselected", run.stdout)
    return int(passed.group(1)), int(deselected.group(1)) if deselected else 0


@pytest.mark.parametrize(
    ("args", "ci", "expected"),
    [
        ((), None, (1, 1)),  # a laptop: the quick run
        ((), "0", (1, 1)),
        ((), "1", (2, 0)),  # .ci/run exports CI=1
        (("--run-slow",), None, (2, 0)),
        (("-m", "slow"), None, (1, 1)),  # an explicit -m decides alone
        (("test_two.py::test_long",), None, (1, 0)),  # a test named by its node id runs
    ],
)
def test_slow_tests_run_only_in_ci_or_on_request(folder, args, ci, expected):
    assert _outcome(folder, *args, ci=ci) == expected
