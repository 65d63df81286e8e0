"""Calibrate the peanut's seed-seed static and rolling friction (Table 2 factors E and G) to the
measured angle of repose with GrainLearning's iterative Bayesian filter, `clumpdem.repose` as
the model; prints (and with --plot draws) the posterior: mean, 95 % interval, the particles.

    python examples/python/grainlearning_calibration.py --config assets/presets/smoke_repose.toml \
        --samples 12 --iterations 3

(the smoke pile, minutes; without --config it runs the 450-seed peanut-368 preset).

Each iteration runs the model on a table of parameter samples (the first a Halton sequence over
the bounds, the next ones drawn from a Gaussian mixture fitted to the weighted samples), weighs
the samples by the likelihood of the measured angle and resamples: the posterior of the last
iteration is reported. One pile per sample, all on the same random seed.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import threading
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from grainlearning import BayesianCalibration

import clumpdem

ROOT = Path(__file__).resolve().parents[2]
#: The peanut preset the calibration starts from (peanut-368, the clump-aware time step).
PRESET = ROOT / "assets" / "presets" / "calibration_peanut368.toml"
#: The paper's Table 2 (factor letters, names, levels).
TABLE2 = ROOT / "assets" / "paper" / "table2_pb_levels.csv"
#: Config field of each Table 2 factor.
FIELDS = {
    "A": "seed_material.poisson_ratio",
    "B": "seed_material.shear_modulus",
    "C": "seed_seed.restitution",
    "D": "seed_steel.restitution",
    "E": "seed_seed.static_friction",
    "F": "seed_steel.static_friction",
    "G": "seed_seed.rolling_friction",
    "H": "seed_steel.rolling_friction",
}
#: The measured angle of repose (deg), the paper's target.
MEASURED_ANGLE = 24.57


class AngleCalibration(BayesianCalibration):
    """GrainLearning's Bayesian calibration with the sample errors taken relative to the measured
    angle: its own divide by the range of the observations, zero for a single measured angle."""

    def compute_errors(self):
        """Mean absolute relative error of each sample, and the posterior-weighted ensemble error."""
        obs = np.asarray(self.system.obs_data, dtype=float).ravel()
        sim = np.asarray(self.system.sim_data, dtype=float).reshape(self.system.num_samples, -1)
        self.error_array = np.mean(np.abs(sim - obs) / np.abs(obs), axis=1)
        self.gl_errors.append(float(self.error_array @ self.inference.posterior))


def table2_levels() -> Dict[str, Tuple[float, float]]:
    """Low and high level of each Table 2 factor."""
    with open(TABLE2, newline="") as f:
        return {r["factor"]: (float(r["low"]), float(r["high"])) for r in csv.DictReader(f)}


def weighted_quantile(values: np.ndarray, weights: np.ndarray, q: float) -> float:
    """The q-quantile of a weighted sample (linear in the cumulative weight at the sample midpoints)."""
    order = np.argsort(values)
    v, w = values[order], weights[order]
    cum = np.cumsum(w) - 0.5 * w
    return float(np.interp(q * w.sum(), cum, v))


def posterior_summary(names: Sequence[str], params: np.ndarray, weights: np.ndarray) -> dict:
    """Mean, standard deviation and 95 % interval of each parameter under the weights."""
    w = weights / weights.sum()
    out = {}
    for k, name in enumerate(names):
        x = params[:, k]
        mean = float(w @ x)
        out[name] = {
            "field": FIELDS[name],
            "mean": mean,
            "sd": float(np.sqrt(w @ (x - mean) ** 2)),
            "interval95": [weighted_quantile(x, w, 0.025), weighted_quantile(x, w, 0.975)],
        }
    return out


def calibrate(
    config=PRESET,
    *,
    target: float = MEASURED_ANGLE,
    factors: Sequence[str] = ("E", "G"),
    bounds: Optional[Dict[str, Tuple[float, float]]] = None,
    samples: int = 12,
    iterations: int = 3,
    ess_target: float = 0.3,
    pile_sd: Optional[float] = None,
    replicates: int = 1,
    threads: int = 2,
    overrides: Optional[dict] = None,
    runs_csv: Optional[Path] = None,
) -> dict:
    """Run GrainLearning's iterative Bayesian filter on `clumpdem.repose`; the posterior.

    `bounds` default to Table 2's low and high levels; `overrides` (dotted keys) apply to every
    run; each sample's angle is the mean of `replicates` piles (seeds `seed`, `seed + 1`, ...);
    `threads` samples run at a time (the GIL is released while they run). Every run is
    appended to `runs_csv` when given, as it ends; the runs already there are not run again
    (the samples of a restarted calibration are the same: Halton, then a seeded mixture).

    The filter's likelihood is normal with variance `sigma * target^2` (GrainLearning's SMC),
    `sigma` chosen for the target effective sample size. It takes the model as exact: with
    `pile_sd` (deg, the scatter of a sample's angle from pile to pile) `sigma` is kept at or
    above `(pile_sd / target)^2`, so that a sample is not preferred for the luck of its pile.
    """
    levels = table2_levels()
    bounds = {f: (bounds or {}).get(f, levels[f]) for f in factors}
    unknown = [f for f in factors if f not in FIELDS]
    if unknown:
        raise ValueError(f"factors {unknown}: allowed {', '.join(FIELDS)}")
    overrides = dict(overrides or {})
    runs: List[dict] = []
    last: Dict[str, np.ndarray] = {}
    done = read_runs(runs_csv, factors)
    lock = threading.Lock()

    def run(iteration: int, point: np.ndarray) -> dict:
        key = tuple(float(v) for v in point)
        if key in done:
            return done[key]
        sets = {FIELDS[f]: v for f, v in zip(factors, key)}
        r = clumpdem.repose(config, replicates=replicates, threads=1, **overrides, **sets)
        row = {"iteration": iteration, **dict(zip(factors, key)),
               "angle_deg": r["angle_deg"], "wall_time_s": r["wall_time_s"]}
        if runs_csv is not None:
            with lock:
                append_row(runs_csv, row)
        return row

    def model(calibration: BayesianCalibration) -> None:
        params = np.array(calibration.system.param_data, dtype=float)
        it = calibration.curr_iter
        with ThreadPoolExecutor(max_workers=threads) as pool:
            rows = list(pool.map(lambda p: run(it, p), params))
        runs.extend(rows)
        angles = np.array([r["angle_deg"] for r in rows])
        last["params"], last["angles"] = params, angles
        calibration.system.set_sim_data(angles.reshape(-1, 1, 1))

    calibration = AngleCalibration.from_dict({
        "num_iter": iterations,
        "callback": model,
        "system": {
            "param_names": list(factors),
            "param_min": [bounds[f][0] for f in factors],
            "param_max": [bounds[f][1] for f in factors],
            "num_samples": samples,
            "obs_data": [target],
            "ctrl_data": [1.0],
            "obs_names": ["angle_deg"],
            "ctrl_name": "pile",
            "sim_name": "repose",
            **sigma_bounds(pile_sd, target),
        },
        "inference": {
            "Bayes_filter": {"ess_target": ess_target},
            "sampling": {"max_num_components": 2, "random_state": 0, "slice_sampling": True},
        },
        "save_fig": -1,
    })
    start = time.perf_counter()
    calibration.run()
    weights = np.asarray(calibration.inference.posterior, dtype=float)
    params = last["params"]
    return {
        "target_deg": target,
        "factors": list(factors),
        "bounds": {f: list(bounds[f]) for f in factors},
        "samples": samples,
        "replicates": replicates,
        "pile_sd_deg": pile_sd,
        "iterations_run": len({r["iteration"] for r in runs}),
        "sigma": float(np.ravel(calibration.system.sigma_max)[0]),
        "posterior": posterior_summary(factors, params, weights),
        "particles": [{**dict(zip(factors, p.tolist())), "angle_deg": float(a), "weight": float(w)}
                      for p, a, w in zip(params, last["angles"], weights)],
        "runs": runs,
        "wall_time_s": time.perf_counter() - start,
    }


def sigma_bounds(pile_sd: Optional[float], target: float) -> dict:
    """GrainLearning's bounds on sigma for a pile-to-pile scatter `pile_sd` (deg), or none."""
    if pile_sd is None:
        return {}
    floor = (pile_sd / target) ** 2
    return {"sigma_lower_bound": floor, "sigma_tol": 0.5 * floor}


def read_runs(path: Optional[Path], factors: Sequence[str]) -> Dict[tuple, dict]:
    """The runs of a runs CSV by their parameter values (empty without one)."""
    if path is None or not path.exists():
        return {}
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    num = lambda r: {k: (int(v) if k == "iteration" else float(v)) for k, v in r.items()}
    return {tuple(float(r[f]) for f in factors): num(r) for r in rows}


def append_row(path: Path, row: dict) -> None:
    """Append one run to a CSV file (with a header when the file is new)."""
    new = not path.exists()
    with open(path, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(row))
        if new:
            w.writeheader()
        w.writerow(row)


def plot(result: dict, path: Path) -> None:
    """The particles of the last iteration in the plane of the first two factors, sized by weight."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    a, b = result["factors"][:2]
    pts = result["particles"]
    w = np.array([p["weight"] for p in pts])
    fig, ax = plt.subplots(figsize=(5, 4))
    runs = result["runs"]
    ax.scatter([r[a] for r in runs], [r[b] for r in runs], s=8, c="0.75", label="all runs")
    sc = ax.scatter([p[a] for p in pts], [p[b] for p in pts], s=20 + 400 * w / w.max(),
                    c=[p["angle_deg"] for p in pts], cmap="viridis", edgecolors="k",
                    label="last iteration (size: weight)")
    fig.colorbar(sc, label="angle of repose (deg)")
    for name, setter in ((a, ax.axvline), (b, ax.axhline)):
        s = result["posterior"][name]
        setter(s["mean"], color="C3")
        for x in s["interval95"]:
            setter(x, color="C3", ls="--", lw=0.8)
    ax.set_xlabel(f"{a}: {result['posterior'][a]['field']}")
    ax.set_ylabel(f"{b}: {result['posterior'][b]['field']}")
    ax.set_title(f"GrainLearning posterior, target {result['target_deg']} deg")
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def report(result: dict) -> str:
    """The posterior in words, one line per parameter."""
    lines = [f"GrainLearning posterior for {result['target_deg']} deg "
             f"({result['samples']} samples x {result['iterations_run']} iterations, "
             f"{result['replicates']} pile(s) per sample, "
             f"{len(result['runs'])} piles, {result['wall_time_s']:.0f} s):"]
    for name, s in result["posterior"].items():
        lo, hi = s["interval95"]
        lines.append(f"  {name} ({s['field']}): mean {s['mean']:.3f}, sd {s['sd']:.3f}, "
                     f"95 % interval {lo:.3f} .. {hi:.3f}")
    return "\n".join(lines)


def parse_bounds(texts: Sequence[str]) -> Dict[str, Tuple[float, float]]:
    """`E=0.2:0.9` assignments as bounds."""
    out = {}
    for t in texts:
        name, _, rng = t.partition("=")
        lo, _, hi = rng.partition(":")
        try:
            out[name.strip()] = (float(lo), float(hi))
        except ValueError:
            raise SystemExit(f"--bounds {t!r}: expected LETTER=LOW:HIGH, e.g. E=0.2:0.9") from None
    return out


def check_settings(path: Path, settings: dict) -> None:
    """Record the settings the runs CSV beside `path` belongs to; refuse other settings."""
    text = json.dumps({k: str(v) for k, v in settings.items() if k not in ("plot", "threads")},
                      indent=1, sort_keys=True)
    if path.exists() and path.read_text() != text:
        raise SystemExit(f"{path}: the runs beside it were made with other settings; "
                         "choose another --out or remove them")
    path.write_text(text)


def toml_value(assignment: str) -> Tuple[str, object]:
    """`path=value` as the path and the value read as TOML (a bare word is text)."""
    key, _, text = assignment.partition("=")
    try:
        return key.strip(), tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return key.strip(), text.strip()


def main(argv: Optional[Sequence[str]] = None) -> int:
    """The command line of the driver."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default=str(PRESET), help="repose config (TOML)")
    p.add_argument("--seeds", type=int, help="seeds per pile (overrides the config)")
    p.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="a config field for every run, e.g. cylinder.lift_speed=0.2 (TOML value)")
    p.add_argument("--factors", default="E,G", help="Table 2 letters to calibrate")
    p.add_argument("--bounds", action="append", default=[], metavar="L=LOW:HIGH",
                   help="prior bounds of a factor (default: Table 2 low..high)")
    p.add_argument("--target", type=float, default=MEASURED_ANGLE, help="measured angle (deg)")
    p.add_argument("--samples", type=int, default=12, help="samples per iteration")
    p.add_argument("--iterations", type=int, default=3, help="iterations at most")
    p.add_argument("--replicates", type=int, default=1, help="piles per sample (their mean angle)")
    p.add_argument("--pile-sd", type=float, help="pile-to-pile sd of the angle (deg): the likelihood's width at least this")
    p.add_argument("--threads", type=int, default=2, help="samples at a time")
    p.add_argument("--out", type=Path, help="write the result (JSON) here, and the runs beside it "
                   "as CSV as they end (a restart with the same arguments reuses them)")
    p.add_argument("--plot", type=Path, help="draw the particles here (PNG, needs matplotlib)")
    a = p.parse_args(argv)
    overrides = dict(toml_value(s) for s in a.set)
    if a.seeds is not None:
        overrides["seeds"] = a.seeds
    runs_csv = a.out.with_suffix(".runs.csv") if a.out else None
    if runs_csv is not None:
        check_settings(runs_csv.with_suffix(".settings.json"), {**vars(a), "overrides": overrides})
    result = calibrate(a.config, target=a.target, factors=a.factors.split(","),
                       bounds=parse_bounds(a.bounds), samples=a.samples,
                       iterations=a.iterations, pile_sd=a.pile_sd, replicates=a.replicates,
                       threads=a.threads, overrides=overrides,
                       runs_csv=runs_csv)
    print(report(result))
    if a.out:
        a.out.write_text(json.dumps(result, indent=1))
    if a.plot:
        plot(result, a.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
