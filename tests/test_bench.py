"""`sdrekit bench` runs end to end (quick sizes; no figures are checked: timings are not tests)."""

import json

import pytest
from typer.testing import CliRunner

from sdrekit.cli import app

pytestmark = pytest.mark.slow


def test_bench_quick_runs_and_reports_every_target(tmp_path):
    out = tmp_path / "bench.json"
    result = CliRunner().invoke(app, ["bench", "--quick", "--no-cold", "--json", str(out)])
    assert result.exit_code == 0, result.output
    assert "speed goals" in result.output and "lambdify + SciPy CARE" in result.output
    data = json.loads(out.read_text())
    names = {t["name"] for t in data["targets"]}
    assert {"SDRE step n=4, public API, median", "batch CARE n=2", "batch CARE n=4"} <= names
    groups = {r["group"] for r in data["rows"]}
    assert {"batch", "simulation"} <= groups and any("n=12" in g for g in groups)


def test_targets_say_at_least_for_rates_and_speed_ups_and_at_most_for_times():
    from sdrekit.bench.suite import Target

    assert Target("rate", 8e5, 1e6, "steps/s", False).sign == ">="
    assert Target("speed-up", 3.5, 4.0, "x", False).sign == ">="
    assert Target("solves", 1e6, 1e6, "1/s", True).sign == ">="
    assert Target("step", 5.0, 6.0, "us", True).sign == "<="
    assert Target("loaded", 2.6, 2.5, "x slower", False).sign == "<="
