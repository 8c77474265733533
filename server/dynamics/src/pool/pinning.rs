//! Pinning threads to cores (`--pin-cores`).

/// Pins the calling thread to core `index` (modulo the cores there are); false if it could not.
pub fn pin_current_thread(index: usize) -> bool {
    match core_affinity::get_core_ids() {
        Some(cores) if !cores.is_empty() => {
            core_affinity::set_for_current(cores[index % cores.len()])
        }
        _ => false,
    }
}
