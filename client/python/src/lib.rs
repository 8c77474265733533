//! `torqued._torqued`: the Rust client library (`torqued-client`) behind the Python package.
//!
//! - `connections`: one connection per thread and instance (iceoryx2 ports are bound to the
//!   thread that made them), so a `Client` may be used from any number of threads;
//! - `arrays`: numpy inputs checked and viewed as float64, results handed over without a copy;
//! - `errors`: `ClientError` → the exceptions of `torqued.errors`;
//! - `model`, `client`, `batch`: the Python classes (`batch`: zero-copy batches).

mod arrays;
mod batch;
mod client;
mod connections;
mod errors;
mod model;

use pyo3::prelude::*;

#[pymodule]
fn _torqued(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add_class::<client::Client>()?;
    module.add_class::<model::Model>()?;
    module.add_class::<batch::Batch>()?;
    module.add_class::<batch::BatchResult>()?;
    module.add("PROTOCOL_VERSION", torqued_client::PROTOCOL_VERSION)?;
    Ok(())
}
