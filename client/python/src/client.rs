//! `torqued.Client`: a connection to one torqued instance, usable from any thread.

use std::time::Duration;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use torqued_client::{Catalog, ClientOptions};

use crate::connections::{connect, connect_zenoh, Target, ZenohTarget};
use crate::errors::to_py;
use crate::model::Model;

/// A connection to a torqued server (``instance``: the server's ``--instance``, by default the
/// ``TORQUED_INSTANCE`` environment variable or ``"torqued"``). ``timeout`` (s) bounds the wait
/// for any answer; ``reattach_timeout`` (s) how long a call waits for a restarted server.
///
/// One Client may be used from many threads: each thread gets its own shared-memory ports on
/// its first call.
///
/// ``zenoh=["tcp/HOST:PORT", ...]`` asks the servers of a Zenoh fleet on other hosts
/// (``torqued serve --zenoh-listen ...``; ``fleet``: their ``--zenoh-fleet``) instead of the
/// local instance: the same calls (one configuration or batches, which are split across every
/// server of the model, loads and kinematics included), but payloads and zero-copy batches.
#[pyclass(frozen, module = "torqued")]
pub struct Client {
    target: Target,
    catalog: Catalog,
}

#[pymethods]
impl Client {
    #[new]
    #[pyo3(signature = (instance = None, timeout = 5.0, reattach_timeout = 2.0, zenoh = None, fleet = "default".to_string(), start_wait = 0.0))]
    fn new(
        py: Python<'_>,
        instance: Option<String>,
        timeout: f64,
        reattach_timeout: f64,
        zenoh: Option<Vec<String>>,
        fleet: String,
        start_wait: f64,
    ) -> PyResult<Client> {
        if !(start_wait.is_finite() && start_wait >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "start_wait must be 0 or more seconds (got {start_wait})"
            )));
        }
        for (name, value) in [("timeout", timeout), ("reattach_timeout", reattach_timeout)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(PyValueError::new_err(format!(
                    "{name} must be a positive number of seconds (got {value})"
                )));
            }
        }
        let instance = instance
            .or_else(|| std::env::var("TORQUED_INSTANCE").ok())
            .unwrap_or_else(|| "torqued".to_string());
        if zenoh.as_ref().is_some_and(Vec::is_empty) {
            return Err(PyValueError::new_err(
                "zenoh needs at least one endpoint, e.g. [\"tcp/10.0.0.2:7447\"]",
            ));
        }
        let target = Target {
            instance,
            options: ClientOptions {
                timeout: Duration::from_secs_f64(timeout),
                reattach_timeout: Duration::from_secs_f64(reattach_timeout),
                start_wait: Duration::from_secs_f64(start_wait),
                ..ClientOptions::default()
            },
            zenoh: zenoh.map(|endpoints| ZenohTarget { endpoints, fleet }),
        };
        let catalog = py
            .allow_threads(|| match &target.zenoh {
                Some(zenoh) => connect_zenoh(zenoh, target.options),
                None => connect(&target),
            })
            .map_err(|e| to_py(py, e))?;
        Ok(Client { target, catalog })
    }

    /// The instance this client talks to.
    #[getter]
    fn instance(&self) -> &str {
        &self.target.instance
    }

    /// The most configurations the server takes in one request.
    #[getter]
    fn max_batch(&self) -> usize {
        self.catalog.max_batch
    }

    /// The names of the served models.
    fn models(&self) -> Vec<String> {
        self.catalog.models.iter().map(|m| m.name.clone()).collect()
    }

    /// The served model ``name`` (``torqued.ModelNotFound`` if there is none).
    fn model(&self, py: Python<'_>, name: &str) -> PyResult<Model> {
        match self.catalog.models.iter().find(|m| m.name == name) {
            Some(info) => Ok(Model {
                target: self.target.clone(),
                info: info.clone(),
            }),
            None => Err(to_py(
                py,
                torqued_client::ClientError::ModelNotFound {
                    name: name.to_string(),
                    served: self.models().join(", "),
                },
            )),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "torqued.Client(instance={:?}, models={:?})",
            self.target.instance,
            self.models()
        )
    }
}
