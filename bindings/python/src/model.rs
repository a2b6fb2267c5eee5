//! `Model`: batched queries of the shape model itself (no episode), for model-based
//! controllers and scripted baselines: peak heights and profiles of many voltage sets at once,
//! solved in parallel with the GIL released.

use crate::errors::IntoPyResult;
use inchworm::beam::{Shape, ShapeSolver, SolverOptions};
use inchworm::report::ShapeSummary;
use inchworm::robot::Robot;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;

/// The robot's shape model.
#[pyclass(module = "inchworm._native")]
pub struct Model {
    robot: Robot,
}

impl Model {
    /// Solves every row of `voltages` (m × n) in parallel, mapping each shape with `f`.
    fn map_rows<T: Send>(
        &self,
        py: Python<'_>,
        voltages: PyReadonlyArray2<'_, f64>,
        f: impl Fn(&Shape) -> T + Sync,
    ) -> PyResult<Vec<T>> {
        let n = self.robot.actuator_count();
        let shape = voltages.shape();
        if shape[1] != n || !voltages.is_c_contiguous() {
            return Err(PyValueError::new_err(format!(
                "voltages must be a C-contiguous float64 array of shape (m, {n}), got {shape:?}"
            )));
        }
        let data = voltages.as_slice()?;
        let robot = &self.robot;
        py.detach(|| {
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

    /// Peak height (m) of the shape of every row of `voltages` (m × n, V).
    fn peak_heights<'py>(
        &self,
        py: Python<'py>,
        voltages: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(self.map_rows(py, voltages, |s| s.peak().0)?.into_pyarray(py))
    }

    /// Heights (m) of the shape of every row of `voltages` at `samples` evenly spaced points:
    /// arc lengths `0…L` along the strip (`along="s"`, the default) or horizontal distances
    /// from the back end `0…span` (`along="x"`, what a camera sees); an (m × samples) array.
    #[pyo3(signature = (voltages, samples=21, along="s"))]
    fn profiles<'py>(
        &self,
        py: Python<'py>,
        voltages: PyReadonlyArray2<'py, f64>,
        samples: usize,
        along: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if !(2..=10_000).contains(&samples) {
            return Err(PyValueError::new_err(format!("samples must be in 2..=10000, got {samples}")));
        }
        let by_x = match along {
            "s" => false,
            "x" => true,
            other => return Err(PyValueError::new_err(format!("along must be 's' or 'x', got {other:?}"))),
        };
        let rows = self.map_rows(py, voltages, |s| {
            let f = |k: usize| k as f64 / (samples - 1) as f64;
            if by_x {
                let span = s.span();
                (0..samples).map(|k| s.height(inchworm::diagnose::predict::s_at_x(s, span * f(k)))).collect::<Vec<_>>()
            } else {
                (0..samples).map(|k| s.height(s.length() * f(k))).collect::<Vec<_>>()
            }
        })?;
        let m = rows.len();
        let a =
            Array2::from_shape_vec((m, samples), rows.concat()).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(a.into_pyarray(py))
    }

    /// The CLI's shape report (`inchworm shape --json`) of one voltage set, as a JSON string.
    fn shape_json(&self, voltages: Vec<f64>) -> PyResult<String> {
        let shape = self.robot.solve_shape(&voltages).py()?;
        serde_json::to_string(&ShapeSummary::of(&shape, &self.robot, &voltages))
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }
}
