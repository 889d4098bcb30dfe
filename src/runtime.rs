//! Process-wide set-up that every command needs before any tensor exists.

use std::sync::Once;

/// Bytes above which glibc malloc serves a request with mmap. Raised so the
/// many mid-sized tensors of an update are recycled from the heap instead of
/// being mapped and unmapped each time (20–30% faster small-batch updates here).
const MMAP_THRESHOLD: i32 = 32 << 20; // glibc's maximum on 64-bit
/// Free heap top kept before glibc returns memory to the system.
const TRIM_THRESHOLD: i32 = 256 << 20;

/// One libtorch thread per run (parallelism is across runs), and malloc tuning.
/// Idempotent; call at start-up.
pub fn init() {
    static INIT: Once = Once::new();
    INIT.call_once(|| {
        // SAFETY: mallopt only changes allocator parameters; called once, early.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD);
            libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD);
        }
        tch::set_num_threads(1);
        tch::set_num_interop_threads(1);
    });
}

/// Sets libtorch's intra-op threads (a Slurm task given several CPUs uses
/// them all). More than one thread may change the low bits of results: run
/// ids do not record it, so keep 1 where byte-identical CSVs matter.
pub fn set_threads(threads: usize) {
    tch::set_num_threads(threads.clamp(1, 1024) as i32);
}
