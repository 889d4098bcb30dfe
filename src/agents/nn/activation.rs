//! The activation between hidden layers, its pass and its derivative.

/// An element-wise nonlinearity after every layer but the last.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Activation {
    /// max(x, 0).
    Relu,
}

impl Activation {
    /// h ← f(h) in place.
    pub fn apply(self, h: &mut [f32]) {
        match self {
            Activation::Relu => h.iter_mut().for_each(|v| *v = v.max(0.0)),
        }
    }

    /// g ← g ⊙ f′ in place, from the activation's outputs `h` (for ReLU
    /// 1[h > 0], autograd's `threshold_backward`).
    pub fn backward(self, g: &mut [f32], h: &[f32]) {
        match self {
            // A select, not a branch: ReLU units are on and off at random, and a
            // mispredicted branch per element cost more than the products here.
            Activation::Relu => g.iter_mut().zip(h).for_each(|(g, &h)| *g = if h > 0.0 { *g } else { 0.0 }),
        }
    }
}
