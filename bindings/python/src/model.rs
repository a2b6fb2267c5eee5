//! `Model`: batched queries of the shape model itself (no episode), for model-based
//! controllers and scripted baselines: peak heights and profiles of many voltage sets at once,
//! solved in parallel with the GIL released.
//!
//! Voltages come as any array-like of real numbers (a numpy array of any integer or float
//! dtype, nested lists, tuples): `(m, n)` for m voltage sets of the robot's n actuators, or
//! `(n,)` for one set (then m = 1). They are converted to float64 once; heights come back in
//! metres.

use crate::errors::IntoPyResult;
use inchworm::beam::{Shape, ShapeSolver, SolverOptions};
use inchworm::robot::Robot;
use inchworm::summary::ShapeSummary;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

/// The robot's shape model.
#[pyclass(module = "inchworm._native")]
pub struct Model {
    robot: Robot,
}

/// The numpy dtype kinds taken as voltages: signed and unsigned integers, floats, and objects
/// (Python numbers such as `Fraction`) that convert to float.
const NUMBER_KINDS: [&str; 4] = ["i", "u", "f", "O"];

/// The voltage sets of `voltages` (any array-like of real numbers, `(m, n)` or `(n,)` for one
/// set) as the row-major float64 values of m rows of `n`. Not a number array: `TypeError`; a
/// wrong shape: `ValueError`, both naming what was given.
fn voltage_rows(voltages: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<f64>> {
    let py = voltages.py();
    let numpy = py.import("numpy")?;
    let expected = format!("an array-like of numbers (volts) of shape (m, {n}), or ({n},) for one set");
    let array = numpy
        .call_method1("asarray", (voltages,))
        .map_err(|e| PyTypeError::new_err(format!("voltages must be {expected}: {e}")))?;
    let dtype = array.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    if !NUMBER_KINDS.contains(&kind.as_str()) {
        return Err(PyTypeError::new_err(format!("voltages must be {expected}, got dtype {}", dtype.str()?)));
    }
    let shape: Vec<usize> = array.getattr("shape")?.extract()?;
    if !matches!(shape.as_slice(), [k] | [_, k] if *k == n) {
        return Err(PyValueError::new_err(format!(
            "voltages must be {expected}, got shape {}",
            array.getattr("shape")?.str()?
        )));
    }
    let options = PyDict::new(py);
    options.set_item("dtype", "float64")?;
    let floats = numpy
        .call_method("ascontiguousarray", (array,), Some(&options))
        .map_err(|e| PyTypeError::new_err(format!("voltages must be {expected}: {e}")))?;
    let floats = floats.cast::<PyArrayDyn<f64>>()?.readonly();
    Ok(floats.as_slice()?.to_vec())
}

impl Model {
    /// Solves every voltage set of `voltages` (see [`voltage_rows`]) in parallel, mapping each
    /// shape with `f`.
    fn map_rows<T: Send>(&self, voltages: &Bound<'_, PyAny>, f: impl Fn(&Shape) -> T + Sync) -> PyResult<Vec<T>> {
        let n = self.robot.actuator_count();
        let data = voltage_rows(voltages, n)?;
        let robot = &self.robot;
        voltages
            .py()
            .detach(|| {
                data.par_chunks(n)
                    .map_init(
                        || (ShapeSolver::new(SolverOptions::default()), Shape::default()),
                        |(solver, shape), v| {
                            let solver = solver.as_mut().map_err(|e| inchworm::Error::invalid("solver", e))?;
                            solver.solve_into(&robot.problem(v)?, shape)?;
                            Ok(f(shape))
                        },
                    )
                    .collect::<inchworm::Result<Vec<T>>>()
            })
            .py()
    }
}

#[pymethods]
impl Model {
    /// `Model(robot=None)`: the robot file's model (the embedded default robot if None).
    #[new]
    #[pyo3(signature = (robot=None))]
    fn new(robot: Option<&str>) -> PyResult<Self> {
        let robot = match robot {
            None => Robot::default_robot(),
            Some(path) => Robot::from_file(std::path::Path::new(path)).py()?,
        };
        Ok(Model { robot })
    }

    /// Number of actuators.
    #[getter]
    fn actuator_count(&self) -> usize {
        self.robot.actuator_count()
    }

    /// Strip length (m).
    #[getter]
    fn length_m(&self) -> f64 {
        self.robot.length()
    }

    /// Strip thickness (m): the top surface lies this far above the modelled line.
    #[getter]
    fn thickness_m(&self) -> f64 {
        self.robot.thickness()
    }

    /// `(min, max)` command voltages (V).
    #[getter]
    fn voltage_limits(&self) -> (f64, f64) {
        (self.robot.limits.min, self.robot.limits.max)
    }

    /// Peak heights (m) of the shapes of m voltage sets: `voltages` is any array-like of
    /// numbers (V) of shape (m, n), or (n,) for one set; returns an (m,) float64 array.
    fn peak_heights<'py>(&self, voltages: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(self.map_rows(voltages, |s| s.peak().0)?.into_pyarray(voltages.py()))
    }

    /// Heights (m) of the shapes of m voltage sets (`voltages` as in `peak_heights`) at
    /// `samples` evenly spaced points: arc lengths `0…L` along the strip (`along="s"`, the
    /// default) or horizontal distances from the back end `0…span` (`along="x"`, what a
    /// camera sees); an (m, samples) float64 array.
    #[pyo3(signature = (voltages, samples=21, along="s"))]
    fn profiles<'py>(
        &self,
        voltages: &Bound<'py, PyAny>,
        samples: usize,
        along: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let py = voltages.py();
        if !(2..=10_000).contains(&samples) {
            return Err(PyValueError::new_err(format!("samples must be in 2..=10000, got {samples}")));
        }
        let by_x = match along {
            "s" => false,
            "x" => true,
            other => return Err(PyValueError::new_err(format!("along must be 's' or 'x', got {other:?}"))),
        };
        let rows = self.map_rows(voltages, |s| {
            let f = |k: usize| k as f64 / (samples - 1) as f64;
            if by_x {
                let span = s.span();
                (0..samples).map(|k| s.height(inchworm::diagnose::s_at_x(s, span * f(k)))).collect::<Vec<_>>()
            } else {
                (0..samples).map(|k| s.height(s.length() * f(k))).collect::<Vec<_>>()
            }
        })?;
        let m = rows.len();
        let a =
            Array2::from_shape_vec((m, samples), rows.concat()).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(a.into_pyarray(py))
    }

    /// The CLI's shape report (`inchworm shape --json`) of one voltage set (any array-like of
    /// n numbers, V), as a JSON string.
    fn shape_json(&self, voltages: &Bound<'_, PyAny>) -> PyResult<String> {
        let n = self.robot.actuator_count();
        let voltages = voltage_rows(voltages, n)?;
        if voltages.len() != n {
            return Err(PyValueError::new_err(format!(
                "shape_json takes one voltage set of {n} numbers, got {} sets",
                voltages.len() / n
            )));
        }
        let shape = self.robot.solve_shape(&voltages).py()?;
        serde_json::to_string(&ShapeSummary::of(&shape, &self.robot, &voltages))
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }
}
