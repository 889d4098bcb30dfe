//! The Tree-structured Parzen Estimator (Bergstra et al. 2011) as Optuna's
//! `TPESampler` runs it by default: independent per parameter, with the
//! prior, the "magic clip" and its γ and weights.
//!
//! The scored configurations, best first, are split into the best γ(n) =
//! min(⌈n/10⌉, 25) and the rest. For each parameter, one Parzen estimator
//! l(x) is fitted on the best and one, g(x), on the rest; a proposal draws
//! `candidates` values from l and keeps the one of largest l(x)/g(x) — the
//! value of largest expected improvement (Bergstra et al., eq. 2–3).
//!
//! Everything lives in the unit cube of [`Distribution::at`]: a uniform
//! parameter's u is linear in x, a log-uniform one's in ln x (Optuna's
//! transform), an integer's bins of equal width span [low − ½, high + ½]
//! (Optuna's step), so Optuna's bandwidths — affine in the range — are the
//! same here. Each estimator is a mixture of one kernel per observation and
//! the prior (a kernel at the middle, as wide as the range, weight 1):
//!
//! - continuous: normals truncated to [0, 1], σ_i the larger gap to the
//!   neighbours of μ_i among the observations and the ends (the outermost
//!   take their inner gap), clipped to [1/min(100, n + 2), 1] (Optuna 5);
//! - integers: the same normals, each bin's probability the mass over it;
//! - choices: per observation, prior/(n + 1) on every value plus 1 on its own.
//!
//! A batch of proposals is made as Optuna's `constant_liar` makes them: each
//! proposal counts the batch's earlier ones among the rest (as if they had
//! scored worst), so a batch spreads out. Every draw comes from the given
//! generator and every function from [`crate::math`]: the same scores and
//! seed give the same proposals on every machine.

use super::space::{Distribution, Space};
use crate::math;
use crate::rng::Rng;
use rand::Rng as _;
use serde::{Deserialize, Serialize};

/// How `sampler: tpe` proposes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct TpeSettings {
    /// Configurations of the scrambled Sobol sequence before the first model (Optuna's `n_startup_trials`).
    pub startup: usize,
    /// Configurations proposed a round, from every configuration scored before it.
    pub batch: usize,
    /// Values drawn from l(x) per parameter and proposal (Optuna's `n_ei_candidates`).
    pub candidates: usize,
}

impl Default for TpeSettings {
    fn default() -> Self {
        TpeSettings { startup: 10, batch: 4, candidates: 24 }
    }
}

/// γ(n): how many of `n` scored configurations form l(x).
pub fn below_count(n: usize) -> usize {
    n.div_ceil(10).min(25)
}

/// The kernels' weights of `n` observations, oldest first: equal up to 25,
/// then the 25 newest 1 and the older ones rising linearly from 1/n.
pub fn weights(n: usize) -> Vec<f64> {
    if n < 25 {
        return vec![1.0; n];
    }
    let ramp = n - 25;
    let mut w: Vec<f64> = (0..ramp)
        .map(|i| {
            let (a, b) = (1.0 / n as f64, 1.0);
            if ramp == 1 {
                a
            } else {
                a + (b - a) * i as f64 / (ramp - 1) as f64
            }
        })
        .collect();
    w.extend(std::iter::repeat_n(1.0, 25));
    w
}

/// What a parameter is in the unit cube.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Axis {
    Continuous,
    /// Integers: this many bins of equal width.
    Bins(usize),
    /// A choice of this many values.
    Categories(usize),
}

impl Axis {
    fn of(d: &Distribution) -> Axis {
        match d {
            Distribution::Uniform { .. } | Distribution::LogUniform { .. } => Axis::Continuous,
            Distribution::Int { low, high } => Axis::Bins((high - low + 1) as usize),
            Distribution::Choice(values) => Axis::Categories(values.len()),
        }
    }

    /// The bin (or value) of `u`, for integers and choices.
    fn bin(self, u: f64) -> usize {
        let k = match self {
            Axis::Bins(k) | Axis::Categories(k) => k,
            Axis::Continuous => return 0,
        };
        ((u * k as f64) as usize).min(k - 1)
    }

    /// The middle of bin `i`: where a discrete value sits in the cube.
    fn centre(self, i: usize) -> f64 {
        match self {
            Axis::Bins(k) | Axis::Categories(k) => (i as f64 + 0.5) / k as f64,
            Axis::Continuous => unreachable!("a continuous axis has no bins"),
        }
    }
}

/// Φ(z), the standard normal CDF.
fn normal_cdf(z: f64) -> f64 {
    0.5 * math::erfc(-z / std::f64::consts::SQRT_2)
}

/// ln Σ exp(xᵢ), the largest taken out first.
fn ln_sum_exp(x: &[f64]) -> f64 {
    let max = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if max == f64::NEG_INFINITY {
        return max;
    }
    max + math::ln(x.iter().map(|&v| math::exp(v - max)).sum::<f64>())
}

/// One parameter's Parzen estimator: a mixture over the observations and the prior.
#[derive(Debug, Clone, PartialEq)]
pub struct Parzen {
    axis: Axis,
    /// The components' weights, summing to 1; the prior's is last.
    weights: Vec<f64>,
    /// Normal kernels' centres and widths (continuous and integer axes).
    mu: Vec<f64>,
    sigma: Vec<f64>,
    /// Each component's probability of each value (choices).
    probs: Vec<Vec<f64>>,
}

impl Parzen {
    /// The estimator of observations `x` (points of the cube, oldest first) on `axis`.
    fn fit(axis: Axis, x: &[f64]) -> Parzen {
        let n = x.len();
        let mut weights = weights(n);
        weights.push(1.0);
        let total: f64 = weights.iter().sum();
        weights.iter_mut().for_each(|w| *w /= total);
        if let Axis::Categories(k) = axis {
            let probs = (0..=n)
                .map(|i| {
                    let mut p = vec![1.0 / (n + 1) as f64; k];
                    if i < n {
                        p[axis.bin(x[i])] += 1.0;
                    }
                    let sum: f64 = p.iter().sum();
                    p.iter().map(|v| v / sum).collect()
                })
                .collect();
            return Parzen { axis, weights, mu: Vec::new(), sigma: Vec::new(), probs };
        }
        let mu: Vec<f64> = match axis {
            Axis::Bins(_) => x.iter().map(|&u| axis.centre(axis.bin(u))).collect(),
            _ => x.to_vec(),
        };
        // σ from the gaps between the sorted centres and the ends (a stable sort: tied
        // centres keep their order).
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| mu[a].total_cmp(&mu[b]));
        let mut ends = vec![0.0];
        ends.extend(order.iter().map(|&i| mu[i]));
        ends.push(1.0);
        let mut sorted_sigma: Vec<f64> =
            (0..n).map(|j| (ends[j + 1] - ends[j]).max(ends[j + 2] - ends[j + 1])).collect();
        if n >= 2 {
            sorted_sigma[0] = ends[2] - ends[1];
            sorted_sigma[n - 1] = ends[n] - ends[n - 1];
        }
        let mut sigma = vec![0.0; n];
        for (j, &i) in order.iter().enumerate() {
            sigma[i] = sorted_sigma[j];
        }
        let min_sigma = 1.0 / (n as f64 + 2.0).min(100.0);
        sigma.iter_mut().for_each(|s| *s = s.clamp(min_sigma, 1.0));
        let (mut mu, mut sigma) = (mu, sigma);
        mu.push(0.5);
        sigma.push(1.0);
        Parzen { axis, weights, mu, sigma, probs: Vec::new() }
    }

    /// ln of the density at `u` (continuous), or of the probability of `u`'s bin or value.
    pub fn ln_pdf(&self, u: f64) -> f64 {
        let terms: Vec<f64> = match self.axis {
            Axis::Categories(_) => {
                let c = self.axis.bin(u);
                self.weights.iter().zip(&self.probs).map(|(w, p)| math::ln(w * p[c])).collect()
            }
            axis => (0..self.weights.len())
                .map(|k| {
                    let (mu, sigma) = (self.mu[k], self.sigma[k]);
                    let z = normal_cdf((1.0 - mu) / sigma) - normal_cdf(-mu / sigma);
                    let ln_mass = match axis {
                        Axis::Bins(n) => {
                            let i = axis.bin(u) as f64;
                            let (lo, hi) = (i / n as f64, (i + 1.0) / n as f64);
                            math::ln(normal_cdf((hi - mu) / sigma) - normal_cdf((lo - mu) / sigma))
                        }
                        _ => {
                            let t = (u - mu) / sigma;
                            -0.5 * t * t - math::ln(sigma) - 0.5 * math::ln(2.0 * std::f64::consts::PI)
                        }
                    };
                    math::ln(self.weights[k]) + ln_mass - math::ln(z)
                })
                .collect(),
        };
        ln_sum_exp(&terms)
    }

    /// A draw: a component by its weight, then its kernel (a truncated
    /// normal by rejection, discrete values at their bin's middle).
    pub fn sample(&self, rng: &mut Rng) -> f64 {
        let mut pick = rng.random::<f64>();
        let k = self
            .weights
            .iter()
            .position(|&w| {
                pick -= w;
                pick < 0.0
            })
            .unwrap_or(self.weights.len() - 1);
        if let Axis::Categories(_) = self.axis {
            let mut pick = rng.random::<f64>();
            let c = self.probs[k].iter().position(|&p| {
                pick -= p;
                pick < 0.0
            });
            return self.axis.centre(c.unwrap_or(self.probs[k].len() - 1));
        }
        let u = loop {
            let u = self.mu[k] + self.sigma[k] * math::standard_normal(rng);
            if (0.0..1.0).contains(&u) {
                break u;
            }
        };
        match self.axis {
            Axis::Bins(_) => self.axis.centre(self.axis.bin(u)),
            _ => u,
        }
    }
}

/// `n` proposals (points of the cube) for `space`, from the scored
/// configurations `ranked` — (configuration number, its point), best first —
/// drawn from `rng`.
pub fn propose(
    space: &Space,
    ranked: &[(usize, Vec<f64>)],
    n: usize,
    settings: &TpeSettings,
    rng: &mut Rng,
) -> Vec<Vec<f64>> {
    let below_n = below_count(ranked.len());
    let by_number = |group: &[(usize, Vec<f64>)]| {
        let mut g = group.to_vec();
        g.sort_by_key(|(number, _)| *number);
        g.into_iter().map(|(_, u)| u).collect::<Vec<_>>()
    };
    let below = by_number(&ranked[..below_n]);
    let mut above = by_number(&ranked[below_n..]);
    let mut proposals = Vec::with_capacity(n);
    for _ in 0..n {
        let point: Vec<f64> = space
            .params
            .iter()
            .enumerate()
            .map(|(d, (_, dist))| {
                let axis = Axis::of(dist);
                let column = |g: &[Vec<f64>]| g.iter().map(|u| u[d]).collect::<Vec<f64>>();
                let (l, g) = (Parzen::fit(axis, &column(&below)), Parzen::fit(axis, &column(&above)));
                let mut best = (f64::NEG_INFINITY, 0.5);
                for _ in 0..settings.candidates.max(1) {
                    let u = l.sample(rng);
                    let ei = l.ln_pdf(u) - g.ln_pdf(u);
                    if ei > best.0 {
                        best = (ei, u);
                    }
                }
                best.1
            })
            .collect();
        above.push(point.clone());
        proposals.push(point);
    }
    proposals
}

/// Where a parameter's value lies in the unit cube: the inverse of [`Distribution::at`]
/// (an integer or a choice at its bin's middle), or `None` for a value the distribution cannot give.
pub fn quantile(d: &Distribution, v: &serde_json::Value) -> Option<f64> {
    let u = match d {
        Distribution::Uniform { low, high } => (v.as_f64()? - low) / (high - low),
        Distribution::LogUniform { low, high } => {
            (math::ln(v.as_f64()?) - math::ln(*low)) / (math::ln(*high) - math::ln(*low))
        }
        Distribution::Int { low, high } => ((v.as_i64()? - low) as f64 + 0.5) / (high - low + 1) as f64,
        Distribution::Choice(values) => (values.iter().position(|x| x == v)? as f64 + 0.5) / values.len() as f64,
    };
    Some(u.clamp(0.0, 1.0 - f64::EPSILON))
}

#[cfg(test)]
#[path = "tpe_tests.rs"]
mod tests;
