//! The networks the agents train, on plain `f32` buffers they own.
//!
//! A network ([`Mlp`], or a [`Critic`] ensemble) keeps every parameter in one
//! contiguous buffer; its layers ([`Dense`], an ensemble of `members`
//! independent maps, with an [`Activation`] between them) are offsets into it.
//! A forward pass records what the backward pass needs in a [`Pass`] the agent
//! keeps from update to update, so an update allocates nothing. Every matrix
//! product is one call of [`gemm::gemm`], rlsweep's own products, whose bits
//! do not depend on the CPU, with the bias and the activation (or its
//! derivative) applied as it stores; the backward passes are written out and
//! checked against libtorch's autograd in the tests ([`reference`] holds the
//! libtorch forms). [`Adam`] and
//! [`soft_update`] are loops over whole buffers; [`losses`] holds the critic
//! loss, the Bellman target and the deterministic policy step;
//! [`squashed_gaussian`] SAC's policy; [`categorical`] the value distribution
//! of D4PG's critic. [`Conv2d`] (im2col onto the same products) and
//! [`LayerNorm`] are the layers of the pixel [`Encoder`].

mod activation;
mod adam;
mod buffer;
pub mod categorical;
mod conv;
mod critic;
mod dense;
mod encoder;
pub mod gemm;
mod layer_norm;
pub mod losses;
mod mlp;
mod polyak;
#[cfg(test)]
pub mod reference;
pub mod squashed_gaussian;

pub use activation::Activation;
pub use adam::Adam;
pub use buffer::Buffer;
pub use conv::{Conv2d, ConvShape};
pub use critic::{Critic, MinWork};
pub use dense::Dense;
pub use encoder::{ConvLayer, Encoder, EncoderPass, EncoderShape};
pub use layer_norm::{LayerNorm, NormPass};
pub use mlp::{default_bound, Mlp, MlpShape, Pass};
pub use polyak::soft_update;

#[cfg(test)]
mod conv_tests;
#[cfg(test)]
mod tests;
