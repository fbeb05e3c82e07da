"""Laws written in Python in pamctl's loop (issue 36 part 1; python/law.hpp, docs/own-law.md).

The cross-check: a Python replica of the built-in PID gives the built-in's trajectory bit for
bit, so the Python route changes nothing of what the loop does around the law (sensing, timing,
integration, logging)."""

import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import pamctl

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "python-law"
sys.path.insert(0, str(EXAMPLE))
from pd_gravity import VERTICAL, PdGravity  # noqa: E402


class PidReplica(pamctl.Law):
    """The built-in pid (src/control/baselines.cpp, derivative: velocity), in Python"""

    name = "pid-replica"
    parameters = [
        pamctl.Param("Kp", "N m/rad", default=[400.0, 200.0], range=(0, None)),
        pamctl.Param("Ki", "N m/(rad s)", default=[200.0, 100.0], range=(0, None)),
        pamctl.Param("Kd", "N m s/rad", default=[60.0, 30.0], range=(0, None)),
        pamctl.Param("u_max", "N m", default=[500.0, 500.0], range=(0, None)),
    ]

    def reset(self, m, r):
        self.integ = np.zeros(2)
        self.started = False

    def update(self, t, dt, m, r):
        e, de = m.q - r.q, m.dq - r.dq
        dt = dt if self.started else 0.0
        integ_new = self.integ + e * dt
        v = -(self.Kp * e + self.Ki * integ_new + self.Kd * de)
        sat_hi, sat_lo = v > self.u_max, v < -self.u_max
        keep = ~((sat_hi & (e < 0)) | (sat_lo & (e > 0)))
        self.integ = np.where(keep, integ_new, self.integ)
        v = -(self.Kp * e + self.Ki * self.integ + self.Kd * de)
        self.started = True
        return np.clip(v, -self.u_max, self.u_max)


NOISY = {"name": "noisy-steps", "simulation": {"duration": 6}, "metrics": {"from": 1},
         "sensors": {"noise_std": 1.0e-4, "noise_seed": 7, "encoder_counts": 14400}}


@pytest.mark.parametrize("scenario", ["paper-steps", NOISY])
def test_python_pid_equals_the_builtin_pid(scenario):
    built_in = pamctl.run(scenario, controller="pid", lyapunov=False)
    python = pamctl.run(scenario, law=PidReplica, lyapunov=False)
    assert not built_in.aborted and not python.aborted
    assert python.controller == "pid-replica"
    columns = [c for c in built_in.log if not c.startswith("ctrl.")]
    assert {"t", "q1", "q2", "tau1", "tau2"} <= set(columns)
    for c in columns:
        np.testing.assert_array_equal(python.log[c], built_in.log[c], err_msg=c)
    assert python.metrics["rmse"] == built_in.metrics["rmse"]


def test_example_law_tracks_paper_steps():
    r = pamctl.run("paper-steps", law=PdGravity(gravity=False))
    assert not r.aborted
    assert max(r.metrics["rmse"]) < 0.05, r.metrics["rmse"]
    assert isinstance(r.law, PdGravity) and r.law.gravity is False


def test_gravity_compensation_helps_on_the_vertical_arm():
    with_g = pamctl.run(VERTICAL, law=PdGravity, lyapunov=False)
    without = pamctl.run(VERTICAL, law=PdGravity(gravity=False), lyapunov=False)
    assert not with_g.aborted and not without.aborted
    assert sum(with_g.metrics["rmse"]) < 0.5 * sum(without.metrics["rmse"])
    # the declared signals are log columns: G_hat(q) along the run
    assert np.abs(with_g.log["ctrl.g1"]).max() > 20.0
    assert np.all(without.log["ctrl.g2"] == 0.0)


def test_example_law_tracks_the_rig_under_its_sensing_and_supervisor():
    rig = ROOT / "scenarios" / "robustness" / "nominal.yaml"
    # the rig's arm is the paper's scaled by 1/20: gains scaled alike (torque -> volts by PamDrive)
    r = pamctl.run(rig, law=PdGravity(kp=[20.0, 10.0], kd=[1.0, 0.5], gravity=False), lyapunov=False)
    assert not r.aborted and not r.safe_state, r.abort_reason
    assert "p1" in r.log or any(c.startswith("p") for c in r.log)  # chamber pressures are logged
    assert max(r.metrics["rmse"]) < 0.15, r.metrics["rmse"]
    assert "sensors:" in r.config and "pam-rig" in r.config


class FailsAt3s(pamctl.Law):
    """raises at t = 3 s"""

    name = "fails-at-3s"

    def update(self, t, dt, m, r):
        if t >= 3.0:
            raise ZeroDivisionError("the user's bug at t = %.3f" % t)
        return -50.0 * (m.q - r.q) - 10.0 * (m.dq - r.dq)


def test_an_exception_in_the_law_is_an_aborted_run_with_its_traceback(tmp_path):
    r = pamctl.run("paper-steps", law=FailsAt3s, lyapunov=False)
    assert r.aborted
    why = r.abort_reason
    assert "controller 'fails-at-3s': the law raised an error at t = 3.000000 s (sample 3000)" in why
    assert "Traceback (most recent call last)" in why and "ZeroDivisionError: the user's bug at t = 3.000" in why
    assert "test_law.py" in why  # the frame of the user's code
    # as files: the CLI's aborted-run files, nothing that could pass for a result
    out = tmp_path / "run"
    pamctl.run("paper-steps", law=FailsAt3s, lyapunov=False, out=out, plots=False)
    names = sorted(p.name for p in out.iterdir())
    assert "aborted.json" in names and "log.aborted.csv" in names and "log.csv" not in names
    aborted = json.loads((out / "aborted.json").read_text())
    assert "ZeroDivisionError" in json.dumps(aborted)


class Interrupts(pamctl.Law):
    name = "interrupts"

    def update(self, t, dt, m, r):
        if t >= 1.0:
            raise KeyboardInterrupt
        return np.zeros(2)


def test_ctrl_c_in_the_law_interrupts_the_call():
    with pytest.raises(KeyboardInterrupt):
        pamctl.run("paper-steps", law=Interrupts, lyapunov=False)
    r = pamctl.run({"simulation": {"duration": 1}, "metrics": {"from": 0}}, controller="pid", lyapunov=False)
    assert not r.aborted


class BadReturn(pamctl.Law):
    name = "bad-return"

    def update(self, t, dt, m, r):
        return [1.0, 2.0, 3.0]


class FailsInReset(pamctl.Law):
    name = "fails-in-reset"

    def reset(self, m, r):
        raise RuntimeError("no calibration file")

    def update(self, t, dt, m, r):
        return np.zeros(2)


def test_a_bad_command_or_reset_ends_the_run_cleanly():
    r = pamctl.run("paper-steps", law=BadReturn, lyapunov=False)
    assert r.aborted and "expected u, 2 numbers (one per joint)" in r.abort_reason
    r = pamctl.run("paper-steps", law=FailsInReset, lyapunov=False)
    assert r.aborted and "at t = 0.000000 s" in r.abort_reason
    assert "in reset():" in r.abort_reason and "RuntimeError: no calibration file" in r.abort_reason


def test_outputs_name_the_law_and_its_parameters(tmp_path):
    out = tmp_path / "run"
    r = pamctl.run({"simulation": {"duration": 2}, "metrics": {"from": 0}}, law=PdGravity(kp=[300, 150]), out=out,
                   plots=False, lyapunov=False)
    assert not r.aborted
    config = (out / "config.yaml").read_text()
    assert "type: pd-gravity" in config and "kp: [300, 150]" in config and "P2_hat: 2" in config
    assert config.startswith("# controller pd-gravity: the Python law pd_gravity.PdGravity")
    assert pamctl.run(out / "config.yaml", law=PdGravity, lyapunov=False).log["t"].shape == (2001,)  # it reads back
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["controller"] == "pd-gravity"
    assert "ctrl.g1" in (out / "log.csv").read_text().splitlines()[0]


def test_the_scenario_sets_declared_parameters_and_the_reader_checks_them():
    s = {"simulation": {"duration": 1}, "metrics": {"from": 0}, "controllers": {"pd-gravity": {"kd": [7, 3]}}}
    r = pamctl.run(s, law=PdGravity, lyapunov=False)
    assert "kd: [7, 3]" in r.config
    bad = {"controller": {"type": "pd-gravity", "kp": [-1, 2]}}
    with pytest.raises(pamctl.InputError, match=r"kp.*>= 0"):
        pamctl.run(bad, law=PdGravity)
    with pytest.raises(pamctl.InputError, match=r"wrong_key"):
        pamctl.run({"controllers": {"pd-gravity": {"wrong_key": 1}}}, law=PdGravity)
    # the row exists only during the call: afterwards the type is unknown again
    with pytest.raises(pamctl.InputError, match=r"unknown controller 'pd-gravity'|pd-gravity"):
        pamctl.run({"controller": {"type": "pd-gravity"}})


def test_bad_declarations_are_refused_by_name():
    class NoUpdate:
        parameters = ()

    with pytest.raises(ValueError, match="update"):
        pamctl.run("paper-steps", law=NoUpdate)

    class Reserved(pamctl.Law):
        parameters = [pamctl.Param("drive", default=1.0)]

        def update(self, t, dt, m, r):
            return np.zeros(2)

    with pytest.raises(ValueError, match="keeps 'drive'"):
        pamctl.run("paper-steps", law=Reserved)

    class OutOfRange(Reserved):
        parameters = [pamctl.Param("k", default=-1.0, range=(0, None))]

    with pytest.raises(ValueError, match=r"parameter 'k': default -1.0 must be >= 0"):
        pamctl.run("paper-steps", law=OutOfRange)

    class Clash(Reserved):
        name = "pid"
        parameters = ()

    with pytest.raises(ValueError, match="'pid' exists already"):
        pamctl.run("paper-steps", law=Clash)
    with pytest.raises(TypeError, match="unknown parameter"):
        PdGravity(kq=1)


def test_compare_runs_python_laws_beside_builtins():
    res = pamctl.compare({"simulation": {"duration": 3}, "metrics": {"from": 0}}, ["pid", PdGravity(gravity=False)],
                         lyapunov=False)
    assert list(res) == ["pid", "pd-gravity"]
    assert all(not r.aborted for r in res.values())


def test_campaign_with_a_python_law_in_shards_equals_one_process(tmp_path):
    whole = pamctl.campaign(EXAMPLE / "campaign.yaml", law=PdGravity, out=tmp_path / "whole", plots=False)
    assert whole["complete"] and whole["done"] == 8 and whole["failed"] == 0
    for i in range(2):
        pamctl.campaign(EXAMPLE / "campaign.yaml", law=PdGravity, out=tmp_path / f"s{i}", shard=f"{i}/2", plots=False)
    merged = pamctl.campaign_merge([tmp_path / "s0", tmp_path / "s1"], tmp_path / "merged", law=PdGravity,
                                   plots=False)
    assert merged["complete"] and merged["done"] == 8
    assert (tmp_path / "merged" / "runs.csv").read_text() == (tmp_path / "whole" / "runs.csv").read_text()
    # threads take turns at the GIL: slower than processes, but the same result
    two = pamctl.campaign(EXAMPLE / "campaign.yaml", law=PdGravity, out=tmp_path / "two", threads=2, plots=False)
    assert two["complete"] and (tmp_path / "two" / "runs.csv").read_text() == (tmp_path / "whole" / "runs.csv").read_text()
    runs = (tmp_path / "whole" / "runs.csv").read_text()
    assert runs.count("pd-gravity") == 4 and runs.count("pid") >= 4
    with pytest.raises(pamctl.InputError, match="does not name the law 'fails-at-3s'"):
        pamctl.campaign(EXAMPLE / "campaign.yaml", law=[PdGravity, FailsAt3s], out=tmp_path / "x")


def test_tune_improves_the_python_laws_gains(tmp_path):
    res = pamctl.tune(EXAMPLE / "tuning.yaml", law=PdGravity, out=tmp_path / "tune", plots=False)
    assert res["complete"] and res["found"] and res["evaluations"] == 24
    tuned = (tmp_path / "tune" / "tuned.yaml").read_text()
    assert "pd-gravity" in tuned and "kp:" in tuned
    case = {"plant": {"gravity": True, "P2": 2.4}, "simulation": {"duration": 6}, "metrics": {"from": 1}}
    default = pamctl.run(case, law=PdGravity, lyapunov=False)
    kp, kd = res["tuned"]["kp"], res["tuned"]["kd"]
    assert 50 <= kp <= 5000 and 5 <= kd <= 500 and f"kp: [{kp!r}, {kp!r}]" in tuned
    better = pamctl.run(case, law=PdGravity(kp=[kp, kp], kd=[kd, kd]), lyapunov=False)
    assert not default.aborted and not better.aborted
    assert len(better.metrics["rmse"]) == 2 and sum(better.metrics["rmse"]) < 0.5 * sum(default.metrics["rmse"])


def test_the_examples_run_as_their_readme_says(tmp_path):
    env = dict(os.environ)
    out = subprocess.run([sys.executable, str(EXAMPLE / "pd_gravity.py")], env=env, check=True, capture_output=True,
                         text=True).stdout
    assert "PD + gravity" in out and "PD alone" in out and "aborted: False" in out
    out = subprocess.run([sys.executable, str(EXAMPLE / "studies.py"), str(tmp_path / "studies")], env=env,
                         check=True, capture_output=True, text=True).stdout
    assert "campaign: 8 runs, 0 failed" in out and "tune: best objective" in out
    assert (tmp_path / "studies" / "campaign" / "summary.md").exists()
    assert (tmp_path / "studies" / "tune" / "tuned.yaml").exists()
