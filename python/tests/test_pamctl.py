"""Tests of the Python module (python/README.md), run against the build tree by CTest
(python.pytest: PYTHONPATH=build/python, PAMCTL_CLI=build/pamctl)."""

import json
import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

import pamctl


@pytest.fixture(scope="module")
def paper_steps():
    return pamctl.run("paper-steps")


def test_version():
    assert pamctl.__version__.startswith("pamctl ")


def test_run_builtin(paper_steps):
    r = paper_steps
    assert not r.aborted and not r.safe_state and r.abort_reason == ""
    t = r.log["t"]
    assert isinstance(t, np.ndarray) and t.dtype == np.float64 and t.ndim == 1
    assert t.shape == (20001,)  # 20 s at 1 ms, both ends
    assert t[0] == 0.0 and abs(t[-1] - 20.0) < 1e-9
    assert all(v.shape == t.shape for v in r.log.values())
    assert len(r.metrics["rmse"]) == 2
    for key in ("max_abs_e", "iae", "itae", "energy", "total_variation", "tv_rate", "hf_ratio", "rms_s"):
        assert len(r.metrics[key]) == 2
    assert r.metrics["window_from"] < r.metrics["window_to"]
    assert r.controller and r.controller in r.config
    assert "simulation:" in r.config


def test_metrics_match_cli(paper_steps, tmp_path):
    cli = os.environ.get("PAMCTL_CLI")
    if not cli:
        pytest.skip("PAMCTL_CLI not set (CTest sets it)")
    out = tmp_path / "run"
    subprocess.run([cli, "run", "paper-steps", "-o", str(out), "--no-plots", "-q"], check=True)
    cli_metrics = json.loads((out / "metrics.json").read_text())
    assert cli_metrics["controller"] == paper_steps.controller
    rmse_cli = [j["rmse_rad"] for j in cli_metrics["joints"]]
    assert len(rmse_cli) == 2
    for a, b in zip(paper_steps.metrics["rmse"], rmse_cli):
        assert a == pytest.approx(b, rel=1e-15, abs=0.0)
    assert paper_steps.metrics["window_from"] == cli_metrics["window"]["from_s"]


def test_to_dict(paper_steps):
    d = paper_steps.to_dict()
    assert isinstance(d["log"]["t"], list) and len(d["log"]["t"]) == 20001
    assert isinstance(d["metrics"]["rmse"], list)
    json.dumps({k: v for k, v in d.items() if k != "log"})  # plain types


SHORT = {"name": "short", "simulation": {"duration": 1.0}, "metrics": {"from": 0.0}}


def test_dict_scenario():
    r = pamctl.run(SHORT, controller="pid", lyapunov=False)
    assert r.log["t"].shape == (1001,)
    assert r.controller == "pid" or "pid" in r.config


def test_yaml_string_scenario():
    r = pamctl.run("name: short\nsimulation:\n  duration: 0.5\nmetrics:\n  from: 0\n")
    assert r.log["t"].shape == (501,)
    assert "duration: 0.5" in r.config


def test_path_scenario(tmp_path):
    p = tmp_path / "my-run.yaml"
    p.write_text("simulation:\n  duration: 0.5\nmetrics:\n  from: 0\n")
    r = pamctl.run(p, lyapunov=False)
    assert r.log["t"].shape == (501,)
    assert pamctl.run(str(p), lyapunov=False).log["t"].shape == (501,)


def test_bad_key_raises_input_error():
    with pytest.raises(pamctl.InputError) as e:
        pamctl.run({"simulation": {"perio": 0.001}})
    assert "simulation.perio" in str(e.value)
    assert issubclass(pamctl.InputError, ValueError)
    with pytest.raises(pamctl.InputError, match="simulation.period"):
        pamctl.run("simulation:\n  period: -1\n")
    with pytest.raises(pamctl.InputError):
        pamctl.run("no-such-built-in")


def test_compare():
    res = pamctl.compare(SHORT, ["pid", "eafsmc"], lyapunov=False)
    assert list(res) == ["pid", "eafsmc"]
    assert all(r.log["t"].shape == (1001,) and not r.aborted for r in res.values())


def test_plant_derivative_shape():
    plant = pamctl.Plant("paper-steps")
    assert plant.dof == 2 and plant.state_size == 4 and plant.input_size == 2
    x = plant.initial_state()
    assert x.shape == (4,)
    dx = plant.derivative(0.0, x, np.zeros(2))
    assert dx.shape == (4,) and dx.dtype == np.float64
    assert np.all(np.isfinite(dx))
    with pytest.raises(ValueError):
        plant.derivative(0.0, x, np.zeros(3))


def test_own_loop_tracks():
    """EAFSMC on paper-steps in a Python loop with the plant's derivative and forward Euler
    (tests/consumer/main.cpp in Python): 5 s at 1 ms, the first step level."""
    scenario = pamctl.scenario("paper-steps", controller="eafsmc")
    plant = pamctl.Plant(scenario)
    ref = pamctl.Reference(scenario)
    ctrl = pamctl.Controller(scenario)
    assert ctrl.dof == 2 and ctrl.name
    x = plant.initial_state()
    dt, sub = 1e-3, 20
    h = dt / sub
    worst = 0.0
    for k in range(5001):
        t = k * dt
        q, dq = plant.joints(x)
        q_d, dq_d, ddq_d = ref.sample(t)
        if k == 0:
            ctrl.reset(q, dq, q_d, dq_d, ddq_d)
        u = ctrl.update(t, dt, q, dq, q_d, dq_d, ddq_d)
        assert u.shape == (2,)
        if t >= 4.0:
            worst = max(worst, float(np.max(np.abs(q - q_d))))
        for i in range(sub):
            x = x + h * plant.derivative(t + i * h, x, u)
    assert worst < 0.05, worst


def test_controller_status_error():
    ctrl = pamctl.Controller("paper-steps", "eafsmc")
    z = np.zeros(2)
    ctrl.reset(z, z, z, z, z)
    with pytest.raises(RuntimeError, match="non-finite|no rule fires|singular"):
        ctrl.update(0.0, 1e-3, np.array([math.nan, 0.0]), z, z, z, z)


def test_readme_python_example():
    """The README's quick tour has a Python block: it runs as written."""
    readme = pathlib.Path(__file__).resolve().parents[2] / "README.md"
    text = readme.read_text()
    tour = text[text.index("## Quick tour"):]
    start = tour.index("```python\n") + len("```python\n")
    block = tour[start:tour.index("\n```", start)]
    assert "pamctl.run(" in block and "pamctl.Controller(" in block
    scope = {}
    exec(compile(block, str(readme) + " (quick tour)", "exec"), scope)
    r = scope["r"]
    assert not r.aborted and r.log["t"].shape == (20001,)
    assert scope["ctrl"].name == "eafsmc"
