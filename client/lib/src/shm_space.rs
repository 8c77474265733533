//! Room in /dev/shm before a large request is written. A request is loaned in a shared-memory
//! segment (a tmpfs file in /dev/shm) whose pages are allocated when first written; a page
//! that a full /dev/shm cannot back is SIGBUS in the writing process — this client, in its own
//! writes into the loan. So before a large request is handed out, the free space of /dev/shm is
//! compared with the bytes about to be written, and a request that would not fit is refused
//! with [`ClientError::SharedMemoryFull`] instead.
//!
//! What remains: the check is made once, when the request is loaned, and the pages are
//! written afterwards. Another process (the server writing a response, another client, anyone
//! using /dev/shm) may take the space in between, and then a write can still meet SIGBUS; the
//! margin ([`MARGIN_BYTES`]) makes that less likely, it cannot rule it out. Ruling it out would
//! take reserving the pages when the loan is made (`fallocate` on the segment's file, which
//! iceoryx2 makes and does not expose) or writing under a SIGBUS handler. The check also errs
//! the other way: pages of a segment that an earlier request already wrote are backed and need
//! no more room, yet they are counted, so a nearly full /dev/shm may refuse a request that
//! would have fitted.

use torqued_shared::services::SHM_DIR;

use crate::error::ClientError;

/// Requests smaller than this are not checked: one `statvfs` per request would cost a small
/// request's round trip a good part of its time, and a small request's pages were, all but
/// certainly, written before (a handle's segments are reused from one request to the next).
pub(crate) const CHECK_FROM_BYTES: usize = 1 << 20;
/// Free space /dev/shm must keep beyond the request's own bytes: the pages iceoryx2 touches
/// besides the payload (header, page rounding), and some room for what others write at the
/// same time.
pub(crate) const MARGIN_BYTES: u64 = 16 << 20;

/// `Ok` if a request of `bytes` may be written into shared memory now.
pub(crate) fn check_room(bytes: usize) -> Result<(), ClientError> {
    if bytes < CHECK_FROM_BYTES {
        return Ok(());
    }
    admit(bytes as u64, shm_free_bytes())
}

/// Whether `bytes` fit in `free` bytes of /dev/shm with the margin kept. `free` unknown
/// (`statvfs` failed): admitted, as before the check, since refusing every large request on a
/// system whose /dev/shm cannot be asked would be worse than the risk.
fn admit(bytes: u64, free: Option<u64>) -> Result<(), ClientError> {
    let Some(free) = free else {
        return Ok(());
    };
    if bytes.saturating_add(MARGIN_BYTES) <= free {
        Ok(())
    } else {
        Err(ClientError::SharedMemoryFull {
            needed_mib: bytes.div_ceil(1 << 20),
            free_mib: free >> 20,
        })
    }
}

/// Bytes an unprivileged process may still allocate in /dev/shm.
fn shm_free_bytes() -> Option<u64> {
    rustix::fs::statvfs(SHM_DIR)
        .ok()
        .map(|stat| stat.f_bavail.saturating_mul(stat.f_frsize))
}

#[cfg(test)]
mod tests {
    use super::*;

    const MIB: u64 = 1 << 20;

    #[test]
    fn a_request_fits_only_with_the_margin_kept() {
        assert_eq!(admit(100 * MIB, Some(100 * MIB + MARGIN_BYTES)), Ok(()));
        assert_eq!(
            admit(100 * MIB, Some(100 * MIB + MARGIN_BYTES - 1)),
            Err(ClientError::SharedMemoryFull {
                needed_mib: 100,
                free_mib: 115,
            })
        );
        // A full /dev/shm refuses, and the message says what was needed and what was free.
        let error = admit(3 * MIB + 1, Some(0)).unwrap_err();
        assert_eq!(
            error,
            ClientError::SharedMemoryFull {
                needed_mib: 4,
                free_mib: 0
            }
        );
        let text = error.to_string();
        assert!(
            text.contains("/dev/shm") && text.contains("4 MiB") && text.contains("0 MiB free"),
            "{text}"
        );
        // No answer from statvfs: admitted, as without the check.
        assert_eq!(admit(u64::MAX, None), Ok(()));
    }

    #[test]
    fn small_requests_are_not_checked_and_this_machine_has_room_for_one_mib() {
        // Below the threshold nothing is asked, whatever /dev/shm holds.
        assert_eq!(check_room(CHECK_FROM_BYTES - 1), Ok(()));
        // A real statvfs of /dev/shm (which iceoryx2 needs anyway) answers.
        assert!(shm_free_bytes().is_some());
        if shm_free_bytes().unwrap() > 64 * MIB {
            assert_eq!(check_room(CHECK_FROM_BYTES), Ok(()));
        }
        // Far more than any /dev/shm holds is refused.
        assert!(matches!(
            check_room(usize::MAX / 2),
            Err(ClientError::SharedMemoryFull { .. })
        ));
    }
}
