//! One connection per thread and instance. iceoryx2 ports belong to the thread that created
//! them (they are not `Send`), so each Python thread that calls a model gets its own node,
//! ports and handles, made on its first call and kept for the thread's life: any number of
//! threads may share one `Client` without a lock or a hand-off between threads.

use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;

use torqued_client::{Client, ClientError, ClientOptions, ModelHandle, ZenohClient, ZenohModel};

/// What a Python `Client` stands for: an instance and how to talk to it, or a Zenoh fleet.
#[derive(Debug, Clone)]
pub(crate) struct Target {
    pub(crate) instance: String,
    pub(crate) options: ClientOptions,
    /// `Client(zenoh=[...])`: the servers of a fleet on other hosts instead of the instance.
    pub(crate) zenoh: Option<ZenohTarget>,
}

/// A Zenoh fleet reached through endpoints.
#[derive(Debug, Clone)]
pub(crate) struct ZenohTarget {
    pub(crate) endpoints: Vec<String>,
    pub(crate) fleet: String,
}

impl ZenohTarget {
    /// A thread's session per fleet, endpoints and options (two `Client`s with different
    /// timeouts keep their own).
    fn key(&self, options: &ClientOptions) -> String {
        format!(
            "{}|{}|{:?}|{:?}",
            self.fleet,
            self.endpoints.join(","),
            options.timeout,
            options.reattach_timeout
        )
    }
}

/// A thread's session in a fleet and its models.
struct ThreadFleet {
    client: ZenohClient,
    models: HashMap<String, Rc<ZenohModel>>,
}

thread_local! {
    static FLEETS: RefCell<HashMap<String, ThreadFleet>> = RefCell::new(HashMap::new());
}

/// A fresh session of this thread in the fleet (the servers' catalogs fetched now): every
/// server's models, each once.
pub(crate) fn connect_zenoh(
    zenoh: &ZenohTarget,
    options: ClientOptions,
) -> Result<torqued_client::Catalog, ClientError> {
    let client = ZenohClient::connect_with(&zenoh.endpoints, &zenoh.fleet, options)?;
    let servers = client.servers();
    let mut catalog = servers
        .first()
        .map(|(_, c)| c.clone())
        .expect("connected to at least one server");
    for (_, other) in &servers[1..] {
        for model in &other.models {
            if !catalog.models.iter().any(|m| m.name == model.name) {
                catalog.models.push(model.clone());
            }
        }
    }
    catalog.max_batch = servers.iter().map(|(_, c)| c.max_batch).min().unwrap_or(1);
    FLEETS.with(|fleets| {
        fleets.borrow_mut().insert(
            zenoh.key(&options),
            ThreadFleet {
                client,
                models: HashMap::new(),
            },
        )
    });
    Ok(catalog)
}

/// Runs `f` with this thread's model `model` of the fleet, joining it first if this thread has
/// not yet.
pub(crate) fn with_zenoh_model<T>(
    zenoh: &ZenohTarget,
    options: ClientOptions,
    model: &str,
    f: impl FnOnce(&ZenohModel) -> Result<T, ClientError>,
) -> Result<T, ClientError> {
    let key = zenoh.key(&options);
    if !FLEETS.with(|fleets| fleets.borrow().contains_key(&key)) {
        connect_zenoh(zenoh, options)?;
    }
    let handle = FLEETS.with(|fleets| -> Result<Rc<ZenohModel>, ClientError> {
        let mut fleets = fleets.borrow_mut();
        let fleet = fleets.get_mut(&key).expect("joined above");
        if let Some(handle) = fleet.models.get(model) {
            return Ok(handle.clone());
        }
        let handle = Rc::new(fleet.client.model(model)?);
        fleet.models.insert(model.to_string(), handle.clone());
        Ok(handle)
    })?;
    f(&handle)
}

struct ThreadConnection {
    client: Client,
    handles: HashMap<String, Rc<ModelHandle>>,
}

thread_local! {
    static CONNECTIONS: RefCell<HashMap<String, ThreadConnection>> = RefCell::new(HashMap::new());
}

/// A fresh connection of this thread to the instance, replacing any it had.
fn open(
    connections: &mut HashMap<String, ThreadConnection>,
    target: &Target,
) -> Result<(), ClientError> {
    let client = Client::connect_with(&target.instance, target.options)?;
    connections.insert(
        target.instance.clone(),
        ThreadConnection {
            client,
            handles: HashMap::new(),
        },
    );
    Ok(())
}

/// A fresh connection on this thread (the catalog fetched now), kept for later calls.
pub(crate) fn connect(target: &Target) -> Result<torqued_client::Catalog, ClientError> {
    CONNECTIONS.with(|connections| {
        let mut connections = connections.borrow_mut();
        open(&mut connections, target)?;
        Ok(connections[&target.instance].client.catalog().clone())
    })
}

/// This thread's handle on `model`, connecting and opening it first if this thread has none
/// yet.
pub(crate) fn handle(target: &Target, model: &str) -> Result<Rc<ModelHandle>, ClientError> {
    CONNECTIONS.with(|connections| {
        let mut connections = connections.borrow_mut();
        if !connections.contains_key(&target.instance) {
            open(&mut connections, target)?;
        }
        let connection = connections.get_mut(&target.instance).expect("opened above");
        if let Some(handle) = connection.handles.get(model) {
            return Ok(handle.clone());
        }
        let handle = Rc::new(connection.client.model(model)?);
        connection.handles.insert(model.to_string(), handle.clone());
        Ok(handle)
    })
}

/// Runs `f` with this thread's handle on `model` (see [`handle`]).
pub(crate) fn with_handle<T>(
    target: &Target,
    model: &str,
    f: impl FnOnce(&ModelHandle) -> Result<T, ClientError>,
) -> Result<T, ClientError> {
    // The map is not borrowed while the call runs (it may take long, and could re-enter).
    let handle = handle(target, model)?;
    f(&handle)
}
