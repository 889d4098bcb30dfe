//! The categorical value distribution of D4PG's critic (Bellemare, Dabney &
//! Munos 2017, "A Distributional Perspective on Reinforcement Learning", §4
//! and Algorithm 1; Barth-Maron et al. 2018, §3).
//!
//! A critic's `atoms` outputs x_k are the logits of a distribution
//! p_k = softmax(x)_k over the fixed support z_k = v_min + k Δz,
//! Δz = (v_max − v_min) / (atoms − 1); its value is Q = Σ_k p_k z_k. The
//! target of a transition is the target critic's distribution at s' moved to
//! r + γ_n z_k (γ_n = γ^n (1 − d) for an n-step transition) and projected
//! back onto the support (Φ: each atom's mass split between the two nearest
//! atoms, in proportion to closeness, outside [v_min, v_max] clipped to the
//! ends). The critic minimises the cross-entropy −Σ_k m_k log p_k to the
//! projected target m; the actor maximises Q.

use super::losses::PolicyObjective;
use crate::math;
use crate::spec::RunSpec;

/// The uniform share of a critic's starting distribution ([`Support::starting_logits`]).
pub const STARTING_UNIFORM: f32 = 0.1;

/// The fixed support z_0 … z_{atoms−1} of the value distribution.
#[derive(Debug, Clone, PartialEq)]
pub struct Support {
    /// z_0, the lowest value.
    pub v_min: f32,
    /// z_{atoms−1}, the highest value.
    pub v_max: f32,
    /// Atoms (the paper's 51 by default).
    pub atoms: usize,
}

impl Support {
    /// The support of `atoms` ≥ 2 evenly spaced values from `v_min` to `v_max` > `v_min`.
    pub fn new(v_min: f32, v_max: f32, atoms: usize) -> Self {
        assert!(atoms >= 2 && v_min < v_max, "a support of at least 2 atoms on an interval");
        Support { v_min, v_max, atoms }
    }

    /// The support of a D4PG run: `spec.d4pg.atoms` atoms on
    /// [`RunSpec::d4pg_support`], in float32.
    pub fn of(spec: &RunSpec) -> Self {
        let (v_min, v_max) = spec.d4pg_support();
        Support::new(v_min as f32, v_max as f32, spec.d4pg.atoms)
    }

    /// Δz, the spacing of the atoms.
    pub fn delta(&self) -> f32 {
        (self.v_max - self.v_min) / (self.atoms - 1) as f32
    }

    /// z_k.
    pub fn atom(&self, k: usize) -> f32 {
        self.v_min + k as f32 * self.delta()
    }

    /// Φ of each row i of `probs` (rows × atoms) moved to r_i + γ_i z_k, into
    /// `out` (rows × atoms): the mass of atom k goes to b = (clip(r_i + γ_i z_k)
    /// − v_min) / Δz, split as (u − b, b − l) between the atoms l = ⌊b⌋ and
    /// u = ⌈b⌉ (all of it to l where b is an atom). Mass is conserved.
    ///
    /// Returns the share of the rows' mass the clip moved — that of atoms
    /// whose r_i + γ_i z_k fell outside [v_min, v_max] — averaged over rows:
    /// the measure of a support too narrow for the returns.
    pub fn project(&self, rewards: &[f32], discounts: &[f32], probs: &[f32], out: &mut Vec<f32>) -> f64 {
        let (atoms, delta) = (self.atoms, self.delta());
        out.clear();
        out.resize(probs.len(), 0.0);
        let mut clipped = 0.0f64;
        for (i, (row, m)) in probs.chunks_exact(atoms).zip(out.chunks_exact_mut(atoms)).enumerate() {
            for (k, &p) in row.iter().enumerate() {
                let moved = rewards[i] + discounts[i] * self.atom(k);
                if !(self.v_min..=self.v_max).contains(&moved) {
                    clipped += f64::from(p);
                }
                let tz = moved.clamp(self.v_min, self.v_max);
                let b = ((tz - self.v_min) / delta).clamp(0.0, (atoms - 1) as f32);
                let (l, u) = (b.floor(), b.ceil());
                if l == u {
                    m[l as usize] += p;
                } else {
                    m[l as usize] += p * (u - b);
                    m[u as usize] += p * (b - l);
                }
            }
        }
        clipped / (probs.len() / atoms).max(1) as f64
    }

    /// Logits whose softmax starts a critic at Q = `value` on the support:
    /// ln((1 − ε) Φδ_value + ε/atoms), Φδ_value the point mass's projection
    /// (split between the two atoms around it) and ε = [`STARTING_UNIFORM`]
    /// its uniform share, so that every atom has mass to move; their
    /// distribution's mean is (1 − ε) · value + ε · (v_min + v_max)/2.
    pub fn starting_logits(&self, value: f32) -> Vec<f32> {
        let b = ((value.clamp(self.v_min, self.v_max) - self.v_min) / self.delta()).clamp(0.0, (self.atoms - 1) as f32);
        let (l, u) = (b.floor(), b.ceil());
        let mut p = vec![STARTING_UNIFORM / self.atoms as f32; self.atoms];
        let kept = 1.0 - STARTING_UNIFORM;
        if l == u {
            p[l as usize] += kept;
        } else {
            p[l as usize] += kept * (u - b);
            p[u as usize] += kept * (b - l);
        }
        p.into_iter().map(math::ln_f32).collect()
    }

    /// Q = Σ_k p_k z_k of each row of `probs` (rows × atoms), into `out`.
    pub fn mean(&self, probs: &[f32], out: &mut Vec<f32>) {
        out.clear();
        out.extend(
            probs
                .chunks_exact(self.atoms)
                .map(|row| row.iter().enumerate().map(|(k, p)| p * self.atom(k)).sum::<f32>()),
        );
    }
}

/// softmax(x) of each row of `logits` (rows × `atoms`), into `probs`: with
/// the row's maximum subtracted first, so no exponential overflows.
pub fn softmax(logits: &[f32], atoms: usize, probs: &mut Vec<f32>) {
    probs.clear();
    for row in logits.chunks_exact(atoms) {
        let max = row.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let start = probs.len();
        probs.extend(row.iter().map(|x| math::exp_f32(x - max)));
        let sum: f32 = probs[start..].iter().sum();
        probs[start..].iter_mut().for_each(|p| *p /= sum);
    }
}

/// The critic loss J = 1/N Σ_i w_i H_i, H_i = −Σ_k m_ik log p_ik, of logits
/// x (N × atoms) against projected targets m, with importance weights w:
/// the cross-entropy and its gradient ∂J/∂x_ik = w_i / N · (p_ik Σ_k m_ik − m_ik).
#[derive(Debug, Default)]
pub struct CrossEntropy {
    /// H_i per transition (what prioritized replay gets).
    pub per_row: Vec<f32>,
    /// J, in f64.
    pub loss: f64,
    /// ∂J/∂x, laid out as x.
    pub grad: Vec<f32>,
    probs: Vec<f32>,
}

impl CrossEntropy {
    /// H, J and ∂J/∂x of `logits` against `target` (both N × `atoms`), with weights `w` (N).
    pub fn compute(&mut self, logits: &[f32], target: &[f32], w: &[f32], atoms: usize) {
        let n = w.len();
        softmax(logits, atoms, &mut self.probs);
        self.per_row.clear();
        self.grad.clear();
        for (i, ((x, m), p)) in
            logits.chunks_exact(atoms).zip(target.chunks_exact(atoms)).zip(self.probs.chunks_exact(atoms)).enumerate()
        {
            // log p_k = x_k − log Σ_j exp x_j, the sum taken with the maximum out.
            let max = x.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            let log_sum = max + math::ln_f32(x.iter().map(|x| math::exp_f32(x - max)).sum::<f32>());
            self.per_row.push(-x.iter().zip(m).map(|(x, m)| m * (x - log_sum)).sum::<f32>());
            let mass: f32 = m.iter().sum();
            let scale = w[i] / n as f32;
            self.grad.extend(p.iter().zip(m).map(|(p, m)| scale * (p * mass - m)));
        }
        self.loss = self.per_row.iter().zip(w).map(|(h, w)| f64::from(*h) * f64::from(*w)).sum::<f64>() / n as f64;
    }
}

/// The actor's objective J = −1/N Σ_i Q_i, Q_i = Σ_k p_ik z_k, of a critic's
/// logits x (N × atoms) at (s, μ(s)); writes ∂J/∂x_ik = −p_ik (z_k − Q_i) / N
/// into `grad` and returns J (`probs` and `q` are scratch).
pub fn mean_value_objective(
    support: &Support,
    logits: &[f32],
    probs: &mut Vec<f32>,
    q: &mut Vec<f32>,
    grad: &mut Vec<f32>,
) -> f64 {
    let atoms = support.atoms;
    softmax(logits, atoms, probs);
    support.mean(probs, q);
    let n = q.len();
    grad.clear();
    for (row, &qi) in probs.chunks_exact(atoms).zip(q.iter()) {
        grad.extend(row.iter().enumerate().map(|(k, p)| -p * (support.atom(k) - qi) / n as f32));
    }
    -q.iter().map(|&v| f64::from(v)).sum::<f64>() / n as f64
}

/// The actor's objective through a distributional critic
/// ([`mean_value_objective`]), with its scratch.
#[derive(Debug)]
pub struct MeanValue {
    /// The critic's support.
    pub support: Support,
    /// Clip dQ/da to [−1, 1] per component (acme's `clipping`).
    pub dqda_clipping: bool,
    probs: Vec<f32>,
    q: Vec<f32>,
}

impl MeanValue {
    /// The objective for a critic on `support`, dQ/da clipped to [−1, 1] if `dqda_clipping`.
    pub fn new(support: Support, dqda_clipping: bool) -> Self {
        MeanValue { support, dqda_clipping, probs: Vec::new(), q: Vec::new() }
    }
}

impl PolicyObjective for MeanValue {
    fn objective(&mut self, logits: &[f32], _rows: usize, grad: &mut Vec<f32>) -> f64 {
        mean_value_objective(&self.support, logits, &mut self.probs, &mut self.q, grad)
    }

    fn dqda_bound(&self) -> Option<f32> {
        self.dqda_clipping.then_some(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agents::nn::reference::{matrix, standard_normal_values, to_vec};
    use tch::{Kind, Tensor};

    /// C51's projection as its paper writes it (eq. 7), in f64, atom by atom:
    /// (Φ p)_i = Σ_j [1 − |clip(r + γ z_j) − z_i| / Δz]₀¹ p_j.
    fn closed_form(s: &Support, r: f64, gamma: f64, p: &[f32]) -> Vec<f64> {
        let (lo, hi) = (f64::from(s.v_min), f64::from(s.v_max));
        let dz = (hi - lo) / (s.atoms - 1) as f64;
        let z = |k: usize| lo + k as f64 * dz;
        (0..s.atoms)
            .map(|i| {
                p.iter()
                    .enumerate()
                    .map(|(j, &pj)| {
                        let tz = (r + gamma * z(j)).clamp(lo, hi);
                        (1.0 - (tz - z(i)).abs() / dz).clamp(0.0, 1.0) * f64::from(pj)
                    })
                    .sum()
            })
            .collect()
    }

    fn assert_close(got: &[f32], expected: &[f64], tol: f64, what: &str) {
        assert_eq!(got.len(), expected.len(), "{what}: lengths");
        for (k, (a, b)) in got.iter().zip(expected).enumerate() {
            assert!((f64::from(*a) - b).abs() <= tol, "{what}[{k}]: {a} vs {b}");
        }
    }

    #[test]
    fn the_projection_is_c51s_closed_form() {
        let s = Support::new(-10.0, 10.0, 11);
        let mut p = vec![0.0f32; 11];
        softmax(&standard_normal_values(11, &mut crate::rng::seeded(4)), 11, &mut p);
        // (reward, discount): inside; shrunk; beyond both ends (clipped); a
        // terminal transition (γ_n = 0: all mass at r); onto atoms exactly.
        let cases = [(0.3, 0.99), (1.7, 0.5), (8.0, 0.99), (-9.5, 0.9), (-3.3, 0.0), (2.0, 1.0), (25.0, 0.9)];
        for (r, gamma) in cases {
            let mut m = Vec::new();
            s.project(&[r], &[gamma], &p, &mut m);
            let expected = closed_form(&s, f64::from(r), f64::from(gamma), &p);
            assert_close(&m, &expected, 1e-6, &format!("Φ at r = {r}, γ = {gamma}"));
            let mass: f32 = m.iter().sum();
            assert!((mass - 1.0).abs() < 1e-6, "mass {mass} at r = {r}, γ = {gamma}");
        }
    }

    #[test]
    fn hand_made_projections() {
        // Atoms 0, 1, 2, 3, 4; each case checks the projected rows and the share of mass the clip moved.
        let s = Support::new(0.0, 4.0, 5);
        let projected = |r: &[f32], gamma: &[f32], p: &[f32], expected: &[f64], clipped: f64, what: &str| {
            let mut m = Vec::new();
            let moved = s.project(r, gamma, p, &mut m);
            assert_close(&m, expected, 1e-6, what);
            assert!((moved - clipped).abs() < 1e-6, "{what}: clipped share {moved}, expected {clipped}");
        };
        let uniform = [0.2; 5];
        projected(
            &[2.25],
            &[0.0],
            &uniform,
            &[0.0, 0.0, 0.75, 0.25, 0.0],
            0.0,
            "terminal: all at r, ¼ of the way from 2 to 3",
        );
        projected(
            &[1.0],
            &[1.0],
            &[0.1, 0.2, 0.3, 0.4, 0.0],
            &[0.0, 0.1, 0.2, 0.3, 0.4],
            0.0,
            "up one atom, the top kept at the end",
        );
        projected(
            &[-7.0],
            &[0.5],
            &[0.5, 0.0, 0.0, 0.0, 0.5],
            &[1.0, 0.0, 0.0, 0.0, 0.0],
            1.0,
            "below the support: at v_min",
        );
        projected(
            &[3.0],
            &[0.5],
            &uniform,
            &[0.0, 0.0, 0.0, 0.3, 0.7],
            0.4,
            "halved and moved up: 3, 3.5, 4, 4.5 → 4, 5 → 4 (the last two clipped)",
        );
        projected(
            &[4.0, 0.5],
            &[0.0, 0.0],
            &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
            &[0.0, 0.0, 0.0, 0.0, 1.0, 0.5, 0.5, 0.0, 0.0, 0.0],
            0.0,
            "two rows, each its own reward and discount",
        );
        projected(
            &[-1.0, 0.0],
            &[0.0, 1.0],
            &[0.0, 0.0, 0.0, 0.0, 1.0, 0.25, 0.25, 0.25, 0.25, 0.0],
            &[1.0, 0.0, 0.0, 0.0, 0.0, 0.25, 0.25, 0.25, 0.25, 0.0],
            0.5,
            "a row all below the support beside one inside it",
        );
    }

    #[test]
    fn cross_entropy_and_its_gradient_are_autograds() {
        let (rows, atoms) = (4, 7);
        let mut rng = crate::rng::seeded(5);
        let logits: Vec<f32> = standard_normal_values(rows * atoms, &mut rng).iter().map(|x| 3.0 * x).collect();
        let mut target = Vec::new();
        softmax(&standard_normal_values(rows * atoms, &mut rng), atoms, &mut target);
        let w = [1.0f32, 0.5, 0.25, 2.0];
        let mut ce = CrossEntropy::default();
        ce.compute(&logits, &target, &w, atoms);

        let x = matrix(&logits, rows).set_requires_grad(true);
        let h = -(matrix(&target, rows) * x.log_softmax(1, Kind::Float)).sum_dim_intlist(1, false, Kind::Float);
        let loss = (&h * Tensor::from_slice(&w)).mean(Kind::Float);
        loss.backward();
        assert_close(&ce.per_row, &to_vec(&h).iter().map(|&v| f64::from(v)).collect::<Vec<_>>(), 1e-5, "H");
        assert!((ce.loss - loss.double_value(&[])).abs() < 1e-5, "J {} vs {}", ce.loss, loss.double_value(&[]));
        let expected: Vec<f64> = to_vec(&x.grad()).iter().map(|&v| f64::from(v)).collect();
        assert_close(&ce.grad, &expected, 1e-7, "∂J/∂x");
        assert!(expected.iter().any(|&g| g != 0.0));
    }

    #[test]
    fn the_mean_value_objective_and_its_gradient_are_autograds() {
        let s = Support::new(-150.0, 20.0, 51);
        let rows = 3;
        let logits = standard_normal_values(rows * s.atoms, &mut crate::rng::seeded(6));
        let (mut probs, mut q, mut grad) = (Vec::new(), Vec::new(), Vec::new());
        let j = mean_value_objective(&s, &logits, &mut probs, &mut q, &mut grad);

        let x = matrix(&logits, rows).set_requires_grad(true);
        let z = Tensor::from_slice(&(0..s.atoms).map(|k| s.atom(k)).collect::<Vec<f32>>());
        let values = (x.softmax(1, Kind::Float) * &z).sum_dim_intlist(1, false, Kind::Float);
        let loss = -values.mean(Kind::Float);
        loss.backward();
        assert_close(&q, &to_vec(&values).iter().map(|&v| f64::from(v)).collect::<Vec<_>>(), 1e-4, "Q");
        assert!((j - loss.double_value(&[])).abs() < 1e-4, "J {j} vs {}", loss.double_value(&[]));
        let expected: Vec<f64> = to_vec(&x.grad()).iter().map(|&v| f64::from(v)).collect();
        assert_close(&grad, &expected, 1e-6, "∂J/∂x");
    }

    #[test]
    fn softmax_survives_large_logits() {
        let mut p = Vec::new();
        softmax(&[1000.0, 1000.0, -1000.0], 3, &mut p);
        assert_eq!(p, [0.5, 0.5, 0.0]);
    }
}
