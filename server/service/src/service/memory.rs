//! Shared memory is bounded: before a large response is loaned and written, the server checks
//! that the instance's files in /dev/shm (every request, response and connection of every
//! client together) stay under `--max-shared-memory-mib`, and that /dev/shm itself can still
//! back the pages the response may touch. A page of a tmpfs file that /dev/shm cannot back is
//! SIGBUS on first write; checked here, it is an `OutOfMemory` status instead.
//!
//! What is counted is resident memory (each file's allocated blocks), so a burst's pages count
//! until their files go: a client's connection and segments when it leaves, the server's own
//! response segments (which iceoryx2 reuses chunk by chunk) when the server stops.

use std::os::unix::fs::MetadataExt;

use torqued_shared::services::SHM_DIR;

use crate::shm_files::instance_files;

/// Responses smaller than this are not checked: the check lists /dev/shm (tens of
/// microseconds, and it allocates), which only a response that takes far longer to compute
/// can afford; and a small response's pages were, all but certainly, touched before.
pub(crate) const CHECK_FROM_BYTES: usize = 1 << 20;
/// Free space /dev/shm keeps after any response, for everything else on the machine.
const FREE_RESERVE_BYTES: u64 = 64 << 20;

/// The limit and where to look.
#[derive(Debug)]
pub(crate) struct MemoryGuard {
    instance: String,
    limit_bytes: u64,
}

impl MemoryGuard {
    pub(crate) fn new(instance: &str, limit_bytes: u64) -> MemoryGuard {
        MemoryGuard {
            instance: instance.to_string(),
            limit_bytes,
        }
    }

    /// `Ok` if a response of `bytes` may be written; otherwise the MiB still available.
    pub(crate) fn admit(&self, bytes: usize) -> Result<(), u32> {
        if bytes < CHECK_FROM_BYTES {
            return Ok(());
        }
        let bytes = bytes as u64;
        let free = shm_free_bytes().saturating_sub(FREE_RESERVE_BYTES);
        let within_limit = self.limit_bytes.saturating_sub(self.resident_bytes());
        let available = free.min(within_limit);
        if bytes <= available {
            Ok(())
        } else {
            Err((available >> 20).min(u32::MAX as u64) as u32)
        }
    }

    /// Bytes the instance's files hold in /dev/shm.
    fn resident_bytes(&self) -> u64 {
        instance_files(&self.instance)
            .iter()
            .filter_map(|(path, _)| std::fs::symlink_metadata(path).ok())
            .map(|meta| meta.blocks() * 512)
            .sum()
    }
}

/// Bytes an unprivileged process may still allocate in /dev/shm (0 if it cannot be read: then
/// nothing large is written).
fn shm_free_bytes() -> u64 {
    rustix::fs::statvfs(SHM_DIR)
        .map(|stat| stat.f_bavail.saturating_mul(stat.f_frsize))
        .unwrap_or(0)
}
