//! One connection per thread and instance. iceoryx2 ports belong to the thread that created
//! them (they are not `Send`), so each Python thread that calls a model gets its own node,
//! ports and handles, made on its first call and kept for the thread's life: any number of
//! threads may share one `Client` without a lock or a hand-off between threads.

use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;

use torqued_client::{Client, ClientError, ClientOptions, ModelHandle};

/// What a Python `Client` stands for: an instance and how to talk to it.
#[derive(Debug, Clone)]
pub(crate) struct Target {
    pub(crate) instance: String,
    pub(crate) options: ClientOptions,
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
