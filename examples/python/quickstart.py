"""clumpdem from Python in five steps (runs as a script or cell by cell in Jupyter): build a
peanut clump, pour a small pile of it in the hollow-cylinder test, read the angle of repose, and
draw the pile's height map (with matplotlib when it is installed).

    python examples/python/quickstart.py [output folder]
"""

# %% 1. A peanut of 60 spheres in the paper's mean bounding box (Table 1, mm)
import sys
import tempfile
from pathlib import Path

import numpy as np

import clumpdem

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="clumpdem-"))
out.mkdir(parents=True, exist_ok=True)
seed = clumpdem.clump((17.16, 8.09, 7.41), 60)
print(seed, "inertia", seed.inertia, "kg m2")
print("spheres (x, y, z, r in m):", seed.spheres.shape, seed.spheres.dtype)
seed.write(out / "peanut-60.csv")

# %% 2. A small pile of it: the smoke-size test (50 mm cylinder) with 60 seeds
preset = Path(__file__).resolve().parents[2] / "assets" / "presets" / "smoke_repose.toml"
result = clumpdem.repose(
    preset,
    out=out / "pile",
    seeds=60,
    clump={"kind": "file", "path": str(out / "peanut-60.csv")},
    vtk_interval=10.0,  # no frames during the run: the filled cylinder and the pile only
)
print(f"angle of repose {result['angle_deg']:.2f} +- {result['angle_sd_deg']:.2f} deg "
      f"(3D surface {result['surface_angle_deg']:.2f} deg), {result['seeds']} seeds, "
      f"{result['steps']} steps, {result['wall_time_s']:.1f} s")


# %% 3. The pile's spheres from the last VTK frame (legacy binary: big-endian float32)
def read_spheres(path: Path) -> np.ndarray:
    """Centres and radii of a `spheres_NNNNN.vtk` frame as an (n, 4) array."""
    data = path.read_bytes()
    head = data.index(b"POINTS ")
    line_end = data.index(b"\n", head)
    n = int(data[head:line_end].split()[1])
    xyz = np.frombuffer(data, ">f4", 3 * n, line_end + 1).reshape(n, 3)
    at = data.index(b"SCALARS radius float 1\nLOOKUP_TABLE default\n")
    at += len(b"SCALARS radius float 1\nLOOKUP_TABLE default\n")
    r = np.frombuffer(data, ">f4", n, at)
    return np.column_stack([xyz, r]).astype(float)


frames = sorted((out / "pile" / "rep-0" / "vtk").glob("spheres_*.vtk"))
pile = read_spheres(frames[-1])

# %% 4. Height map: the top of the highest sphere over each 2 mm cell
cell = 0.002
half = 0.05
edges = np.arange(-half, half + cell, cell)
ix = np.clip(np.digitize(pile[:, 0], edges) - 1, 0, len(edges) - 2)
iy = np.clip(np.digitize(pile[:, 1], edges) - 1, 0, len(edges) - 2)
height = np.zeros((len(edges) - 1, len(edges) - 1))
np.maximum.at(height, (iy, ix), pile[:, 2] + pile[:, 3])
print(f"pile height {1e3 * height.max():.1f} mm (the run measured "
      f"{1e3 * result['replicates'][0]['pile_height_m']:.1f} mm)")

# %% 5. Draw it
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed: no figure")
else:
    fig, ax = plt.subplots(figsize=(5, 4))
    im = ax.imshow(1e3 * height, origin="lower", extent=[-50, 50, -50, 50], cmap="viridis")
    fig.colorbar(im, label="height (mm)")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(f"pile of {result['seeds']} seeds, {result['angle_deg']:.1f} deg")
    fig.tight_layout()
    fig.savefig(out / "height_map.png", dpi=120)
    print("height map:", out / "height_map.png")
