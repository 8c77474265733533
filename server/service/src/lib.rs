//! torqued-server: the iceoryx2 service over the dynamics library (`torqued-dynamics`) and its
//! settings. The `torqued` binary (its command line in `src/cli/`) is a thin layer over this.
//!
//! - [`config`]: settings from the command line, a TOML file and defaults (plain data).
//! - [`service`]: the service — ports, the loop, answering requests, large batches.
//! - [`dead_processes`]: what dead processes leave, cleared without waiting on it for good.
//! - [`leftovers`]: removing what an unused instance left (clean exit, `torqued cleanup`).
//! - [`realtime`]: SCHED_FIFO for the service thread (`--realtime-priority`).
//! - [`logging`]: the server's log; [`root_dir`]: the instance's private root directory;
//!   [`shm_files`]: its files in /dev/shm, none foreign, none writable by others.
//! - `zenoh_front`: the same requests over Zenoh, for clients on other hosts.

#![warn(missing_docs)]

pub mod config;
pub mod dead_processes;
pub mod leftovers;
pub mod logging;
pub mod realtime;
pub mod root_dir;
pub mod service;
pub mod shm_files;
mod zenoh_front;
