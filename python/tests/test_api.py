"""The Python API against the command line and against closed-form numbers."""

import math
import threading
import time
import _thread

import numpy as np
import pytest

import clumpdem
from conftest import ROOT, SMOKE, SMOKE_SEEDS, cli, cli_json

TABLE7 = ROOT / "assets" / "paper" / "table7_bbd_runs_corrected.csv"


def without_wall_times(summary: dict) -> dict:
    """A repose summary without its wall-clock times (the only fields that vary run to run)."""
    s = {k: v for k, v in summary.items() if k != "wall_time_s"}
    s["replicates"] = [{k: v for k, v in r.items() if k != "wall_time_s"} for r in s["replicates"]]
    return s


def test_repose_equals_the_command_line_bit_for_bit():
    py = clumpdem.repose(SMOKE, seeds=SMOKE_SEEDS)
    cl = cli_json("repose", "--config", str(SMOKE), "--set", f"seeds={SMOKE_SEEDS}", "--json")
    assert py["seeds"] == SMOKE_SEEDS and len(py["replicates"]) == 1
    assert without_wall_times(py) == without_wall_times(cl)
    assert math.isfinite(py["angle_deg"]) and 5.0 < py["angle_deg"] < 60.0


def test_config_from_a_dict_equals_the_file_with_overrides():
    text = SMOKE.read_text()
    import tomllib

    as_dict = tomllib.loads(text)
    as_dict["seeds"] = 20
    as_dict["seed_seed"] = {"static_friction": 0.55}
    a = clumpdem.repose_config(as_dict)
    b = clumpdem.repose_config(SMOKE, seeds=20, **{"seed_seed.static_friction": 0.55})
    assert a == b
    assert "static_friction = 0.55" in a
    # what the command line prints for the same file and --set
    p = cli("repose", "--config", str(SMOKE), "--set", "seeds=20",
            "--set", "seed_seed.static_friction=0.55", "--print-config")
    assert p.returncode == 0 and p.stdout.strip() == b.strip()


@pytest.mark.parametrize(
    "override, words",
    [
        ({"cylinder.lift_speed": -0.05}, ["cylinder.lift_speed", "(0, inf)"]),
        ({"seed_seed.rolling_friction": -1.0}, ["seed_seed.rolling_friction"]),
        ({"cylinder.lift_sped": 0.05}, ["lift_sped", "cylinder.lift_sped"]),
        ({"seeds": 0}, ["seeds", "[1, 1000000]"]),
        ({"cylinder.lift_speed": "fast"}, ["cylinder.lift_speed"]),
    ],
)
def test_a_bad_field_raises_value_error_naming_it(override, words):
    with pytest.raises(ValueError) as e:
        clumpdem.repose(SMOKE, **override)
    for w in words:
        assert w in str(e.value), str(e.value)


def test_a_range_error_reads_as_on_the_command_line():
    with pytest.raises(ValueError) as e:
        clumpdem.repose(SMOKE, **{"cylinder.lift_speed": -0.05})
    p = cli("repose", "--config", str(SMOKE), "--set", "cylinder.lift_speed=-0.05")
    assert p.returncode == 1 and str(e.value) in p.stderr


def test_a_missing_config_file_is_named():
    with pytest.raises(ValueError, match="repose config /no/such.toml: not found"):
        clumpdem.repose("/no/such.toml")


def test_the_gil_is_released_while_it_simulates():
    ticks = []
    running = threading.Event()
    stop = threading.Event()

    def count():
        running.set()
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.002)

    t = threading.Thread(target=count)
    t.start()
    running.wait()
    start = time.perf_counter()
    clumpdem.repose(SMOKE, seeds=SMOKE_SEEDS)
    end = time.perf_counter()
    stop.set()
    t.join()
    during = [x for x in ticks if start < x < end]
    # a held GIL lets the counter tick at most once or twice in the whole run
    assert end - start > 0.2
    assert len(during) > 20, (len(during), end - start)


def test_ctrl_c_stops_a_run_and_the_next_run_works():
    timer = threading.Timer(0.3, _thread.interrupt_main)
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        clumpdem.repose(SMOKE, seeds=200)
    stopped_after = time.perf_counter() - start
    timer.join()
    assert stopped_after < 5.0, stopped_after
    assert clumpdem.repose(SMOKE, seeds=SMOKE_SEEDS)["seeds"] == SMOKE_SEEDS


def test_clump_equals_the_command_line():
    c = clumpdem.clump((17.16, 8.09, 7.41), 368)
    cl = cli_json("clump", "--dims", "17.16,8.09,7.41", "--shape", "peanut", "--spheres", "368", "--json")
    assert c.spheres.shape == (368, 4) and c.spheres.dtype == np.float64
    assert c.surface.shape == (368,) and c.surface.dtype == np.bool_
    assert c.inertia.shape == (3,) and c.inertia.dtype == np.float64
    assert len(c) == 368
    assert c.mass == cl["mass_kg"]
    assert list(c.inertia) == cl["inertia_kg_m2"]
    drop = lambda r: {k: v for k, v in r.items() if k != "build_seconds"}
    assert drop(c.report) == drop(cl)


def test_clump_written_reads_back(tmp_path):
    c = clumpdem.clump((17.16, 8.09, 7.41), 50, shape="ellipsoid")
    path = tmp_path / "c.csv"
    c.write(path)
    back = clumpdem.Clump.read(path)
    np.testing.assert_allclose(back.spheres, c.spheres, rtol=1e-12, atol=1e-15)
    assert back.mass == pytest.approx(c.mass, rel=1e-12)


def test_clump_bad_input_names_the_field():
    with pytest.raises(ValueError, match="dims_mm B"):
        clumpdem.clump((17.0, -1.0, 7.0), 10)
    with pytest.raises(ValueError, match="shape"):
        clumpdem.clump((17.0, 8.0, 7.0), 10, shape="cube")
    with pytest.raises(ValueError, match="spheres"):
        clumpdem.clump((17.0, 8.0, 7.0), 0)


def resting_sphere(radius=0.004, density=1390.0):
    """A sphere of the peanut material resting on a steel floor."""
    sim = clumpdem.Simulation({"domain": {"min": [-0.05, -0.05, -0.01], "max": [0.05, 0.05, 0.1]},
                               "time_step": 2e-5, "skin": 0.001})
    sim.add_material("peanut")
    sim.add_material("steel")
    pair = lambda b: {"a": "peanut", "b": b, "restitution": 0.3, "static_friction": 0.5,
                      "rolling_friction": 0.1, "cohesion": 0.0}
    sim.set_interaction(pair("peanut"))
    sim.set_interaction(pair("steel"))
    c = clumpdem.Clump.sphere(radius, density)
    t = sim.add_seed_type("ball", c, "peanut")
    floor = sim.add_wall("floor", {"kind": "plane", "point": [0, 0, 0], "normal": [0, 0, 1]}, "steel")
    sim.add_seed(t, [0.0, 0.0, 1.001 * radius])
    return sim, c, floor


def test_a_resting_sphere_carries_its_weight_with_the_hertz_overlap():
    sim, c, floor = resting_sphere()
    steps = sim.run_for(0.3)
    assert steps == round(0.3 / 2e-5) and sim.time == pytest.approx(0.3)
    pos = sim.positions()
    assert pos.shape == (1, 3) and pos.dtype == np.float64
    assert sim.velocities().shape == (1, 3) and sim.orientations().shape == (1, 4)
    assert sim.ids().dtype == np.int64
    con = sim.contacts()
    assert set(con) == {"seed", "partner_seed", "partner_part", "point", "normal", "overlap", "normal_force"}
    assert con["point"].shape == (1, 3) and con["partner_part"][0] == floor and con["partner_seed"][0] == -1
    weight = c.mass * 9.81
    # the floor pushes with the weight (the seed is at rest), and the seed on the floor with it
    assert con["normal_force"][0] == pytest.approx(weight, rel=1e-3)
    assert sim.part_force(floor)[2] == pytest.approx(-weight, rel=1e-3)
    # Hertz (Johnson, Contact Mechanics, section 4.2): F = 4/3 E* sqrt(R) d^1.5, 1/E* = sum (1 - nu^2)/E
    e_seed, e_steel = 2 * 6e6 * 1.4, 2 * 7e10 * 1.3
    e_star = 1 / ((1 - 0.4**2) / e_seed + (1 - 0.3**2) / e_steel)
    r = c.spheres[0, 3]
    d = (3 * weight / (4 * e_star * math.sqrt(r))) ** (2 / 3)
    assert con["overlap"][0] == pytest.approx(d, rel=1e-3)
    assert pos[0, 2] == pytest.approx(r - d, rel=1e-6)


def test_simulation_bad_input_names_the_field():
    with pytest.raises(ValueError, match="time_step"):
        clumpdem.Simulation({"time_step": -1.0})
    with pytest.raises(ValueError, match="domain.mux"):
        clumpdem.Simulation({"domain": {"mux": [0, 0, 0]}})
    sim = clumpdem.Simulation()
    with pytest.raises(ValueError, match="density"):
        sim.add_material({"name": "x", "shear_modulus": 1e6, "poisson_ratio": 0.3})
    sim.add_material("steel")
    with pytest.raises(ValueError, match=r"factories\[0\]"):
        sim.add_factory(0, {"region": {"kind": "box", "min": [0, 0, 0], "max": [1, 1, 1]}, "rate": 1.0})


def test_doe_fit_equals_the_command_line():
    cl = cli_json("doe", "fit", "--design", "bbd", "--data", str(TABLE7), "--json")
    py = clumpdem.doe.fit(TABLE7, "bbd")
    assert py == cl

    class Frame:
        """A table with `to_csv`, as a pandas DataFrame has."""

        def to_csv(self, index=False):
            return TABLE7.read_text()

    assert clumpdem.doe.fit(Frame(), "bbd") == cl
    assert set(py["anova"]) >= {"E", "G", "H"}
    with pytest.raises(ValueError, match="design"):
        clumpdem.doe.fit(TABLE7, "latin")


def test_a_factory_fills_and_a_gate_counts_every_seed_that_fell_through():
    sim = clumpdem.Simulation({"domain": {"min": [-0.1, -0.1, -0.01], "max": [0.1, 0.1, 0.2]},
                               "time_step": 5e-5, "skin": 1e-3})
    sim.add_material("peanut")
    sim.add_material("steel")
    for b, e, mu, mu_r in (("peanut", 0.6, 0.43, 0.50), ("steel", 0.485, 0.53, 0.12)):
        sim.set_interaction({"a": "peanut", "b": b, "restitution": e, "static_friction": mu,
                             "rolling_friction": mu_r, "cohesion": 0.0})
    ball = sim.add_seed_type("ball", clumpdem.Clump.sphere(0.004, 1390.0), "peanut")
    sim.add_wall("floor", {"kind": "plane", "point": [0, 0, 0], "normal": [0, 0, 1]}, "steel")
    f = sim.add_factory(ball, {"region": {"kind": "box", "min": [-0.02, -0.02, 0.06],
                                          "max": [0.02, 0.02, 0.08]},
                               "rate": 1000.0, "total": 10})
    gate = sim.add_sensor("gate", {"kind": "plane", "point": [0, 0, 0.04], "normal": [0, 0, 1]})
    sim.run_for(0.2)
    assert sim.factory_created(f) == 10 and sim.seed_count == 10
    below = int((sim.positions()[:, 2] < 0.04).sum())
    ev = sim.sensor_events(gate)
    assert below > 0 and len(ev["seed"]) == below
    assert ev["position"].shape == (below, 3) and ev["time"].dtype == np.float64
    # a crossing is interpolated inside its step: the centre is on the gate plane (to g dt^2)
    np.testing.assert_allclose(ev["position"][:, 2], 0.04, atol=1e-6)
    assert sim.spheres().shape == (10, 5)
    assert len(sim.left_domain()["seed"]) == 0
