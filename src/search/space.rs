//! A search space: each parameter's distribution, and the configurations a
//! sampler draws from it.
//!
//! A configuration is a point u of the unit cube, one coordinate per
//! parameter, mapped through each parameter's inverse CDF ([`Distribution::at`]);
//! the samplers differ only in where the points lie: independent uniform
//! draws, or a scrambled Sobol sequence, whose first 2^m points put one
//! point in each of 2^m equal intervals of every coordinate (so, say, 16
//! configurations split a choice of four values 4, 4, 4, 4).

use super::sobol::{self, Sobol};
use crate::math;
use crate::rng::Rng;
use rand::Rng as _;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// How one parameter is drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Distribution {
    /// Uniform on [low, high).
    Uniform { low: f64, high: f64 },
    /// ln x uniform on [ln low, ln high) (0 < low < high): learning rates, τ.
    LogUniform { low: f64, high: f64 },
    /// An integer of low … high, inclusive, each equally likely.
    Int { low: i64, high: i64 },
    /// One of the values, each equally likely.
    Choice(Vec<Value>),
}

impl Distribution {
    /// The value at quantile `u` ∈ [0, 1).
    pub fn at(&self, u: f64) -> Value {
        match self {
            Distribution::Uniform { low, high } => Value::from(low + u * (high - low)),
            Distribution::LogUniform { low, high } => {
                let (a, b) = (math::ln(*low), math::ln(*high));
                // The ends exactly, whatever exp(ln x) rounds to.
                Value::from(if u == 0.0 { *low } else { math::exp(a + u * (b - a)).clamp(*low, *high) })
            }
            Distribution::Int { low, high } => {
                let span = (high - low + 1) as f64;
                Value::from((low + (u * span) as i64).min(*high))
            }
            Distribution::Choice(values) => {
                let i = ((u * values.len() as f64) as usize).min(values.len() - 1);
                values[i].clone()
            }
        }
    }

    /// The values at the ends of its range (every value of a choice).
    pub fn ends(&self) -> Vec<Value> {
        match self {
            Distribution::Uniform { low, high } | Distribution::LogUniform { low, high } => {
                vec![Value::from(*low), Value::from(*high)]
            }
            Distribution::Int { low, high } => vec![Value::from(*low), Value::from(*high)],
            Distribution::Choice(values) => values.clone(),
        }
    }

    /// Whether the parameter is drawn on a log scale (plots use log axes).
    pub fn is_log(&self) -> bool {
        matches!(self, Distribution::LogUniform { .. })
    }
}

/// Where a search's configurations lie in the unit cube.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sampler {
    /// Independent uniform draws.
    Random,
    /// A scrambled Sobol sequence.
    Sobol,
    /// Sobol points, then rounds proposed by the Tree-structured Parzen Estimator ([`super::tpe`]).
    Tpe,
}

impl Sampler {
    /// The names a sweep file uses.
    pub const NAMES: [&'static str; 3] = ["random", "sobol", "tpe"];
}

/// Parameters (dotted RunSpec paths) and their distributions, in file order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Space {
    pub params: Vec<(String, Distribution)>,
}

impl Space {
    /// The first `n` configurations `sampler` draws with `rng`: for each, every
    /// parameter's value, in the space's order. The same `rng` state gives the
    /// same configurations, and the first k of n are the k a shorter search draws.
    pub fn sample(&self, sampler: Sampler, n: usize, rng: &mut Rng) -> Vec<Vec<(String, Value)>> {
        let dims = self.params.len();
        let mut sobol =
            (matches!(sampler, Sampler::Sobol | Sampler::Tpe) && dims > 0).then(|| Sobol::scrambled(dims, rng));
        (0..n)
            .map(|_| {
                let u: Vec<f64> = match &mut sobol {
                    Some(s) => s.next_point(),
                    None => (0..dims).map(|_| rng.random::<f64>()).collect(),
                };
                self.params.iter().zip(u).map(|((name, d), u)| (name.clone(), d.at(u))).collect()
            })
            .collect()
    }

    /// Parameters a Sobol sampler can take.
    pub const MAX_SOBOL_PARAMS: usize = sobol::MAX_DIMS;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng;

    fn space() -> Space {
        Space {
            params: vec![
                ("actor_lr".into(), Distribution::LogUniform { low: 1e-4, high: 1e-2 }),
                ("soft_target_tau".into(), Distribution::Uniform { low: 0.001, high: 0.1 }),
                ("batch_size".into(), Distribution::Int { low: 32, high: 35 }),
                (
                    "hidden".into(),
                    Distribution::Choice(vec![serde_json::json!([64, 64]), serde_json::json!([256, 256])]),
                ),
            ],
        }
    }

    #[test]
    fn each_distribution_maps_quantiles_to_its_definition() {
        let log = Distribution::LogUniform { low: 1e-4, high: 1e-2 };
        assert_eq!(log.at(0.0), Value::from(1e-4));
        assert!((log.at(0.5).as_f64().unwrap() / 1e-3 - 1.0).abs() < 1e-12, "the geometric mean at the median");
        assert!((log.at(0.25).as_f64().unwrap().log10() + 3.5).abs() < 1e-12);
        assert!(log.at(1.0 - 1e-16).as_f64().unwrap() <= 1e-2);
        let uniform = Distribution::Uniform { low: -1.0, high: 3.0 };
        assert_eq!(uniform.at(0.25), Value::from(0.0));
        let int = Distribution::Int { low: 2, high: 5 };
        let ints: Vec<Value> = [0.0, 0.24, 0.25, 0.5, 0.99, 1.0 - 1e-16].iter().map(|&u| int.at(u)).collect();
        assert_eq!(ints, [2, 2, 3, 4, 5, 5].map(Value::from));
        let choice = Distribution::Choice(vec![Value::from("a"), Value::from("b"), Value::from("c")]);
        assert_eq!([0.0, 0.34, 0.67, 0.9999].map(|u| choice.at(u)), ["a", "b", "c", "c"].map(Value::from));
        assert!(log.is_log() && !uniform.is_log());
    }

    #[test]
    fn sobol_configurations_split_every_parameter_evenly() {
        // 16 configurations: each quarter of every range holds 4, and of a
        // choice of two each value comes 8 times; random draws do not promise it.
        let s = space();
        let configs = s.sample(Sampler::Sobol, 16, &mut rng::seeded(3));
        let count = |p: usize, f: &dyn Fn(&Value) -> usize, cells: usize| {
            let mut n = vec![0; cells];
            configs.iter().for_each(|c| n[f(&c[p].1)] += 1);
            n
        };
        let quarter_log = |v: &Value| ((v.as_f64().unwrap().log10() + 4.0) / 2.0 * 4.0) as usize;
        let quarter = |v: &Value| ((v.as_f64().unwrap() - 0.001) / 0.099 * 4.0) as usize;
        let int = |v: &Value| (v.as_i64().unwrap() - 32) as usize;
        let pick = |v: &Value| usize::from(v[0] == 256);
        assert_eq!(count(0, &quarter_log, 4), [4; 4]);
        assert_eq!(count(1, &quarter, 4), [4; 4]);
        assert_eq!(count(2, &int, 4), [4; 4]);
        assert_eq!(count(3, &pick, 2), [8; 2]);
        assert!(configs.iter().all(|c| c.iter().map(|(n, _)| n.as_str()).eq([
            "actor_lr",
            "soft_target_tau",
            "batch_size",
            "hidden"
        ])));
    }

    #[test]
    fn samples_are_seeded_and_a_longer_search_extends_a_shorter_one() {
        let s = space();
        for sampler in [Sampler::Random, Sampler::Sobol] {
            let (eight, twenty) =
                (s.sample(sampler, 8, &mut rng::seeded(1)), s.sample(sampler, 20, &mut rng::seeded(1)));
            assert_eq!(eight[..], twenty[..8], "{sampler:?}");
            assert_ne!(s.sample(sampler, 8, &mut rng::seeded(2)), eight, "{sampler:?}");
        }
        // Random draws cover the ranges uniformly (4096 draws, each quarter within 5 σ of 1024).
        let configs = s.sample(Sampler::Random, 4096, &mut rng::seeded(4));
        let mut n = [0usize; 4];
        configs.iter().for_each(|c| n[(c[2].1.as_i64().unwrap() - 32) as usize] += 1);
        assert!(n.iter().all(|&k| (k as f64 - 1024.0).abs() < 5.0 * (4096.0f64 * 0.25 * 0.75).sqrt()), "{n:?}");
    }
}
