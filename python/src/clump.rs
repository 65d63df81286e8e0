//! `clump`: fill a seed shape with spheres (as `clumpdem clump`), and the `Clump` model class.

use std::path::PathBuf;

use clumpdem::clump::peanut::{report_meta, PAPER_DENSITY};
use clumpdem::clump::{
    build_clump as build, peanut_model, read_model, write_model, BuildOptions, ClumpModel,
    ClumpReport, FillOptions, MassSpec,
};
use clumpdem::shape::{read_stl, Ellipsoid, MeshShape, ProfileBody, Shape};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::value_error;

/// A rigid clump of overlapping spheres in its principal body frame, with its mass properties.
#[pyclass(module = "clumpdem", frozen)]
#[derive(Clone)]
pub struct Clump {
    /// The model.
    pub model: ClumpModel,
    /// The builder's report (fidelity, mass), when the clump was built here.
    pub report: Option<ClumpReport>,
}

/// JSON text as a Python object (through the standard `json` module).
pub fn json_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

#[pymethods]
impl Clump {
    /// The shipped peanut model with `spheres` spheres (368, 607, 1176, 2823, 9772; other
    /// counts are generated).
    #[staticmethod]
    fn peanut(spheres: usize) -> PyResult<Self> {
        let model = peanut_model(spheres).map_err(value_error)?;
        Ok(Clump {
            model,
            report: None,
        })
    }

    /// A single sphere of `radius` (m) and `density` (kg/m^3).
    #[staticmethod]
    fn sphere(radius: f64, density: f64) -> PyResult<Self> {
        clumpdem::error::check_positive("radius", radius).map_err(value_error)?;
        clumpdem::error::check_positive("density", density).map_err(value_error)?;
        Ok(Clump {
            model: ClumpModel::single_sphere(radius, density),
            report: None,
        })
    }

    /// A clump model file (x, y, z, r per sphere in metres); a plain file gets `density`.
    #[staticmethod]
    #[pyo3(signature = (path, density=None))]
    fn read(path: PathBuf, density: Option<f64>) -> PyResult<Self> {
        let model = read_model(&path, density).map_err(value_error)?;
        Ok(Clump {
            model,
            report: None,
        })
    }

    /// Model name.
    #[getter]
    fn name(&self) -> &str {
        &self.model.name
    }

    /// The spheres as an (n, 4) float64 array: x, y, z, r in metres, body frame.
    #[getter]
    fn spheres<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self
            .model
            .spheres
            .iter()
            .flat_map(|s| [s.center[0], s.center[1], s.center[2], s.radius])
            .collect();
        let a = Array2::from_shape_vec((self.model.spheres.len(), 4), flat).map_err(value_error)?;
        Ok(a.into_pyarray(py))
    }

    /// Whether each sphere can touch the outside (bool array of length n).
    #[getter]
    fn surface<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let v: Vec<bool> = self.model.spheres.iter().map(|s| s.surface).collect();
        v.into_pyarray(py)
    }

    /// Mass (kg).
    #[getter]
    fn mass(&self) -> f64 {
        self.model.mass
    }

    /// Principal moments of inertia about the centre of mass (kg m^2), body x, y, z.
    #[getter]
    fn inertia<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.model.principal_inertia.to_vec().into_pyarray(py)
    }

    /// Radius of the smallest sphere about the centre of mass holding every sphere (m).
    #[getter]
    fn bounding_radius(&self) -> f64 {
        self.model.bounding_radius()
    }

    /// The builder's report as a dict (what `clumpdem clump --json` prints), or None.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.report
            .as_ref()
            .map(|r| json_to_py(py, &serde_json::to_string(r).map_err(value_error)?))
            .transpose()
    }

    /// Write the model file (CSV, what `clumpdem clump --out` writes).
    fn write(&self, path: PathBuf) -> PyResult<()> {
        let meta = self.report.as_ref().map(report_meta).unwrap_or_default();
        write_model(&path, &self.model, &meta).map_err(value_error)
    }

    fn __len__(&self) -> usize {
        self.model.spheres.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Clump(name={:?}, spheres={}, mass={:.6e} kg)",
            self.model.name,
            self.model.spheres.len(),
            self.model.mass
        )
    }
}

/// The shape named by `shape` (`peanut`, `ellipsoid`, `stl:FILE` in mm) of box `dims_mm`.
fn make_shape(dims_mm: Option<[f64; 3]>, shape: &str) -> PyResult<(Box<dyn Shape>, String)> {
    if let Some(file) = shape.strip_prefix("stl:") {
        if dims_mm.is_some() {
            return Err(value_error(
                "dims_mm: give None for an STL shape (its coordinates are taken in mm)",
            ));
        }
        let s = read_stl(std::path::Path::new(file), 1e-3).map_err(value_error)?;
        let m = MeshShape::new(s, format!("stl {file}")).map_err(value_error)?;
        return Ok((Box::new(m), "stl".into()));
    }
    let [l, b, w] = dims_mm
        .map(|d| d.map(|x| x * 1e-3))
        .ok_or_else(|| value_error(format!("dims_mm (L, B, W) is required for shape {shape:?}")))?;
    match shape {
        "peanut" => {
            let s = ProfileBody::peanut(l, b, w)
                .to_shape()
                .map_err(value_error)?;
            Ok((Box::new(s), "peanut".into()))
        }
        "ellipsoid" => {
            let s = Ellipsoid::from_dims(l, b, w).map_err(value_error)?;
            Ok((Box::new(s), "ellipsoid".into()))
        }
        other => Err(value_error(format!(
            "invalid `shape` = {other:?}: allowed peanut, ellipsoid or stl:FILE"
        ))),
    }
}

/// Fill a shape with exactly `spheres` spheres; mass from `density` (kg/m^3, default 1390,
/// Table 1) or a measured `mass_g` (g), as `clumpdem clump` does.
#[pyfunction]
#[pyo3(signature = (dims_mm, spheres, shape="peanut", density=None, mass_g=None, seed=1, name=None))]
pub fn build_clump(
    dims_mm: Option<[f64; 3]>,
    spheres: usize,
    shape: &str,
    density: Option<f64>,
    mass_g: Option<f64>,
    seed: u64,
    name: Option<String>,
) -> PyResult<Clump> {
    if let Some(d) = dims_mm {
        for (k, x) in ["L", "B", "W"].iter().zip(d) {
            clumpdem::error::check_positive(&format!("dims_mm {k} (mm)"), x)
                .map_err(value_error)?;
        }
    }
    let (shape, kind) = make_shape(dims_mm, shape)?;
    let opts = BuildOptions {
        name: name.unwrap_or(format!("{kind}-{spheres}")),
        fill: FillOptions {
            seed,
            ..FillOptions::new(spheres)
        },
        mass: MassSpec {
            density: density.or(mass_g.is_none().then_some(PAPER_DENSITY)),
            measured_mass: mass_g.map(|g| g * 1e-3),
            scale_to_measured: false,
        },
    };
    let built = build(shape.as_ref(), &opts).map_err(value_error)?;
    Ok(Clump {
        model: built.model,
        report: Some(built.report),
    })
}
