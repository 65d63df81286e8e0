"""Type stubs of the native module ``clumpdem._clumpdem`` (built from Rust with PyO3)."""

from typing import Any, Mapping, Optional, Sequence, Union
import os

import numpy as np
import numpy.typing as npt

__version__: str
COMMIT: str

def repose_json(
    config: Union[str, Mapping[str, Any], None],
    overrides: Optional[Mapping[str, Any]] = ...,
    replicates: int = ...,
    threads: int = ...,
    out: Optional[str] = ...,
) -> str:
    """Run the repose test; the JSON ``clumpdem repose --json`` prints."""

def repose_config(
    config: Union[str, Mapping[str, Any], None] = ...,
    overrides: Optional[Mapping[str, Any]] = ...,
) -> str:
    """The effective repose config as TOML."""

def build_clump(
    dims_mm: Optional[Sequence[float]],
    spheres: int,
    shape: str = ...,
    density: Optional[float] = ...,
    mass_g: Optional[float] = ...,
    seed: int = ...,
    name: Optional[str] = ...,
) -> Clump:
    """Fill a shape with spheres (``clumpdem clump``)."""

def fit_json(
    text: str,
    source: str,
    design: str,
    response: Optional[str] = ...,
    factors: Optional[Sequence[str]] = ...,
) -> str:
    """Fit CSV design data; the JSON ``clumpdem doe fit --json`` prints."""

class Clump:
    """A rigid clump of overlapping spheres in its principal body frame."""

    @staticmethod
    def peanut(spheres: int) -> Clump:
        """The shipped peanut model with this many spheres (368, 607, 1176, 2823, 9772, or generated)."""
    @staticmethod
    def sphere(radius: float, density: float) -> Clump:
        """A single sphere of radius (m) and density (kg/m^3)."""
    @staticmethod
    def read(path: Union[str, os.PathLike[str]], density: Optional[float] = ...) -> Clump:
        """A clump model file (x, y, z, r per sphere in metres)."""
    @property
    def name(self) -> str:
        """Model name."""
    @property
    def spheres(self) -> npt.NDArray[np.float64]:
        """(n, 4) array: x, y, z, r (m), body frame."""
    @property
    def surface(self) -> npt.NDArray[np.bool_]:
        """(n,) whether each sphere can touch the outside."""
    @property
    def mass(self) -> float:
        """Mass (kg)."""
    @property
    def inertia(self) -> npt.NDArray[np.float64]:
        """(3,) principal moments of inertia (kg m^2)."""
    @property
    def bounding_radius(self) -> float:
        """Distance from the centre of mass to the farthest sphere surface (m)."""
    @property
    def report(self) -> Optional[dict]:
        """The builder's report (``clumpdem clump --json``), or None."""
    def write(self, path: Union[str, os.PathLike[str]]) -> None:
        """Write the model file (CSV)."""
    def __len__(self) -> int: ...

class Simulation:
    """A DEM simulation of seeds and machine parts; SI units."""

    def __init__(self, config: Optional[Mapping[str, Any]] = ...) -> None:
        """An empty simulation: ``domain`` {min, max}, ``time_step``, ``skin``, ``gravity``, ``contact``."""
    def add_material(self, material: Union[str, Mapping[str, Any]]) -> None:
        """A material dict (name, density, shear_modulus, poisson_ratio) or ``peanut`` / ``steel``."""
    def set_interaction(self, interaction: Mapping[str, Any]) -> None:
        """Interaction of materials a and b (restitution, static_friction, rolling_friction, cohesion)."""
    def add_seed_type(
        self, name: str, clump: Union[Clump, str, os.PathLike[str]], material: str
    ) -> int:
        """Add a seed type; returns its id."""
    def add_wall(
        self,
        name: str,
        shape: Mapping[str, Any],
        material: str,
        motion: Optional[Mapping[str, Any]] = ...,
    ) -> int:
        """Add a plane, cylinder or STL part (``kind``) with a motion; returns its id."""
    def add_part_stl(
        self,
        name: str,
        path: Union[str, os.PathLike[str]],
        material: str,
        motion: Optional[Mapping[str, Any]] = ...,
        scale: float = ...,
        offset: Sequence[float] = ...,
        closed: bool = ...,
    ) -> int:
        """Add a part from an STL file; returns its id."""
    def add_factory(self, seed_type: int, config: Mapping[str, Any], rng_seed: int = ...) -> int:
        """Add a factory (region, rate, total, velocity, start, attempts); returns its id."""
    def add_sensor(self, name: str, shape: Mapping[str, Any]) -> int:
        """Add a plane or box sensor; returns its id."""
    def add_seed(
        self,
        seed_type: int,
        position: Sequence[float],
        orientation: Sequence[float] = ...,
        velocity: Sequence[float] = ...,
    ) -> int:
        """Add one seed; returns its id."""
    def step(self) -> dict:
        """One time step; the step's contact statistics."""
    def run_for(self, duration: float) -> int:
        """Run for a duration (s) with the GIL released; returns the steps taken."""
    @property
    def time(self) -> float:
        """Simulated time (s)."""
    @property
    def time_step(self) -> float:
        """Time step (s)."""
    @property
    def seed_count(self) -> int:
        """Seeds in the domain."""
    @property
    def seeds_created(self) -> int:
        """Seeds created so far."""
    def kinetic_energy(self) -> float:
        """Total kinetic energy of the seeds (J)."""
    def ids(self) -> npt.NDArray[np.int64]:
        """(n,) seed ids."""
    def seed_types(self) -> npt.NDArray[np.int64]:
        """(n,) seed type ids."""
    def positions(self) -> npt.NDArray[np.float64]:
        """(n, 3) centres of mass (m)."""
    def velocities(self) -> npt.NDArray[np.float64]:
        """(n, 3) velocities (m/s)."""
    def angular_velocities(self) -> npt.NDArray[np.float64]:
        """(n, 3) angular velocities (rad/s)."""
    def orientations(self) -> npt.NDArray[np.float64]:
        """(n, 4) quaternions w, x, y, z."""
    def spheres(self) -> npt.NDArray[np.float64]:
        """(m, 5) surface spheres: seed id, x, y, z, r (m)."""
    def contacts(self) -> dict:
        """Contacts of the last step as arrays (seed, partner_seed, partner_part, point, normal, overlap, normal_force)."""
    def part_id(self, name: str) -> Optional[int]:
        """Id of a part by name."""
    def part_force(self, part: int) -> npt.NDArray[np.float64]:
        """(3,) force of the seeds on a part (N)."""
    def part_torque(self, part: int) -> npt.NDArray[np.float64]:
        """(3,) torque of the seeds on a part (N m)."""
    def sensor_events(self, sensor: int) -> dict:
        """A sensor's events as arrays (seed, time, position, velocity)."""
    def left_domain(self) -> dict:
        """Seeds that left the domain as arrays (seed, time, position, velocity)."""
    def factory_created(self, factory: int) -> int:
        """Seeds a factory has created."""
