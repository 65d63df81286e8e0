#!/usr/bin/env python3
"""Side-by-side comparison of clumpdem and LIGGGHTS 3.8 on the hollow-cylinder repose scene.

The same scene (same clump spheres, mass and inertia, materials, Hertz-Mindlin with
constant-directional-torque rolling friction `cdt`, the same time step and the same steps) run
by both codes in one go; the physics is checked first (settled bed height in the cylinder before
the lift, final angle of repose, both measured by OUR measurement `clumpdem::measure`), then the
speed is quoted (loop time, steps, sphere-steps per second, ratio ours / LIGGGHTS). The host's
speed drifts: for a ratio, run pairs back to back (`--first-replicate k`, one replicate each).

What it does, for each clump size (`--spheres 11,20`):
  1. `examples/peer_scene clump` writes the peanut chain as `x,y,z,r` CSV and reports the mass and
     inertia of the sphere union; this file is the single source for both codes.
  2. fills `in.repose.template` (LIGGGHTS input), writes the sphere template file and an STL of
     the open cylinder, runs LIGGGHTS on one rank, converts the bed and final dumps to sphere CSVs
     and measures them with `examples/peer_scene measure`.
  3. runs our side (`examples/peer_scene run`, on rayon's pool: both cores unless
     RAYON_NUM_THREADS says otherwise) with the same dt and schedule, one replicate after the
     other so that no two timed runs share the cores. Both sides are timed over the step loop
     alone (LIGGGHTS's "Loop time", our `loop_time_s`).
  4. prints a table and writes `OUT/results.json`.

Nothing is installed: if `liggghts` is missing the script prints the install command and exits 2.
Deterministic: fixed RNG seeds on both sides (replicate k uses seed 1 + k here, the k-th prime
above 15,485,000 there). Standard library only.

Run (from the repository root, after `cargo build --release --example peer_scene`):
    python3 benches/peers/run.py                          # 11 spheres, 1 + 1 replicates, 3 s
    python3 benches/peers/run.py --spheres 11,20 --ours-replicates 3 --liggghts-replicates 1
    python3 benches/peers/run.py --quick                  # 0.4 s smoke test of the pipeline
"""

import argparse
import json
import math
import os
import re
import resource
import shutil
import string
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
PEER = os.path.join(ROOT, "target", "release", "examples", "peer_scene")

# The scene: the paper's calibrated optimum and set-up (assets/presets/peanut_verification.toml).
SEED = dict(density=1390.0, shear=6.0e6, nu=0.4)
STEEL = dict(shear=7.0e10, nu=0.3)
COEFF = dict(e_ss=0.6, e_sw=0.485, mu_ss=0.43, mu_sw=0.53, mur_ss=0.50, mur_sw=0.12)
CYL_R, CYL_H = 0.040, 0.150
INSERT = dict(radius=0.028, zlo=0.16, zhi=0.24, vz=-1.0, rate=2000.0, seeds=450)
RAYLEIGH_FRACTION = 0.25
SKIN_FRACTION = 0.5  # Verlet skin / smallest sphere radius (ReposeConfig default)


def die(msg, code=1):
    print(msg, file=sys.stderr)
    sys.exit(code)


def check_tools():
    exe = shutil.which("liggghts")
    if exe is None:
        die(
            "LIGGGHTS 3.8 not found (binary `liggghts`). Install it yourself with:\n"
            "    apt-get update && apt-get install -y liggghts\n"
            "then run this script again (it installs nothing).",
            2,
        )
    if not os.path.exists(PEER):
        die(
            f"{PEER} missing; build it with:\n"
            f"    cd {ROOT} && cargo build --release --example peer_scene",
            2,
        )
    # `-h` still writes log.liggghts into its working directory: run it in the temp folder
    ver = subprocess.run([exe, "-log", "none", "-h"], capture_output=True, text=True,
                         cwd=tempfile.gettempdir()).stdout.splitlines()
    return exe, next((l for l in ver if "Version" in l), "LIGGGHTS (version unknown)")


def primes_above(n, count):
    out, k = [], n + 1
    while len(out) < count:
        if k > 1 and all(k % d for d in range(2, int(math.isqrt(k)) + 1)):
            out.append(k)
        k += 1
    return out


def rayleigh_step(r):
    """Rayleigh time step of a peanut sphere of radius r (same formula as src/material.rs)."""
    return math.pi * r * math.sqrt(SEED["density"] / SEED["shear"]) / (0.1631 * SEED["nu"] + 0.8766)


def write_cylinder_stl(path, radius, height, segments=96):
    """Open vertical cylinder (no caps) as an ASCII STL, inner normals."""
    with open(path, "w") as f:
        f.write("solid cylinder\n")
        for k in range(segments):
            a0, a1 = 2 * math.pi * k / segments, 2 * math.pi * (k + 1) / segments
            p0 = (radius * math.cos(a0), radius * math.sin(a0))
            p1 = (radius * math.cos(a1), radius * math.sin(a1))
            am = 0.5 * (a0 + a1)
            n = (-math.cos(am), -math.sin(am), 0.0)
            quads = [
                ((p0[0], p0[1], 0.0), (p1[0], p1[1], 0.0), (p1[0], p1[1], height)),
                ((p0[0], p0[1], 0.0), (p1[0], p1[1], height), (p0[0], p0[1], height)),
            ]
            for tri in quads:
                f.write(f"  facet normal {n[0]:.9e} {n[1]:.9e} {n[2]:.9e}\n    outer loop\n")
                for v in tri:
                    f.write(f"      vertex {v[0]:.9e} {v[1]:.9e} {v[2]:.9e}\n")
                f.write("    endloop\n  endfacet\n")
        f.write("endsolid cylinder\n")


def read_csv_spheres(path):
    rows = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line and not line.startswith(("x", "#")):
                rows.append([float(v) for v in line.split(",")])
    return rows


def dump_to_csv(dump, csv):
    """Last snapshot of a LIGGGHTS `custom id x y z radius` dump -> x,y,z,r CSV."""
    with open(dump) as f:
        lines = f.read().splitlines()
    starts = [i for i, l in enumerate(lines) if l.startswith("ITEM: TIMESTEP")]
    if not starts:
        die(f"{dump}: no snapshot")
    snap = lines[starts[-1]:]
    step = int(snap[1])
    head = next(i for i, l in enumerate(snap) if l.startswith("ITEM: ATOMS"))
    cols = snap[head].split()[2:]
    ix = [cols.index(c) for c in ("x", "y", "z", "radius")]
    n = 0
    with open(csv, "w") as out:
        out.write("x,y,z,r\n")
        for l in snap[head + 1:]:
            v = l.split()
            if len(v) == len(cols):
                out.write(",".join(v[i] for i in ix) + "\n")
                n += 1
    return step, n


def child_cpu():
    u = resource.getrusage(resource.RUSAGE_CHILDREN)
    return u.ru_utime + u.ru_stime


def peer(*args):
    r = subprocess.run([PEER, *map(str, args)], capture_output=True, text=True,
                       env=dict(os.environ, RUST_BACKTRACE="0"))
    if r.returncode != 0:
        die(f"peer_scene {' '.join(map(str, args))} failed:\n{r.stderr}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def schedule(dt, a):
    n_lift = round(a.t_lift / dt)
    n_total = round(a.t_end / dt)
    n_liftsteps = round(a.lift_height / a.lift_speed / dt)
    n_rest = n_total - n_lift - n_liftsteps
    if n_rest < 0:
        die("t_lift + lift_height / lift_speed > t_end")
    return n_lift, n_liftsteps, n_rest, n_total


def run_liggghts(exe, clump, dt, sched, a, rep, wd):
    os.makedirs(wd, exist_ok=True)
    n_lift, n_liftsteps, n_rest, n_total = sched
    tpl = os.path.join(wd, "clump.txt")
    with open(tpl, "w") as f:
        for x, y, z, r in read_csv_spheres(clump["file"]):
            f.write(f"{x:.9e} {y:.9e} {z:.9e} {r:.9e}\n")
    stl = os.path.join(wd, "cylinder.stl")
    write_cylinder_stl(stl, CYL_R, CYL_H)
    seeds = primes_above(15_485_000 + 1000 * rep, 4)
    ins_every = max(1, round(0.0025 / dt))  # 5 clumps per insertion at 2000 /s
    youngs = lambda m: 2.0 * m["shear"] * (1.0 + m["nu"])
    fields = dict(
        log=os.path.join(wd, "log.liggghts"),
        skin=f"{SKIN_FRACTION * clump['min_radius_m']:.9e}",
        youngs_seed=f"{youngs(SEED):.9e}", youngs_steel=f"{youngs(STEEL):.9e}",
        nu_seed=SEED["nu"], nu_steel=STEEL["nu"], **COEFF,
        dt=f"{dt:.12e}", stl=stl, tpl=tpl, density=SEED["density"],
        nspheres=clump["spheres"], mass=f"{clump['mass_kg']:.12e}",
        ixx=f"{clump['inertia_kgm2'][0]:.12e}", iyy=f"{clump['inertia_kgm2'][1]:.12e}",
        izz=f"{clump['inertia_kgm2'][2]:.12e}",
        seed_tpl=seeds[0], seed_pdd=seeds[1], seed_ins=seeds[2],
        ins_radius=INSERT["radius"], ins_zlo=INSERT["zlo"], ins_zhi=INSERT["zhi"],
        seeds=INSERT["seeds"], rate=INSERT["rate"], ins_every=ins_every, vz=INSERT["vz"],
        thermo_every=max(1, n_total // 20),
        n_lift=n_lift, n_liftsteps=n_liftsteps, n_rest=n_rest, n_total=n_total,
        lift_speed=a.lift_speed,
        bed_dump=os.path.join(wd, "bed.dump"), final_dump=os.path.join(wd, "final.dump"),
    )
    with open(os.path.join(HERE, "in.repose.template")) as f:
        text = string.Template(f.read()).substitute(fields)
    inp = os.path.join(wd, "in.repose")
    with open(inp, "w") as f:
        f.write(text)
    for d in ("bed.dump", "final.dump"):
        if os.path.exists(os.path.join(wd, d)):
            os.remove(os.path.join(wd, d))
    t0, c0 = time.perf_counter(), child_cpu()
    r = subprocess.run([exe, "-in", inp, "-echo", "none", "-nocite"], cwd=wd,
                       capture_output=True, text=True)
    wall, cpu = time.perf_counter() - t0, child_cpu() - c0
    with open(os.path.join(wd, "screen.txt"), "w") as f:
        f.write(r.stdout + r.stderr)
    if r.returncode != 0 or "ERROR" in r.stdout:
        die(f"LIGGGHTS failed (see {wd}/screen.txt):\n" + (r.stdout + r.stderr)[-2000:])
    loops = [(float(m.group(1)), int(m.group(2)), int(m.group(3))) for m in re.finditer(
        r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps with (\d+) atoms", r.stdout)]
    loop_time = sum(l[0] for l in loops)
    steps = sum(l[1] for l in loops)
    atoms = loops[-1][2] if loops else 0
    bed_step, _ = dump_to_csv(fields["bed_dump"], os.path.join(wd, "bed.csv"))
    fin_step, n_sph = dump_to_csv(fields["final_dump"], os.path.join(wd, "final.csv"))
    if bed_step != n_lift or fin_step != n_total:
        die(f"LIGGGHTS dumps at steps {bed_step}, {fin_step}; expected {n_lift}, {n_total}")
    m = peer("measure", "--spheres", os.path.join(wd, "final.csv"),
             "--bed", os.path.join(wd, "bed.csv"))
    return dict(code="liggghts", replicate=rep, steps=steps, time_step_s=dt,
                wall_time_s=wall, loop_time_s=loop_time, cpu_time_s=cpu,
                clump_spheres=clump["spheres"], spheres_final=n_sph, atoms=atoms,
                sphere_steps_per_s=INSERT["seeds"] * clump["spheres"] * steps / loop_time,
                bed=m["bed"], final=m["final"])


def run_ours(clump, dt, sched, a, rep, wd):
    c0 = child_cpu()
    r = peer("run", "--clump", clump["file"], "--seed", 1 + rep, "--dt", repr(dt),
             "--t-lift", a.t_lift, "--t-end", a.t_end, "--lift-speed", a.lift_speed,
             "--lift-height", a.lift_height, "--attractive", a.attractive,
             "--sleep-speed", a.sleep_speed, "--out", wd)
    if r["steps"] != sched[3] or r["lift_step"] != sched[0]:
        die(f"our steps {r['steps']} (lift at {r['lift_step']}) != schedule {sched}")
    r["replicate"] = rep
    r["cpu_time_s"] = child_cpu() - c0
    return r


def mean_sd(xs):
    xs = [x for x in xs if x is not None and not math.isnan(x)]
    if not xs:
        return float("nan"), float("nan")
    m = sum(xs) / len(xs)
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1)) if len(xs) > 1 else float("nan")
    return m, sd


def summary(runs):
    g = lambda f: [f(r) for r in runs]
    ang = g(lambda r: r["final"].get("angle_deg", float("nan")))
    return dict(
        n=len(runs),
        wall=mean_sd(g(lambda r: r.get("loop_time_s", r["wall_time_s"])))[0],
        steps=runs[0]["steps"],
        rate=mean_sd(g(lambda r: r["sphere_steps_per_s"]))[0],
        cpu=mean_sd(g(lambda r: r["cpu_time_s"]))[0],
        cpu_rate=mean_sd(g(lambda r: INSERT["seeds"] * r["clump_spheres"] * r["steps"]
                           / r["cpu_time_s"]))[0],
        bed=mean_sd(g(lambda r: r["bed"]["bed_height_centroid_m"] * 1e3)),
        top=mean_sd(g(lambda r: r["bed"]["bed_top_p95_m"] * 1e3)),
        angle=mean_sd(ang),
        angle_views_sd=mean_sd(g(lambda r: r["final"].get("angle_sd_deg", float("nan"))))[0],
        height=mean_sd(g(lambda r: r["final"].get("pile_height_m", float("nan")) * 1e3)),
        angles=ang,
    )


def fmt(ms, d=1):
    m, sd = ms
    return f"{m:.{d}f}" + ("" if math.isnan(sd) else f" +- {sd:.{d}f}")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--spheres", default="11", help="clump sizes, comma separated (11,20)")
    p.add_argument("--ours-replicates", type=int, default=1)
    p.add_argument("--liggghts-replicates", type=int, default=1)
    p.add_argument("--t-lift", type=float, default=1.0, help="lift start (s)")
    p.add_argument("--t-end", type=float, default=3.0, help="end of the run (s)")
    p.add_argument("--lift-speed", type=float, default=0.1, help="m/s")
    p.add_argument("--lift-height", type=float, default=0.15, help="m")
    p.add_argument("--attractive", default="clamp", choices=["clamp", "allow"],
                   help="our normal-force rule (LIGGGHTS's default lets the damped force pull)")
    p.add_argument("--first-replicate", type=int, default=0,
                   help="index of the first replicate (to add replicates to an earlier set)")
    p.add_argument("--sleep-speed", type=float, default=0.0,
                   help="ours: skip seeds calm below this speed for 10 ms (m/s; 0 = off, as LIGGGHTS)")
    p.add_argument("--skip-liggghts", action="store_true")
    p.add_argument("--skip-ours", action="store_true")
    p.add_argument("--quick", action="store_true", help="0.4 s smoke test of the pipeline")
    p.add_argument("--out", default=os.path.join(ROOT, "out", "peers"))
    a = p.parse_args()
    a.out = os.path.abspath(a.out)
    if a.quick:
        a.t_lift, a.t_end, a.lift_height = 0.3, 0.4, 0.01
    exe, version = check_tools()
    os.makedirs(a.out, exist_ok=True)
    print(f"{version}\nclumpdem peer_scene: {PEER}\nschedule: lift at {a.t_lift} s, "
          f"{a.lift_speed} m/s for {a.lift_height} m, end {a.t_end} s; ours: {a.attractive}"
          + (f", sleep below {a.sleep_speed} m/s" if a.sleep_speed > 0 else ""))
    results = dict(version=version, args=vars(a), sizes={})
    for n in [int(s) for s in a.spheres.split(",")]:
        clump = peer("clump", "--spheres", n, "--out", os.path.join(a.out, f"clump-{n}.csv"))
        dt = RAYLEIGH_FRACTION * rayleigh_step(clump["min_radius_m"])
        sched = schedule(dt, a)
        print(f"\n== {n}-sphere clump: mass {clump['mass_kg'] * 1e3:.4f} g, min radius "
              f"{clump['min_radius_m'] * 1e3:.3f} mm, dt {dt:.4e} s (25 % Rayleigh), "
              f"{sched[3]} steps (lift at {sched[0]})", flush=True)
        lig, ours = [], []
        for rep in range(a.first_replicate, a.first_replicate + (0 if a.skip_liggghts else a.liggghts_replicates)):
            r = run_liggghts(exe, clump, dt, sched, a, rep, os.path.join(a.out, f"liggghts-{n}-{rep}"))
            print(f"  LIGGGHTS rep {rep}: {r['loop_time_s']:.1f} s, bed {r['bed']['bed_height_centroid_m']*1e3:.1f} mm, "
                  f"angle {r['final'].get('angle_deg', float('nan')):.2f} deg", flush=True)
            lig.append(r)
        for rep in range(a.first_replicate, a.first_replicate + (0 if a.skip_ours else a.ours_replicates)):
            r = run_ours(clump, dt, sched, a, rep, os.path.join(a.out, f"ours-{n}-{a.attractive}-{rep}"))
            print(f"  clumpdem rep {rep}: {r['loop_time_s']:.1f} s (setup included: "
                  f"{r['wall_time_s']:.1f} s), bed {r['bed']['bed_height_centroid_m']*1e3:.1f} mm, "
                  f"angle {r['final'].get('angle_deg', float('nan')):.2f} deg", flush=True)
            ours.append(r)
        res = dict(clump=clump, dt=dt, schedule=sched, liggghts=lig, ours=ours)
        results["sizes"][n] = res
        rows = [(name, summary(rs)) for name, rs in (("LIGGGHTS 3.8 (1 rank)", lig),
                                                      (f"clumpdem ({a.attractive})", ours)) if rs]
        print(f"\n{'code':28} {'reps':>4} {'wall s':>8} {'cpu s':>7} {'steps':>7} {'Msph-st/s':>9} {'per cpu-s':>9} "
              f"{'bed mm':>13} {'top p95 mm':>13} {'angle deg':>13} {'pile h mm':>13}")
        for name, s in rows:
            print(f"{name:28} {s['n']:>4} {s['wall']:>8.1f} {s['cpu']:>7.1f} {s['steps']:>7} {s['rate'] / 1e6:>9.2f} {s['cpu_rate'] / 1e6:>9.2f} "
                  f"{fmt(s['bed']):>13} {fmt(s['top']):>13} {fmt(s['angle'], 2):>13} {fmt(s['height']):>13}")
        if lig and ours:
            sl, so = rows[0][1], rows[1][1]
            print(f"ratio ours/LIGGGHTS (sphere-steps/s): {so['rate'] / sl['rate']:.2f} wall, "
                  f"{so['cpu_rate'] / sl['cpu_rate']:.2f} cpu; "
                  f"bed difference {so['bed'][0] - sl['bed'][0]:+.1f} mm, angle difference "
                  f"{so['angle'][0] - sl['angle'][0]:+.2f} deg")
            res["ratio"] = so["rate"] / sl["rate"]
        res["summary"] = {name: s for name, s in rows}
    with open(os.path.join(a.out, "results.json"), "w") as f:
        json.dump(results, f, indent=1, default=str)
    print(f"\nwrote {os.path.join(a.out, 'results.json')}")


if __name__ == "__main__":
    main()
