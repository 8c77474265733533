//! torqued-client: ask a running torqued server for robot dynamics over iceoryx2 shared memory.
//!
//! ```no_run
//! use torqued_client::Client;
//! let client = Client::connect("torqued")?;
//! let panda = client.model("panda")?;
//! let (q, qd, qdd) = ([0.1; 7], [0.0; 7], [0.0; 7]);
//! let mut tau = [0.0; 7];
//! panda.inverse_dynamics(&q, &qd, &qdd, &mut tau)?;
//! # Ok::<(), torqued_client::ClientError>(())
//! ```
//!
//! Handles are single-threaded (iceoryx2 ports are not `Send`): open one [`Client`] per thread.

pub mod connection;
pub mod error;
pub mod model;

pub use connection::{Client, ClientOptions, Polling};
pub use error::ClientError;
pub use model::{BatchRequest, BatchResponse, ModelHandle, PendingBatch};
pub use torqued_shared::protocol::{Operation, Status};
pub use torqued_shared::{Catalog, CatalogModel};
