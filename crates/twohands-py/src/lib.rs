//! Thin PyO3 bindings of twohands-core, imported as `twohands._core`.
//! Arrays are converted and their shapes checked here (scene shapes are parsed by the core,
//! `Primitive::from_spec`); every algorithm lives in the core; results are typed classes.

mod arrays;
mod collision;
mod counts;
mod errors;
mod grasp;
mod handover;
mod ik;
mod locks;
mod planning;
mod reach;
mod robot;
mod testing;
mod trajectory;

use pyo3::prelude::*;
use twohands_py_boundary::boundary;

#[boundary]
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<robot::PyArm>()?;
    m.add_class::<robot::PyArmInfo>()?;
    m.add_class::<robot::PyGripperInfo>()?;
    m.add_class::<robot::PyLinkGeometry>()?;
    reach::register(m)?;
    collision::register(m)?;
    handover::register(m)?;
    ik::register(m)?;
    trajectory::register(m)?;
    planning::register(m)?;
    grasp::register(m)?;
    testing::register(m)?;
    Ok(())
}
