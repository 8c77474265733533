//! The naive alternative: the same computation behind a Unix-domain socket, request/response
//! of raw little-endian f64, served by a child process.

use std::io::{Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;
use torqued_dynamics::algorithm::rnea::rnea_unchecked;
use torqued_dynamics::model::source::{load_model, LoadOptions};
use torqued_dynamics::Data;

/// `torquectl bench uds-server`: answers `[q | q̇ | q̈]` with τ until the peer hangs up.
pub fn serve(socket: &Path, model: &str) -> anyhow::Result<()> {
    let model = load_model(model, LoadOptions::default())?;
    let n = model.dof();
    let _ = std::fs::remove_file(socket);
    let listener =
        UnixListener::bind(socket).with_context(|| format!("bind {}", socket.display()))?;
    let (mut stream, _) = listener.accept()?;
    let mut data = Data::new(&model);
    let mut request = vec![0u8; 3 * n * 8];
    let mut values = vec![0.0; 3 * n];
    let mut tau = vec![0.0; n];
    let mut response = vec![0u8; n * 8];
    while stream.read_exact(&mut request).is_ok() {
        for (v, bytes) in values.iter_mut().zip(request.chunks_exact(8)) {
            *v = f64::from_le_bytes(bytes.try_into().expect("8 bytes"));
        }
        rnea_unchecked(
            &model,
            &mut data,
            &values[..n],
            &values[n..2 * n],
            &values[2 * n..],
            &mut tau,
        );
        for (bytes, t) in response.chunks_exact_mut(8).zip(&tau) {
            bytes.copy_from_slice(&t.to_le_bytes());
        }
        if stream.write_all(&response).is_err() {
            break;
        }
    }
    let _ = std::fs::remove_file(socket);
    Ok(())
}

/// A child process serving over a socket, and the connection to it.
pub struct UdsPeer {
    child: Child,
    stream: UnixStream,
    path: PathBuf,
    request: Vec<u8>,
    response: Vec<u8>,
}

impl UdsPeer {
    pub fn start(model: &str, dof: usize) -> anyhow::Result<UdsPeer> {
        let path = std::env::temp_dir().join(format!("torquectl-uds-{}.sock", std::process::id()));
        let _ = std::fs::remove_file(&path);
        let child = Command::new(std::env::current_exe()?)
            .args(["bench", "uds-server", "--model", model, "--socket"])
            .arg(&path)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .spawn()
            .context("start the socket peer")?;
        let deadline = Instant::now() + Duration::from_secs(10);
        let stream = loop {
            match UnixStream::connect(&path) {
                Ok(stream) => break stream,
                Err(_) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(10))
                }
                Err(e) => return Err(e).context("connect to the socket peer"),
            }
        };
        Ok(UdsPeer {
            child,
            stream,
            path,
            request: vec![0u8; 3 * dof * 8],
            response: vec![0u8; dof * 8],
        })
    }

    /// One round trip of `[q | q̇ | q̈]` → τ.
    pub fn round_trip(&mut self, config: &[f64], tau: &mut [f64]) -> anyhow::Result<()> {
        for (bytes, v) in self.request.chunks_exact_mut(8).zip(config) {
            bytes.copy_from_slice(&v.to_le_bytes());
        }
        self.stream.write_all(&self.request)?;
        self.stream.read_exact(&mut self.response)?;
        for (t, bytes) in tau.iter_mut().zip(self.response.chunks_exact(8)) {
            *t = f64::from_le_bytes(bytes.try_into().expect("8 bytes"));
        }
        Ok(())
    }
}

impl Drop for UdsPeer {
    fn drop(&mut self) {
        let _ = self.stream.shutdown(std::net::Shutdown::Both);
        let _ = self.child.wait();
        let _ = std::fs::remove_file(&self.path);
    }
}
