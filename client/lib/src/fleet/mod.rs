//! Servers on other hosts, over Zenoh (feature `zenoh`): [`ZenohClient`] joins a fleet of
//! torqued servers (`torqued serve --zenoh-listen …`) through explicit endpoints, follows them
//! coming and going by their liveliness tokens, and opens [`ZenohModel`]s whose batch calls
//! split their configurations across every server that serves the same model, in proportion
//! to their workers, and send a share again to the others when its server dies. Keys and
//! bytes: [`torqued_shared::zenoh_wire`].
//!
//! Multicast scouting stays off: the session meets only the endpoints given (or what a Zenoh
//! configuration file given with [`ZenohClient::connect_with_config`] allows).

mod model;
mod share;
mod split;

use std::cell::{Cell, RefCell};
use std::collections::{BTreeMap, BTreeSet};
use std::rc::Rc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use torqued_shared::catalog::Catalog;
use torqued_shared::zenoh_wire::{
    catalog_key, fleet_servers_key, server_of_key, validate_fleet, DEFAULT_FLEET,
};
use zenoh::Wait;

use crate::error::ClientError;
use crate::options::ClientOptions;

pub use model::ZenohModel;

/// The shortest time connecting looks for servers, even with no start wait: the session needs
/// a moment to reach its endpoints.
const FIRST_DISCOVERY: Duration = Duration::from_secs(1);

/// A session in a fleet of torqued servers over Zenoh.
pub struct ZenohClient {
    pub(crate) inner: Rc<Fleet>,
}

impl std::fmt::Debug for ZenohClient {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ZenohClient")
            .field("fleet", &self.inner.fleet)
            .field("servers", &self.inner.catalogs.borrow().len())
            .finish()
    }
}

/// What a client knows of its fleet.
pub(crate) struct Fleet {
    pub(crate) session: zenoh::Session,
    pub(crate) fleet: String,
    pub(crate) options: ClientOptions,
    pub(crate) timeout: Cell<Duration>,
    /// Servers whose liveliness token is up, as the subscriber sees them.
    pub(crate) live: Arc<Mutex<BTreeSet<String>>>,
    _live_subscriber: zenoh::pubsub::Subscriber<()>,
    /// The catalogs of the live servers asked so far.
    pub(crate) catalogs: RefCell<BTreeMap<String, Catalog>>,
    pub(crate) next_id: Cell<u64>,
}

impl Drop for Fleet {
    fn drop(&mut self) {
        let _ = self.session.close().wait();
    }
}

impl ZenohClient {
    /// Joins the default fleet through `endpoints` (e.g. `tcp/10.0.0.2:7447`), with default
    /// options.
    pub fn connect(endpoints: &[String]) -> Result<ZenohClient, ClientError> {
        ZenohClient::connect_with(endpoints, DEFAULT_FLEET, ClientOptions::default())
    }

    /// Joins `fleet` through `endpoints`. Waits up to `options.start_wait` (at least a second)
    /// for a first server; fails with [`ClientError::ServerUnavailable`] when none shows.
    pub fn connect_with(
        endpoints: &[String],
        fleet: &str,
        options: ClientOptions,
    ) -> Result<ZenohClient, ClientError> {
        ZenohClient::connect_with_config(endpoints, fleet, None, options)
    }

    /// [`ZenohClient::connect_with`] from a Zenoh JSON5 configuration file (TLS, access
    /// control, scouting) when one is given; `endpoints` are added to its `connect`.
    pub fn connect_with_config(
        endpoints: &[String],
        fleet: &str,
        config_file: Option<&std::path::Path>,
        options: ClientOptions,
    ) -> Result<ZenohClient, ClientError> {
        validate_fleet(fleet).map_err(ClientError::Transport)?;
        let zenoh_error =
            |what: &str, e: zenoh::Error| ClientError::Transport(format!("Zenoh {what}: {e}"));
        let mut config = match config_file {
            Some(path) => {
                zenoh::Config::from_file(path).map_err(|e| zenoh_error("configuration", e))?
            }
            None => {
                let mut config = zenoh::Config::default();
                config
                    .insert_json5("scouting/multicast/enabled", "false")
                    .map_err(|e| zenoh_error("configuration", e))?;
                // A client listens on nothing.
                config
                    .insert_json5("listen/endpoints", "[]")
                    .map_err(|e| zenoh_error("configuration", e))?;
                config
            }
        };
        if !endpoints.is_empty() {
            let list = serde_json::to_string(endpoints).expect("strings");
            config
                .insert_json5("connect/endpoints", &list)
                .map_err(|e| zenoh_error("endpoints", e))?;
        }
        let session = zenoh::open(config)
            .wait()
            .map_err(|e| zenoh_error("session", e))?;
        let live = Arc::new(Mutex::new(BTreeSet::new()));
        let seen = live.clone();
        let subscriber = session
            .liveliness()
            .declare_subscriber(fleet_servers_key(fleet))
            .history(true)
            .callback(move |sample| {
                let server = server_of_key(sample.key_expr().as_str()).to_string();
                if let Ok(mut live) = seen.lock() {
                    match sample.kind() {
                        zenoh::sample::SampleKind::Put => live.insert(server),
                        zenoh::sample::SampleKind::Delete => live.remove(&server),
                    };
                }
            })
            .wait()
            .map_err(|e| zenoh_error("liveliness subscriber", e))?;
        let inner = Rc::new(Fleet {
            session,
            fleet: fleet.to_string(),
            options,
            timeout: Cell::new(options.timeout),
            live,
            _live_subscriber: subscriber,
            catalogs: RefCell::new(BTreeMap::new()),
            next_id: Cell::new(1),
        });
        let deadline = Instant::now() + options.start_wait.max(FIRST_DISCOVERY);
        inner.refresh(deadline)?;
        if inner.catalogs.borrow().is_empty() {
            return Err(ClientError::ServerUnavailable {
                instance: format!("zenoh fleet '{fleet}'"),
                reason: format!(
                    "no server's liveliness token seen through {} within {:?}",
                    endpoints.join(", "),
                    options.start_wait.max(FIRST_DISCOVERY)
                ),
            });
        }
        Ok(ZenohClient { inner })
    }

    /// Sets how long each call waits for a share's answer before it sends it to another server
    /// (or fails when no other is left).
    pub fn set_timeout(&self, timeout: Duration) {
        self.inner.timeout.set(timeout);
    }

    /// The fleet's name.
    pub fn fleet(&self) -> &str {
        &self.inner.fleet
    }

    /// The servers seen (their ids) and their catalogs.
    pub fn servers(&self) -> Vec<(String, Catalog)> {
        self.inner
            .catalogs
            .borrow()
            .iter()
            .map(|(id, catalog)| (id.clone(), catalog.clone()))
            .collect()
    }

    /// Opens a model that a server of the fleet serves. The first server (by id) that serves
    /// it defines it; servers whose model of that name differs (dof, nq, joint names) are not
    /// used ([`ZenohModel::mismatched`] says which).
    pub fn model(&self, name: &str) -> Result<ZenohModel, ClientError> {
        ZenohModel::open(self.inner.clone(), name)
    }
}

impl Fleet {
    /// Brings the catalogs in line with the live servers: asks those not known yet for their
    /// catalog, forgets those gone. Until `deadline`, keeps looking while none is known.
    pub(crate) fn refresh(&self, deadline: Instant) -> Result<(), ClientError> {
        loop {
            let live: BTreeSet<String> = self.live.lock().map(|l| l.clone()).unwrap_or_default();
            self.catalogs.borrow_mut().retain(|id, _| live.contains(id));
            for id in live {
                if self.catalogs.borrow().contains_key(&id) {
                    continue;
                }
                if let Some(catalog) = self.fetch_catalog(&id) {
                    self.catalogs.borrow_mut().insert(id, catalog);
                }
            }
            if !self.catalogs.borrow().is_empty() || Instant::now() >= deadline {
                return Ok(());
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// A server's catalog, or `None` when it does not answer in time with one.
    fn fetch_catalog(&self, server: &str) -> Option<Catalog> {
        let replies = self
            .session
            .get(catalog_key(&self.fleet, server))
            .timeout(self.timeout.get())
            .wait()
            .ok()?;
        let reply = replies.recv().ok()?;
        let sample = reply.result().ok()?;
        let catalog: Catalog = serde_json::from_slice(&sample.payload().to_bytes()).ok()?;
        (catalog.protocol_version == torqued_shared::PROTOCOL_VERSION).then_some(catalog)
    }

    /// Whether a server's token is still up.
    pub(crate) fn is_live(&self, server: &str) -> bool {
        self.live
            .lock()
            .map(|l| l.contains(server))
            .unwrap_or(false)
    }

    pub(crate) fn next_request_id(&self) -> u64 {
        let id = self.next_id.get();
        self.next_id.set(id.wrapping_add(1));
        id
    }
}
