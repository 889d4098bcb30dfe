//! Where results came from: program versions, the numerics, and the CPU.
//!
//! Recorded in every run.json. A run's bytes are a function of its spec and
//! of the numerics version ([`NUMERICS_VERSION`]): the same on every CPU.

use serde::{Deserialize, Serialize};

/// rlsweep's version.
pub const RLSWEEP_VERSION: &str = env!("CARGO_PKG_VERSION");
/// The git commit the binary was built from ("unknown" outside a git checkout).
pub const GIT_COMMIT: &str = env!("RLSWEEP_GIT_COMMIT");
/// Version of what a run's floats are made of: rlsweep's own matrix products
/// (`agents::nn::gemm`'s definition) and elementary functions (`math`). Runs
/// of one numerics version give the same bytes on every CPU and every path
/// of the products; a run.json without the field (version 0) was trained
/// with the CPU's BLAS (MKL), whose bytes depended on the processor. A change
/// of the numerics changes bytes, so it comes with a `TRAJECTORY_VERSION` bump.
pub const NUMERICS_VERSION: u32 = 1;

/// CPU features recorded in run.json (the vector instructions a run's paths may use).
const KERNEL_FEATURES: [&str; 8] =
    ["sse4_2", "avx", "avx2", "fma", "avx512f", "avx512_vnni", "avx512_bf16", "amx_tile"];

/// The processor, as /proc/cpuinfo names it.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Eq)]
pub struct Cpu {
    /// Model name.
    pub model: String,
    /// Logical CPUs.
    pub logical_cpus: usize,
    /// Which of the vector-instruction features of [`KERNEL_FEATURES`] are present.
    pub features: Vec<String>,
}

impl Cpu {
    /// `model (feature, …)`, for messages.
    pub fn describe(&self) -> String {
        format!("{} ({})", self.model, self.features.join(", "))
    }
}

/// Reads the CPU description (empty fields where /proc/cpuinfo is unavailable).
pub fn cpu() -> Cpu {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let field = |name: &str| {
        info.lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_once(':'))
            .map(|(_, v)| v.trim().to_owned())
            .unwrap_or_default()
    };
    let flags = field("flags");
    let flags: Vec<&str> = flags.split_whitespace().collect();
    Cpu {
        model: field("model name"),
        logical_cpus: std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        features: KERNEL_FEATURES.iter().filter(|f| flags.contains(f)).map(|f| f.to_string()).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cpu_is_described_by_model_and_features() {
        let intel = Cpu {
            model: "Intel(R) Xeon(R) Processor".into(),
            logical_cpus: 2,
            features: vec!["avx2".into(), "avx512f".into()],
        };
        assert_eq!(intel.describe(), "Intel(R) Xeon(R) Processor (avx2, avx512f)");
        let here = cpu();
        assert_eq!(here, cpu(), "this machine reads the same twice");
        assert!(here.features.iter().all(|f| KERNEL_FEATURES.contains(&f.as_str())));
    }
}
