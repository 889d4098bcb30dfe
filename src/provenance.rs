//! Where results came from: program and library versions, and the CPU.
//!
//! Recorded in every run.json: a run's bytes are reproducible for the same
//! binary on the same machine, so these say what "the same" was.

use serde::{Deserialize, Serialize};

/// rlsweep's version.
pub const RLSWEEP_VERSION: &str = env!("CARGO_PKG_VERSION");
/// The git commit the binary was built from ("unknown" outside a git checkout).
pub const GIT_COMMIT: &str = env!("RLSWEEP_GIT_COMMIT");
/// The libtorch the binary was built against (from its `build-version` file).
pub const LIBTORCH_VERSION: &str = env!("RLSWEEP_LIBTORCH_VERSION");

/// CPU features that change which numeric kernels libtorch runs.
const KERNEL_FEATURES: [&str; 8] =
    ["sse4_2", "avx", "avx2", "fma", "avx512f", "avx512_vnni", "avx512_bf16", "amx_tile"];

/// The processor, as /proc/cpuinfo names it.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Eq)]
pub struct Cpu {
    /// Model name.
    pub model: String,
    /// Logical CPUs.
    pub logical_cpus: usize,
    /// Which of the vector-instruction features libtorch dispatches on are present.
    pub features: Vec<String>,
}

impl Cpu {
    /// Whether a run trained on `other` should give the same bytes here: the
    /// same model and the same kernel-selecting features (MKL and libtorch pick
    /// their float kernels by both, and different kernels round differently).
    pub fn same_kernels(&self, other: &Cpu) -> bool {
        self.model == other.model && self.features == other.features
    }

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
    fn kernels_are_the_same_only_for_the_same_model_and_features() {
        let intel = Cpu { model: "Intel(R) Xeon(R) Processor".into(), logical_cpus: 2, features: vec!["avx2".into()] };
        let more_cpus = Cpu { logical_cpus: 16, ..intel.clone() };
        let avx512 = Cpu { features: vec!["avx2".into(), "avx512f".into()], ..intel.clone() };
        let amd = Cpu { model: "AMD EPYC".into(), ..intel.clone() };
        assert!(intel.same_kernels(&more_cpus), "the core count does not pick kernels");
        assert!(!intel.same_kernels(&avx512) && !intel.same_kernels(&amd));
        assert_eq!(avx512.describe(), "Intel(R) Xeon(R) Processor (avx2, avx512f)");
        let here = cpu();
        assert!(here.same_kernels(&cpu()), "this machine matches itself");
    }
}
