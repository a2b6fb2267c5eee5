//! `inchworm._native`: the Rust environments for Python. Thin: every rule lives in the core
//! crate; this crate converts arguments, releases the GIL while Rust steps, and hands results
//! back as freshly allocated numpy arrays (moved, not copied).

use pyo3::prelude::*;

mod control;
mod diagnostics;
mod errors;
mod gait;
mod hardware;
mod model;
mod single;
mod vector;

/// The Python module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<single::NativeEnv>()?;
    m.add_class::<vector::NativeVecEnv>()?;
    m.add_class::<model::Model>()?;
    m.add_class::<hardware::NativeReplaySession>()?;
    m.add_function(wrap_pyfunction!(hardware::render_camera_frame, m)?)?;
    m.add_function(wrap_pyfunction!(hardware::camera_setup_json, m)?)?;
    control::register(m)?;
    m.add_function(wrap_pyfunction!(diagnostics::diagnose_json, m)?)?;
    m.add_function(wrap_pyfunction!(diagnostics::synthesize, m)?)?;
    m.add_function(wrap_pyfunction!(diagnostics::library_json, m)?)?;
    m.add_function(wrap_pyfunction!(diagnostics::predict, m)?)?;
    m.add_function(wrap_pyfunction!(gait::forward_gait_states, m)?)?;
    m.add_function(wrap_pyfunction!(gait::tallest_arch_voltages_of, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
