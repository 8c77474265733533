//! [`Client`]: a connection to a torqued server, and the door to its models.

use std::rc::Rc;

use torqued_shared::catalog::{Catalog, CatalogModel};

use crate::connection::Connection;
use crate::error::ClientError;
use crate::model::ModelHandle;
use crate::options::ClientOptions;

/// A connection to a torqued server.
pub struct Client {
    pub(crate) connection: Rc<Connection>,
}

impl std::fmt::Debug for Client {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Client")
            .field("instance", &self.connection.instance)
            .field("models", &self.connection.catalog.models.len())
            .finish()
    }
}

impl Client {
    /// Connects to the server of `instance` with default options.
    pub fn connect(instance: &str) -> Result<Client, ClientError> {
        Client::connect_with(instance, ClientOptions::default())
    }

    /// Connects to the server of `instance` with these options.
    pub fn connect_with(instance: &str, options: ClientOptions) -> Result<Client, ClientError> {
        Ok(Client {
            connection: Rc::new(Connection::open(instance, options)?),
        })
    }

    /// Joins the default Zenoh fleet through `endpoints` (servers on other hosts, `torqued
    /// serve --zenoh-listen …`): the same calls on [`crate::ZenohModel`]s, batches split across
    /// every server of the model.
    #[cfg(feature = "zenoh")]
    pub fn connect_zenoh(endpoints: &[String]) -> Result<crate::ZenohClient, ClientError> {
        crate::ZenohClient::connect(endpoints)
    }

    /// Sets how long every call of this client's handles waits for its answer (the options'
    /// `timeout` until then) before it fails with [`ClientError::Timeout`].
    pub fn set_timeout(&self, timeout: std::time::Duration) {
        self.connection.timeout.set(timeout);
    }

    /// The instance this client talks to.
    pub fn instance(&self) -> &str {
        &self.connection.instance
    }

    /// What the server holds and how it runs.
    pub fn catalog(&self) -> &Catalog {
        &self.connection.catalog
    }

    /// The served models.
    pub fn models(&self) -> &[CatalogModel] {
        &self.connection.catalog.models
    }

    /// Opens a handle for one served model (warms the connection up).
    pub fn model(&self, name: &str) -> Result<ModelHandle, ClientError> {
        let info = self
            .models()
            .iter()
            .find(|m| m.name == name)
            .cloned()
            .ok_or_else(|| ClientError::ModelNotFound {
                name: name.to_string(),
                served: self
                    .models()
                    .iter()
                    .map(|m| m.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
        ModelHandle::open(self.connection.clone(), info)
    }
}
