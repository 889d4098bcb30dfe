//! Process-wide set-up that every command needs before any run.

use std::sync::Once;

/// Bytes above which glibc malloc serves a request with mmap. Raised so that
/// the mid-sized buffers of a run's first updates are recycled from the heap
/// instead of being mapped and unmapped each time.
const MMAP_THRESHOLD: i32 = 32 << 20; // glibc's maximum on 64-bit
/// Free heap top kept before glibc returns memory to the system.
const TRIM_THRESHOLD: i32 = 256 << 20;

/// Malloc tuning. Idempotent; call at start-up.
pub fn init() {
    static INIT: Once = Once::new();
    INIT.call_once(|| {
        // SAFETY: mallopt only changes allocator parameters; called once, early.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD);
            libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD);
        }
    });
}

/// The machine's memory in bytes (`MemTotal` of /proc/meminfo), where it can be read.
pub fn memory_bytes() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Checks `RLSWEEP_KERNEL` (the products' path, see
/// [`crate::agents::nn::gemm::Kernel::from_env`]) before any product: a name
/// that is not a path, or one this CPU lacks, is an error naming the choices.
pub fn check_kernel() -> Result<crate::agents::nn::gemm::Kernel, crate::Error> {
    crate::agents::nn::gemm::Kernel::from_env().map_err(crate::Error::Kernel)
}

/// Makes this thread's floating-point unit flush subnormal results to zero and
/// read subnormal inputs as zero (x86-64 MXCSR FTZ and DAZ; aarch64 FPCR FZ),
/// as `torch.set_flush_denormal(True)` does (every path of the products obeys it alike). Adam's moment estimates of
/// parameters whose gradient stays zero (a ReLU unit that is off for the whole
/// batch) decay geometrically through the subnormal range, where every
/// multiply takes a microcode assist: 7× slower updates of those tensors here.
/// Values below 1.2·10⁻³⁸ become 0; nothing a run reports changes beyond that.
/// The setting is per thread: [`crate::train`] calls it on the thread of each run.
pub fn flush_denormals() {
    #[cfg(target_arch = "x86_64")]
    {
        const FTZ: u32 = 1 << 15;
        const DAZ: u32 = 1 << 6;
        let mut csr: u32 = 0;
        // SAFETY: stmxcsr/ldmxcsr read and write this thread's SSE control
        // register through a valid pointer to a local; only the FTZ and DAZ
        // bits change (every x86-64 CPU since SSE3 has DAZ).
        unsafe {
            std::arch::asm!("stmxcsr [{}]", in(reg) &mut csr, options(nostack, preserves_flags));
            csr |= FTZ | DAZ;
            std::arch::asm!("ldmxcsr [{}]", in(reg) &csr, options(nostack, preserves_flags, readonly));
        }
    }
    #[cfg(target_arch = "aarch64")]
    {
        const FZ: u64 = 1 << 24;
        // SAFETY: reads and writes this thread's FPCR; only the FZ bit changes.
        unsafe {
            let mut fpcr: u64;
            std::arch::asm!("mrs {}, fpcr", out(reg) fpcr, options(nomem, nostack, preserves_flags));
            fpcr |= FZ;
            std::arch::asm!("msr fpcr, {}", in(reg) fpcr, options(nomem, nostack, preserves_flags));
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn flush_denormals_makes_subnormal_products_zero() {
        let handle = std::thread::spawn(|| {
            let tiny = std::hint::black_box(1e-30f32);
            let before = tiny * std::hint::black_box(1e-10f32);
            super::flush_denormals();
            let after = tiny * std::hint::black_box(1e-10f32);
            (before, after)
        });
        let (before, after) = handle.join().unwrap();
        assert!(before > 0.0 && before < f32::MIN_POSITIVE, "1e-40 is subnormal without the flag: {before}");
        assert_eq!(after, 0.0, "and flushed to zero with it");
        // Other threads keep IEEE behaviour.
        assert!(std::hint::black_box(1e-30f32) * std::hint::black_box(1e-10f32) > 0.0);
    }
}
