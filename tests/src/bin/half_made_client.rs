//! A client that dies the way an unlucky one does: SIGKILLed by itself inside iceoryx2's
//! creation of its first connection, after `shm_open` made the file and before `ftruncate`
//! sized it, which leaves an empty file of a dead node (the window a kill 2–30 ms after start
//! hits now and then, hit here every time).
//!
//! `half_made_client INSTANCE`

use torqued_client::Client;

/// Replaces the C library's `ftruncate` for this program (the executable's definition is
/// the one its own calls resolve to): the first time it is asked to size a file whose name
/// says it is a connection, the process kills itself instead; otherwise it does what
/// `ftruncate` does, through the system call.
#[no_mangle]
pub extern "C" fn ftruncate(fd: libc::c_int, length: libc::off_t) -> libc::c_int {
    let link = format!("/proc/self/fd/{fd}");
    if std::fs::read_link(&link).is_ok_and(|target| target.to_string_lossy().contains("connection"))
    {
        // SAFETY: kill and getpid take no pointers; SIGKILL ends the process here.
        unsafe {
            libc::kill(libc::getpid(), libc::SIGKILL);
        }
    }
    // SAFETY: the ftruncate system call with the caller's own arguments, as the C library's
    // wrapper would make it (it takes no pointers).
    unsafe { libc::syscall(libc::SYS_ftruncate, fd, length) as libc::c_int }
}

fn main() {
    let instance = std::env::args()
        .nth(1)
        .expect("usage: half_made_client INSTANCE");
    let client = Client::connect(&instance);
    // Reached only if no connection file was ever sized.
    eprintln!("half_made_client survived: {:?}", client.map(|_| ()));
    std::process::exit(3);
}
