//! `Simulation`: the embedding API (`clumpdem::api::Simulation`) with its observations as NumPy
//! arrays, one array per quantity, filled in Rust.

use std::path::PathBuf;

use clumpdem::api::{
    self, FactoryConfig, FactoryId, Interaction, Material, MeshOptions, Motion, PartId, Partner,
    SeedTypeId, SensorId, SensorShape, SimulationConfig, WallShape,
};
use clumpdem::config::{load, to_toml};
use clumpdem::world::WallSpec;
use clumpdem::Vec3;
use nalgebra::{Quaternion, UnitQuaternion};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::clump::Clump;
use crate::convert::{from_dict, interruptible, to_toml as py_to_toml, value_error};

/// An (n, k) float64 array from rows.
fn rows<'py, const K: usize>(py: Python<'py>, r: Vec<[f64; K]>) -> Bound<'py, PyArray2<f64>> {
    let n = r.len();
    let flat: Vec<f64> = r.into_iter().flatten().collect();
    Array2::from_shape_vec((n, K), flat)
        .expect("n rows of K values")
        .into_pyarray(py)
}

/// An int64 array.
fn ints<'py>(py: Python<'py>, v: Vec<i64>) -> Bound<'py, PyArray1<i64>> {
    v.into_pyarray(py)
}

/// A float64 array.
fn floats<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    v.into_pyarray(py)
}

/// A vector as a list of three numbers.
fn xyz(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// A material: a dict (`name`, `density`, `shear_modulus`, `poisson_ratio`) or a preset name
/// (`peanut`, Table 1 and 2; `steel`).
fn material_of(m: &Bound<'_, PyAny>) -> PyResult<Material> {
    match m.extract::<String>() {
        Ok(name) => match name.as_str() {
            "peanut" => Ok(Material::peanut()),
            "steel" => Ok(Material::steel()),
            other => Err(value_error(format!(
                "invalid material preset {other:?}: allowed peanut, steel or a dict"
            ))),
        },
        Err(_) => from_dict(m, "material"),
    }
}

/// A motion from a dict (`translations`, `spins`, `axis`, `axis_point`), fixed when None.
fn motion_of(m: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Motion> {
    match m {
        None => Ok(Motion::fixed()),
        Some(m) => from_dict(m, &format!("parts.{name}.motion")),
    }
}

/// A DEM simulation of seeds and machine parts; SI units throughout.
#[pyclass(module = "clumpdem")]
pub struct Simulation {
    inner: api::Simulation,
    /// Factories added.
    factories: usize,
    /// Parts (walls) added.
    parts: usize,
}

#[pymethods]
impl Simulation {
    /// An empty simulation; `config` (dict) sets any of `domain` (`min`, `max`), `time_step`,
    /// `skin`, `gravity`, `contact` over the defaults.
    #[new]
    #[pyo3(signature = (config=None))]
    fn new(config: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let role = "simulation config";
        let text = match config {
            Some(c) => Some(to_toml(&py_to_toml(c.as_any(), "")?).map_err(value_error)?),
            None => None,
        };
        let cfg: SimulationConfig =
            load(&SimulationConfig::default(), text.as_deref(), &[], role).map_err(value_error)?;
        let inner = api::Simulation::new(cfg).map_err(value_error)?;
        Ok(Simulation {
            inner,
            factories: 0,
            parts: 0,
        })
    }

    /// Add a material: a dict or a preset name (`peanut`, `steel`).
    fn add_material(&mut self, material: &Bound<'_, PyAny>) -> PyResult<()> {
        let m = material_of(material)?;
        self.inner.add_material(m).map_err(value_error)
    }

    /// Set the interaction of two materials (dict: `a`, `b`, `restitution`, `static_friction`,
    /// `rolling_friction`, `cohesion`).
    fn set_interaction(&mut self, interaction: &Bound<'_, PyAny>) -> PyResult<()> {
        let it: Interaction = from_dict(interaction, "interaction")?;
        self.inner.set_interaction(it).map_err(value_error)
    }

    /// Add a seed type from a `Clump` or a clump model file, made of `material`; returns its id.
    fn add_seed_type(
        &mut self,
        name: &str,
        clump: &Bound<'_, PyAny>,
        material: &str,
    ) -> PyResult<usize> {
        let id = match clump.downcast::<Clump>() {
            Ok(c) => self
                .inner
                .add_seed_type(name, c.get().model.clone(), material),
            Err(_) => {
                let path: PathBuf = clump
                    .extract()
                    .map_err(|_| value_error("clump: expected a Clump or a file path"))?;
                self.inner.add_seed_type_from_file(name, path, material)
            }
        };
        id.map(|t| t.0).map_err(value_error)
    }

    /// Add a wall or part: `shape` a dict with `kind` = `plane` (`point`, `normal`,
    /// `half_extents`), `cylinder` (`base`, `axis`, `radius`, `height`) or `stl` (`path`,
    /// `scale`, `offset`); `motion` a dict or None (fixed). Returns its id.
    #[pyo3(signature = (name, shape, material, motion=None))]
    fn add_wall(
        &mut self,
        name: &str,
        shape: &Bound<'_, PyAny>,
        material: &str,
        motion: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<usize> {
        let path = format!("parts.{name}");
        let spec: WallSpec = from_dict(shape, &path)?;
        let shape = WallShape::from_spec(&spec, &path).map_err(value_error)?;
        let motion = motion_of(motion, name)?;
        let id = self.inner.add_wall(name, shape, material, motion);
        self.added_part(id)
    }

    /// Add a machine part from an STL file (ASCII or binary): coordinates times `scale`
    /// (0.001 for mm) plus `offset` (m); `closed` refuses an open surface. Returns its id.
    #[pyo3(signature = (name, path, material, motion=None, scale=1.0, offset=[0.0; 3], closed=false))]
    #[allow(clippy::too_many_arguments)]
    fn add_part_stl(
        &mut self,
        name: &str,
        path: PathBuf,
        material: &str,
        motion: Option<&Bound<'_, PyAny>>,
        scale: f64,
        offset: [f64; 3],
        closed: bool,
    ) -> PyResult<usize> {
        let mesh = MeshOptions {
            scale,
            offset,
            closed,
        };
        let motion = motion_of(motion, name)?;
        let id = self.inner.add_part_stl(name, path, &mesh, material, motion);
        self.added_part(id)
    }

    /// Add a factory of `seed_type` (dict: `region` {`kind` = `box` | `cylinder`, ...}, `rate`,
    /// `total`, `velocity`, `start`, `attempts`) seeded with `rng_seed`; returns its id.
    #[pyo3(signature = (seed_type, config, rng_seed=1))]
    fn add_factory(
        &mut self,
        seed_type: usize,
        config: &Bound<'_, PyAny>,
        rng_seed: u64,
    ) -> PyResult<usize> {
        let k = self.factories;
        let cfg: FactoryConfig = from_dict(config, &format!("factories[{k}]"))?;
        let id = self.inner.add_factory(SeedTypeId(seed_type), cfg, rng_seed);
        self.factories += id.is_ok() as usize;
        id.map(|f| f.0).map_err(value_error)
    }

    /// Add a sensor (dict: `kind` = `plane` (`point`, `normal`, `radius`) or `box` (`min`,
    /// `max`)); returns its id.
    fn add_sensor(&mut self, name: &str, shape: &Bound<'_, PyAny>) -> PyResult<usize> {
        let s: SensorShape = from_dict(shape, &format!("sensors.{name}"))?;
        self.inner
            .add_sensor(name, s)
            .map(|s| s.0)
            .map_err(value_error)
    }

    /// Add one seed at `position` (m) with `orientation` (quaternion w, x, y, z) and
    /// `velocity` (m/s); returns its id.
    #[pyo3(signature = (seed_type, position, orientation=[1.0, 0.0, 0.0, 0.0], velocity=[0.0; 3]))]
    fn add_seed(
        &mut self,
        seed_type: usize,
        position: [f64; 3],
        orientation: [f64; 4],
        velocity: [f64; 3],
    ) -> PyResult<usize> {
        let [w, x, y, z] = orientation;
        let q = Quaternion::new(w, x, y, z);
        if !(q.norm() > 0.0 && q.norm().is_finite()) {
            return Err(value_error(
                "orientation: a non-zero finite quaternion (w, x, y, z)",
            ));
        }
        let id = self.inner.add_seed(
            SeedTypeId(seed_type),
            Vec3::from(position),
            UnitQuaternion::from_quaternion(q),
            Vec3::from(velocity),
        );
        id.map(|i| i.index()).map_err(value_error)
    }

    /// Advance one time step; returns the step's contacts, wall contacts, largest overlap (m)
    /// and largest normal force (N).
    fn step<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.step().map_err(value_error)?;
        let d = PyDict::new(py);
        d.set_item("contacts", s.contacts)?;
        d.set_item("wall_contacts", s.wall_contacts)?;
        d.set_item("max_overlap", s.max_overlap)?;
        d.set_item("max_normal_force", s.max_normal_force)?;
        Ok(d)
    }

    /// Run for `duration` seconds (whole steps) with the GIL released; Ctrl-C stops it between
    /// steps. Returns the steps taken.
    fn run_for(&mut self, py: Python<'_>, duration: f64) -> PyResult<u64> {
        clumpdem::error::check_non_negative("duration", duration).map_err(value_error)?;
        let n = (duration / self.inner.time_step()).round() as u64;
        let sim = &mut self.inner;
        interruptible(py, move || {
            for _ in 0..n {
                clumpdem::stop::check("run_for", sim.time())?;
                sim.step()?;
            }
            Ok(n)
        })
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }

    /// Time step (s).
    #[getter]
    fn time_step(&self) -> f64 {
        self.inner.time_step()
    }

    /// Number of seeds in the domain.
    #[getter]
    fn seed_count(&self) -> usize {
        self.inner.seed_count()
    }

    /// Seeds created so far (in the domain or not).
    #[getter]
    fn seeds_created(&self) -> usize {
        self.inner.seeds_created()
    }

    /// Total kinetic energy of the seeds (J).
    fn kinetic_energy(&self) -> f64 {
        self.inner.kinetic_energy()
    }

    /// Ids of the seeds in the domain, (n,) int64, in the order of the other arrays.
    fn ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        ints(
            py,
            self.inner.seeds().map(|s| s.id.index() as i64).collect(),
        )
    }

    /// Seed type of each seed, (n,) int64.
    fn seed_types<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        ints(
            py,
            self.inner.seeds().map(|s| s.seed_type.0 as i64).collect(),
        )
    }

    /// Centres of mass, (n, 3) float64 (m).
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, self.inner.seeds().map(|s| xyz(&s.position)).collect())
    }

    /// Velocities of the centres of mass, (n, 3) float64 (m/s).
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, self.inner.seeds().map(|s| xyz(&s.velocity)).collect())
    }

    /// Angular velocities, world frame, (n, 3) float64 (rad/s).
    fn angular_velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(
            py,
            self.inner
                .seeds()
                .map(|s| xyz(&s.angular_velocity))
                .collect(),
        )
    }

    /// Orientations, body to world, as quaternions (w, x, y, z), (n, 4) float64.
    fn orientations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let q = |s: api::SeedState| {
            let q = s.orientation.quaternion();
            [q.w, q.i, q.j, q.k]
        };
        rows(py, self.inner.seeds().map(q).collect())
    }

    /// Surface spheres of every seed in the domain, world frame: (m, 5) float64 of seed id,
    /// x, y, z (m), r (m).
    fn spheres<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let sim = &self.inner;
        let r = sim
            .seeds()
            .flat_map(|s| {
                sim.seed_spheres(s.id)
                    .map(move |(x, r)| [s.id.index() as f64, x.x, x.y, x.z, r])
            })
            .collect();
        rows(py, r)
    }

    /// The touching contacts of the last step as a dict of arrays of length m: `seed`,
    /// `partner_seed` (-1 for a part), `partner_part` (-1 for a seed), `point` (m, 3),
    /// `normal` (m, 3, from the partner to the seed), `overlap` (m), `normal_force` (N).
    fn contacts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let cs: Vec<api::Contact> = self.inner.contacts().collect();
        let partner = |c: &api::Contact| match c.partner {
            Partner::Seed(j) => (j.index() as i64, -1),
            Partner::Part(p) => (-1, p.0 as i64),
        };
        let d = PyDict::new(py);
        d.set_item(
            "seed",
            ints(py, cs.iter().map(|c| c.seed.index() as i64).collect()),
        )?;
        d.set_item(
            "partner_seed",
            ints(py, cs.iter().map(|c| partner(c).0).collect()),
        )?;
        d.set_item(
            "partner_part",
            ints(py, cs.iter().map(|c| partner(c).1).collect()),
        )?;
        d.set_item(
            "point",
            rows(py, cs.iter().map(|c| xyz(&c.point)).collect()),
        )?;
        d.set_item(
            "normal",
            rows(py, cs.iter().map(|c| xyz(&c.normal)).collect()),
        )?;
        d.set_item(
            "overlap",
            floats(py, cs.iter().map(|c| c.overlap).collect()),
        )?;
        let f = cs.iter().map(|c| c.normal_force).collect();
        d.set_item("normal_force", floats(py, f))?;
        Ok(d)
    }

    /// Id of the part named `name`, or None.
    fn part_id(&self, name: &str) -> Option<usize> {
        self.inner.part_id(name).map(|p| p.0)
    }

    /// Force the seeds exerted on part `part` in the last step, (3,) float64 (N).
    fn part_force<'py>(&self, py: Python<'py>, part: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.check_part(part)?;
        Ok(floats(
            py,
            xyz(&self.inner.part_force(PartId(part))).to_vec(),
        ))
    }

    /// Torque the seeds exerted on part `part` in the last step, about its axis point, (3,)
    /// float64 (N m).
    fn part_torque<'py>(
        &self,
        py: Python<'py>,
        part: usize,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.check_part(part)?;
        Ok(floats(
            py,
            xyz(&self.inner.part_torque(PartId(part))).to_vec(),
        ))
    }

    /// Events of sensor `sensor` as a dict of arrays: `seed`, `time` (s), `position` (k, 3),
    /// `velocity` (k, 3).
    fn sensor_events<'py>(&self, py: Python<'py>, sensor: usize) -> PyResult<Bound<'py, PyDict>> {
        let n = self.inner.sensors().len();
        if sensor >= n {
            return Err(value_error(format!(
                "invalid `sensor` = {sensor}: allowed [0, {n})"
            )));
        }
        let ev = self.inner.sensor(SensorId(sensor)).events();
        let d = PyDict::new(py);
        d.set_item("seed", ints(py, ev.iter().map(|e| e.seed as i64).collect()))?;
        d.set_item("time", floats(py, ev.iter().map(|e| e.time).collect()))?;
        d.set_item(
            "position",
            rows(py, ev.iter().map(|e| e.position).collect()),
        )?;
        d.set_item(
            "velocity",
            rows(py, ev.iter().map(|e| e.velocity).collect()),
        )?;
        Ok(d)
    }

    /// Seeds removed because they left the domain: dict of arrays `seed`, `time` (s),
    /// `position` (k, 3), `velocity` (k, 3).
    fn left_domain<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let l = self.inner.left_domain();
        let d = PyDict::new(py);
        d.set_item(
            "seed",
            ints(py, l.iter().map(|e| e.seed.index() as i64).collect()),
        )?;
        d.set_item("time", floats(py, l.iter().map(|e| e.time).collect()))?;
        d.set_item("position", rows(py, l.iter().map(|e| e.position).collect()))?;
        d.set_item("velocity", rows(py, l.iter().map(|e| e.velocity).collect()))?;
        Ok(d)
    }

    /// Seeds factory `factory` has created so far.
    fn factory_created(&self, factory: usize) -> PyResult<usize> {
        let n = self.factories;
        if factory >= n {
            return Err(value_error(format!(
                "invalid `factory` = {factory}: allowed [0, {n})"
            )));
        }
        Ok(self.inner.factory_created(FactoryId(factory)))
    }
}

impl Simulation {
    /// Count a part that was added; its id.
    fn added_part(&mut self, id: clumpdem::Result<PartId>) -> PyResult<usize> {
        let id = id.map_err(value_error)?;
        self.parts += 1;
        Ok(id.0)
    }

    /// An error unless `part` is the id of a part.
    fn check_part(&self, part: usize) -> PyResult<()> {
        match self.parts {
            n if part < n => Ok(()),
            n => Err(value_error(format!(
                "invalid `part` = {part}: allowed [0, {n})"
            ))),
        }
    }
}
