"""The GrainLearning driver end to end at smoke size: it finishes and returns a posterior whose
particles are what `clumpdem.repose` gives at their parameters."""

import importlib.util

import numpy as np

import clumpdem
from conftest import ROOT, SMOKE

DRIVER = ROOT / "examples" / "python" / "grainlearning_calibration.py"


def load_driver():
    """The example as a module."""
    spec = importlib.util.spec_from_file_location("grainlearning_calibration", DRIVER)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_smoke_calibration_returns_a_posterior(tmp_path):
    gl = load_driver()
    bounds = {"E": (0.3, 0.9), "G": (0.2, 0.8)}
    # the likelihood at least as wide as the smoke pile's scatter (2.65 deg): four samples do not
    # collapse onto one, which would leave the mixture nothing to fit
    runs_csv = tmp_path / "runs.csv"
    r = gl.calibrate(SMOKE, factors=("E", "G"), bounds=bounds, samples=4, iterations=2,
                     pile_sd=2.65, overrides={"seeds": 100}, runs_csv=runs_csv)
    assert r["factors"] == ["E", "G"] and r["iterations_run"] in (1, 2)
    assert len(r["runs"]) == 4 * r["iterations_run"]
    assert len(runs_csv.read_text().strip().splitlines()) == 1 + len(r["runs"])
    w = np.array([p["weight"] for p in r["particles"]])
    assert w.shape == (4,) and np.all(w >= 0) and abs(w.sum() - 1) < 1e-9
    for name, (lo, hi) in bounds.items():
        s = r["posterior"][name]
        a, b = s["interval95"]
        assert lo <= a <= s["mean"] <= b <= hi, (name, s)
        xs = np.array([p[name] for p in r["particles"]])
        assert abs(s["mean"] - w @ xs) < 1e-12
    # a restart reads the runs back instead of running them again, and ends the same
    lines = runs_csv.read_text()
    again = gl.calibrate(SMOKE, factors=("E", "G"), bounds=bounds, samples=4, iterations=2,
                         pile_sd=2.65, overrides={"seeds": 100}, runs_csv=runs_csv)
    assert runs_csv.read_text() == lines
    assert again["posterior"] == r["posterior"] and again["particles"] == r["particles"]
    # the most probable particle's angle is the model's at its parameters, bit for bit
    best = r["particles"][int(np.argmax(w))]
    again = clumpdem.repose(SMOKE, seeds=100, **{"seed_seed.static_friction": best["E"],
                                                 "seed_seed.rolling_friction": best["G"]})
    assert again["angle_deg"] == best["angle_deg"]


def test_weighted_quantiles_of_equal_weights_are_the_sample_quantiles():
    gl = load_driver()
    x = np.arange(1.0, 11.0)
    w = np.full(10, 0.1)
    # midpoint rule: the 0.5 quantile of 1..10 is 5.5, the 0.05 quantile the smallest value
    assert gl.weighted_quantile(x, w, 0.5) == 5.5
    assert gl.weighted_quantile(x, w, 0.05) == 1.0
    assert gl.weighted_quantile(x[::-1], w, 0.95) == 10.0
