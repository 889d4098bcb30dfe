//! Matrix-multiply work of one gradient update, counted from the network
//! shapes, for comparing measured updates/s with the machine's matmul
//! throughput (BENCHMARKS.md).
//!
//! Counting rule, per sample of the batch: a dense layer with `i` inputs and
//! `o` outputs costs `i·o` multiply-accumulates (MACs) forward, `i·o` for its
//! weight gradient and `i·o` for the gradient of its input. The input gradient
//! of a network's first layer is only paid when that input itself needs a
//! gradient (the actor's action fed into the critic for the policy loss).
//! Element-wise work (activations, losses, Adam, Polyak averaging) is not
//! counted: it is O(parameters) per update, not O(batch · parameters).

use crate::spec::{Algorithm, RunSpec};

/// Layer shapes (inputs, outputs) of an MLP.
fn layers(inputs: usize, hidden: &[usize], outputs: usize) -> Vec<(usize, usize)> {
    let widths: Vec<usize> = std::iter::once(inputs).chain(hidden.iter().copied()).chain([outputs]).collect();
    widths.windows(2).map(|w| (w[0], w[1])).collect()
}

/// MACs of one network pass, per sample.
#[derive(Debug, Clone, Copy)]
struct Net {
    /// Forward pass.
    forward: u64,
    /// Input gradients of every layer but the first.
    inner_input_grads: u64,
    /// Input gradient of the first layer.
    first_input_grad: u64,
}

impl Net {
    fn new(inputs: usize, hidden: &[usize], outputs: usize) -> Self {
        let shapes = layers(inputs, hidden, outputs);
        let macs = |(i, o): &(usize, usize)| (i * o) as u64;
        let forward = shapes.iter().map(macs).sum();
        let first_input_grad = macs(&shapes[0]);
        Net { forward, inner_input_grads: forward - first_input_grad, first_input_grad }
    }

    /// Forward, then backward to the weights (and the first layer's input when `input_grad`).
    fn trained(&self, input_grad: bool) -> u64 {
        self.forward + self.forward + self.inner_input_grads + if input_grad { self.first_input_grad } else { 0 }
    }

    /// Forward, then backward to the input only (weights detached).
    fn frozen(&self) -> u64 {
        self.forward + self.inner_input_grads + self.first_input_grad
    }
}

/// Matrix-multiply MACs of one update of `spec`'s algorithm, per sample of
/// the batch, as rlsweep's agents compute it (hidden widths `spec.hidden`,
/// critics take the concatenated observation and action). TD3's delayed
/// actor step is averaged over `policy_delay` updates. Multiply by 2 · batch
/// size for FLOPs per update.
///
/// `spec.critics()` is the size of the critic ensemble; D4PG's one critic
/// has `d4pg.atoms` outputs (the softmax and projection are element-wise,
/// not counted). The policy loss
/// backpropagates through the critic into the action with the critic's weights
/// detached (`Critic::first_q_and_action_grad`, `Critic::min_q_and_action_grad`),
/// so no critic weight gradient is computed (or counted) there.
pub fn update_macs(spec: &RunSpec, obs_dim: usize, act_dim: usize) -> f64 {
    let hidden = &spec.hidden;
    let outputs = if spec.algorithm == Algorithm::D4pg { spec.d4pg.atoms } else { 1 };
    let critic = Net::new(obs_dim + act_dim, hidden, outputs);
    let n = spec.critics() as u64;
    match spec.algorithm {
        Algorithm::Ddpg | Algorithm::D4pg => {
            let actor = Net::new(obs_dim, hidden, act_dim);
            let target = actor.forward + n * critic.forward;
            let critic_step = n * critic.trained(false);
            // The policy loss uses Q1 only.
            let actor_step = actor.trained(false) + critic.frozen();
            (target + critic_step + actor_step) as f64
        }
        Algorithm::Td3 => {
            let actor = Net::new(obs_dim, hidden, act_dim);
            let target = actor.forward + n * critic.forward;
            let critic_step = n * critic.trained(false);
            // The policy loss uses Q1 only.
            let actor_step = actor.trained(false) + critic.frozen();
            (target + critic_step) as f64 + actor_step as f64 / spec.policy_delay.max(1) as f64
        }
        Algorithm::Sac | Algorithm::SacAutotune => {
            // The actor outputs a mean and a log σ per action dimension.
            let actor = Net::new(obs_dim, hidden, 2 * act_dim);
            let target = actor.forward + n * critic.forward;
            let critic_step = n * critic.trained(false);
            let actor_step = actor.trained(false) + n * critic.frozen();
            (target + critic_step + actor_step) as f64
        }
    }
}

/// Matrix-multiply MACs, per sample, of a pixel run's encoder in one update
/// ([`super::PixelAgent`]): f_φ on s and on s′ and f_φ′ on s′ forward, then
/// the backward pass on s to every weight and to the input of every layer but
/// the first convolution (each convolution counted as the product over its
/// patches it is). 0 for a state run.
pub fn encoder_macs(spec: &RunSpec) -> f64 {
    let Some(convs) = spec.pixel_settings().and_then(|_| spec.pixels.encoder().conv_shapes().ok()) else {
        return 0.0;
    };
    let conv: Vec<u64> =
        convs.iter().map(|c| (c.out_height() * c.out_width() * c.filters * c.patch_len()) as u64).collect();
    let head = convs.last().map_or(0, |c| c.output_len() * spec.pixels.features) as u64;
    let forward = conv.iter().sum::<u64>() + head;
    let backward = 2 * forward - conv.first().copied().unwrap_or(0);
    (3 * forward + backward) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_encoders_count_matches_a_hand_count() {
        // 64 × 64 × 9 → 31² × 32 (patches of 81) → 15² × 32 (288) → 13² × 32 (288) → 50.
        let conv = [31 * 31 * 32 * 81, 15 * 15 * 32 * 288, 13 * 13 * 32 * 288];
        let head = 13 * 13 * 32 * 50;
        let forward: u64 = conv.iter().sum::<u64>() + head;
        let spec = RunSpec { observation: crate::spec::Observation::Pixels, ..RunSpec::default() };
        assert_eq!(encoder_macs(&spec), (3 * forward + 2 * forward - conv[0]) as f64);
        assert_eq!(encoder_macs(&RunSpec::default()), 0.0, "a state run has no encoder");
    }

    #[test]
    fn sac_count_matches_a_hand_count() {
        // Pendulum (obs 3, action 1), hidden 256×256. Actor 3→256→256→2 and critic
        // 4→256→256→1 are both 66,816 MACs forward.
        // target: actor + 2 critics forward                      = 3 · 66,816 = 200,448
        // critics: 2 · (forward + weights + inner inputs 65,792) = 2 · 199,424 = 398,848
        // policy: actor fwd 66,816 + 2 critics fwd/weights/all inputs 2 · 200,448
        //         + actor weights 66,816 + actor inner inputs 66,048       = 600,576
        // Total 1,199,872 as usually written; the critics' weight gradients in the
        // policy loss (2 · 66,816) are not computed here: 1,066,240.
        assert_eq!(update_macs(&spec(Algorithm::Sac, 1), 3, 1), 1_066_240.0);
        assert_eq!(update_macs(&spec(Algorithm::SacAutotune, 1), 3, 1), 1_066_240.0);
    }

    #[test]
    fn ddpg_and_td3_counts_match_a_hand_count() {
        // Actor 3→256→256→1: 66,560 forward, 65,792 inner inputs; critic 66,816 / 65,792.
        // DDPG: target 133,376 + critic 199,424 + policy (actor 66,560 + 66,560 + 65,792,
        // critic forward and input gradients 2 · 66,816, no critic weight gradients).
        assert_eq!(update_macs(&spec(Algorithm::Ddpg, 1), 3, 1), 665_344.0);
        // TD3: target 66,560 + 2 · 66,816; critics 2 · 199,424; policy 332,544 every 2nd update.
        assert_eq!(update_macs(&spec(Algorithm::Td3, 2), 3, 1), 200_192.0 + 398_848.0 + 332_544.0 / 2.0);
    }

    #[test]
    fn d4pg_count_matches_a_hand_count() {
        // Critic 4→256→256→51: 1,024 + 65,536 + 13,056 = 79,616 forward, 78,592 inner inputs,
        // 1,024 first-layer input; actor 3→256→256→1 as DDPG's (66,560 / 65,792).
        // target: actor 66,560 + critic 79,616; critic step 79,616 · 2 + 78,592;
        // policy: actor 66,560 · 2 + 65,792 + critic 79,616 + 78,592 + 1,024.
        let expected = 146_176 + 237_824 + 198_912 + 159_232;
        let spec =
            RunSpec { d4pg: crate::spec::D4pgSpec { atoms: 51, ..Default::default() }, ..spec(Algorithm::D4pg, 1) };
        assert_eq!(update_macs(&spec, 3, 1), expected as f64);
    }

    fn spec(algorithm: Algorithm, policy_delay: usize) -> RunSpec {
        RunSpec { algorithm, policy_delay, hidden: vec![256, 256], ..RunSpec::default() }
    }
}
