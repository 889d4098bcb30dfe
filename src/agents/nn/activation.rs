//! The activation between hidden layers. It is applied as each layer's
//! product is stored, and its derivative as each input gradient is
//! ([`super::gemm::Epilogue`]).

/// An element-wise nonlinearity after every layer but the last.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Activation {
    /// relu(x) = x if x > 0 else 0; its derivative from the outputs h is 1[h > 0]
    /// (autograd's `threshold_backward`).
    Relu,
}
