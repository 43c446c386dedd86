"""Every script in ``examples/`` runs as a user would run it and writes what it says it writes.

Each runs in a subprocess (as scikit-fem's ``tests/test_examples.py`` runs its ``docs/examples``)
with this checkout first on ``PYTHONPATH``, its output folder as its argument and a temporary
working directory, so that nothing is written into the repository.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

# script -> (files it must write, a line its output must contain, modules it needs)
EXPECTED = {
    "modes_of_a_preset.py": (["modes.csv"], r"mode  0: +\d+\.\d\d Hz  n = ", ()),
    "campbell_diagram.py": (["campbell.png"], r"n =  2 backward: .* Hz at 100 km/h", ()),
    "frf.py": (["frf.csv", "frf.png"], r"peak \d\.\d+e-\d\d m/N at \d+\.\d Hz", ()),
    "cleat_transient.py": (["cleat.rrd"], r"1500 steps; dynamic hub force peak", ("rerun",)),
    "loaded_tyre.py": (["loaded.json"], r"3000 N: δ = +\d+\.\d\d mm", ()),
}


def test_every_example_is_listed_short_and_in_the_readme():
    scripts = sorted(p.name for p in EXAMPLES.glob("*.py"))
    assert scripts == sorted(EXPECTED)
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme.split("## Examples", 1)[1].split("\n## ", 1)[0]
    for name in scripts:
        assert len((EXAMPLES / name).read_text(encoding="utf-8").splitlines()) < 40, name
        assert f"examples/{name}" in section, name


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_example_runs_and_writes_its_outputs(name, tmp_path):
    files, line, needs = EXPECTED[name]
    for module in needs:
        if importlib.util.find_spec(module) is None:
            pytest.skip(f"{name} needs {module} (the gui extra)")
    before = sorted(p.name for p in EXAMPLES.iterdir())
    out = tmp_path / "out"
    env = os.environ | {
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
        "MPLBACKEND": "Agg",
    }
    env.pop("TYREMODAL_EXAMPLES_OUT", None)
    run = subprocess.run(
        [sys.executable, str(EXAMPLES / name), str(out)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    assert re.search(line, run.stdout), run.stdout
    for f in files:
        assert (out / f).is_file() and (out / f).stat().st_size > 0, f
    assert sorted(p.name for p in EXAMPLES.iterdir()) == before  # nothing written beside them
    if name == "loaded_tyre.py":
        result = json.loads((out / "loaded.json").read_text())
        unloaded, loaded = result["0 N"]["n2_radial_hz"], result["3000 N"]["n2_radial_hz"]
        # analytic: the unloaded ring is axisymmetric, its pair degenerate; the patch splits it
        assert abs(unloaded[1] - unloaded[0]) < 1e-6 * unloaded[0]
        assert abs(loaded[1] - loaded[0]) > 1e-3 * loaded[0]


def test_the_output_folder_comes_from_the_environment(tmp_path):
    """Without an argument the env var names the folder (the other route a user has)."""
    out = tmp_path / "env-out"
    env = os.environ | {
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
        "TYREMODAL_EXAMPLES_OUT": str(out),
    }
    run = subprocess.run(
        [sys.executable, str(EXAMPLES / "modes_of_a_preset.py")],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    assert (out / "modes.csv").is_file()
