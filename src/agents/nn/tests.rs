//! The written-out passes and gradients against libtorch's autograd
//! ([`super::reference`]), for single networks and ensembles of any size.

use super::losses::{self, ActionScale, CriticError, PolicyWork};
use super::reference::{matrix, row, standard_normal_values, to_vec, TorchCritic, TorchMlp};
use super::*;
use tch::{Kind, Tensor};

/// Element-wise |x − y| ≤ tol · max(|y|, 1).
fn assert_close(x: &[f32], y: &[f32], tol: f32, what: &str) {
    assert_eq!(x.len(), y.len(), "{what}: lengths");
    for (k, (a, b)) in x.iter().zip(y).enumerate() {
        assert!((a - b).abs() <= tol * b.abs().max(1.0), "{what}[{k}]: {a} vs {b}");
    }
}

fn assert_grads_close(got: &[f32], expected: &[f32], what: &str) {
    assert_close(got, expected, 1e-6, what);
    assert!(expected.iter().any(|&g| g != 0.0), "{what}: a gradient to compare");
}

fn mlp(inputs: usize, hidden: &[usize], outputs: usize, members: usize, seed: u64) -> Mlp {
    let shape = MlpShape { inputs, hidden, outputs, members, activation: Activation::Relu, final_bound: 0.5 };
    Mlp::new(&shape, &mut crate::rng::seeded(seed))
}

fn forward(net: &Mlp, x: &[f32], rows: usize) -> Vec<f32> {
    let mut pass = Pass::default();
    pass.set_input(x, rows);
    net.forward(&mut pass, net.members());
    pass.output().to_vec()
}

#[test]
fn forward_passes_are_libtorchs() {
    let net = mlp(3, &[16, 8], 2, 1, 2);
    let x = standard_normal_values(6 * 3, &mut crate::rng::seeded(1));
    // The same products, biases and ReLUs as libtorch's `linear`s, summed in another order.
    let expected = to_vec(&TorchMlp::of(&net, false).forward(&matrix(&x, 6), 0));
    assert_close(&forward(&net, &x, 6), &expected, 1e-6, "forward");
    // A pass reused for a smaller batch is the pass on that batch.
    let mut pass = Pass::default();
    pass.set_input(&x, 6);
    net.forward(&mut pass, 1);
    pass.set_input(&x[..9], 3);
    net.forward(&mut pass, 1);
    assert_eq!(pass.output(), &forward(&net, &x, 6)[..6]);
}

#[test]
fn an_ensemble_is_its_members_drawn_one_after_the_other() {
    for members in [2, 3] {
        let mut rng = crate::rng::seeded(3);
        let ensemble = Critic::new(3, 1, &[16, 8], members, 0.1, &mut rng);
        let mut rng = crate::rng::seeded(3);
        let singles: Vec<Critic> = (0..members).map(|_| Critic::new(3, 1, &[16, 8], 1, 0.1, &mut rng)).collect();
        let (s, a) = (standard_normal_values(5 * 3, &mut rng), standard_normal_values(5, &mut rng));
        let mut pass = Pass::default();
        ensemble.q(&s, &a, 5, &mut pass);
        let mut single = Pass::default();
        for (c, critic) in singles.iter().enumerate() {
            critic.q(&s, &a, 5, &mut single);
            assert_close(&pass.output()[c * 5..(c + 1) * 5], single.output(), 1e-5, &format!("Q{}", c + 1));
        }
        let (ts, ta) = (matrix(&s, 5), matrix(&a, 5));
        let torch = TorchCritic::of(&ensemble, false);
        assert_close(pass.output(), &to_vec(&torch.q_all(&ts, &ta)), 1e-6, "every Q in libtorch ops");
        let mut min = Vec::new();
        ensemble.min_q(&s, &a, 5, &mut pass, &mut min);
        assert_close(&min, &to_vec(&torch.min_q(&ts, &ta)), 1e-6, "min Q");
    }
}

#[test]
fn written_out_action_gradients_are_autograds() {
    for members in [1, 2, 3] {
        let mut rng = crate::rng::seeded(7);
        let critic = Critic::new(3, 2, &[16, 8], members, 0.5, &mut rng);
        let (s, a) = (standard_normal_values(6 * 3, &mut rng), standard_normal_values(6 * 2, &mut rng));
        let (ts, torch) = (matrix(&s, 6), TorchCritic::of(&critic, false));
        let ta = || matrix(&a, 6).set_requires_grad(true);
        let (mut pass, mut work, mut min, mut grad) = (Pass::default(), MinWork::default(), Vec::new(), Vec::new());

        let a1 = ta();
        torch.min_q(&ts, &a1).sum(Kind::Float).backward();
        critic.min_q_and_action_grad(&s, &a, 6, &mut pass, &mut work, &mut min, &mut grad);
        assert_close(&min, &to_vec(&torch.min_q(&ts, &a1)), 1e-6, "min Q");
        assert_close(&grad, &to_vec(&a1.grad()), 1e-6, &format!("∂ min Q / ∂a, {members} critics"));

        let g = standard_normal_values(6, &mut rng);
        let a2 = ta();
        (torch.q(&ts, &a2, 0) * matrix(&g, 6)).sum(Kind::Float).backward();
        critic.first_q_and_action_grad(&s, &a, 6, &g, &mut pass, &mut grad);
        assert_close(&grad, &to_vec(&a2.grad()), 1e-6, "∂Q1/∂a");
        assert_close(pass.output(), &to_vec(&torch.q(&ts, &a2, 0)), 1e-6, "Q1 alone");
    }
}

#[test]
fn a_tie_between_the_critics_splits_the_gradient() {
    // Members with the same weights: every row ties, the gradient is split
    // among them, so ∂min/∂a is the one critic's gradient.
    for members in [2, 3] {
        let mut rng = crate::rng::seeded(8);
        let mut critic = Critic::new(3, 1, &[8], members, 0.5, &mut rng);
        let net = critic.net().clone();
        for layer in net.layers() {
            let (w, b) = (layer.weight_out_in(net.params(), 0), layer.bias(net.params(), 0).to_vec());
            (1..members).for_each(|c| layer.set(critic.net_mut().params_mut(), c, &w, &b));
        }
        let (s, a) = (standard_normal_values(4 * 3, &mut rng), standard_normal_values(4, &mut rng));
        let (mut pass, mut work, mut min, mut grad) = (Pass::default(), MinWork::default(), Vec::new(), Vec::new());
        critic.min_q_and_action_grad(&s, &a, 4, &mut pass, &mut work, &mut min, &mut grad);
        let mut first = Vec::new();
        critic.first_q_and_action_grad(&s, &a, 4, &[1.0; 4], &mut pass, &mut first);
        assert_close(&grad, &first, 1e-6, "tie");
    }
}

#[test]
fn written_out_critic_gradients_are_autograds() {
    let mut rng = crate::rng::seeded(4);
    let (s, a) = (standard_normal_values(7 * 3, &mut rng), standard_normal_values(7, &mut rng));
    let y = standard_normal_values(7, &mut rng);
    let weights = [0.5f32, 1.0, 0.25, 2.0, 1.0, 0.75, 1.5];
    let (ta, ty, w) = (matrix(&a, 7), matrix(&y, 7), matrix(&weights, 7));
    // DDPG (one critic), TD3 (Σ of the members' MSE), SAC (½ Σ), a REDQ-sized ensemble.
    for (members, coefficient) in [(1, 1.0f32), (2, 1.0), (2, 0.5), (3, 1.0)] {
        let ts = matrix(&s, 7).set_requires_grad(true);
        let critic = Critic::new(3, 1, &[16, 8], members, 0.1, &mut rng);
        let torch = TorchCritic::of(&critic, true);
        let loss: Tensor = (0..members)
            .map(|c| (&w * (torch.q(&ts, &ta, c) - &ty).square()).mean(None))
            .fold(Tensor::zeros([], (Kind::Float, tch::Device::Cpu)), |sum, l| sum + l)
            * f64::from(coefficient);
        loss.backward();
        let mut pass = Pass::default();
        critic.q(&s, &a, 7, &mut pass);
        let mut error = CriticError::default();
        error.compute(pass.output(), &y, &weights, coefficient);
        let what = format!("{members} critics, coefficient {coefficient}");
        assert!((error.loss - loss.double_value(&[])).abs() < 1e-5 * error.loss.abs().max(1.0), "{what}: J");
        let q: Vec<f32> = pass.output().to_vec();
        let td: Vec<f32> = q.iter().enumerate().map(|(k, q)| q - y[k % 7]).collect();
        assert_eq!(error.td, td, "{what}: δ = Q − y");
        let mut grads = vec![0.0; critic.net().params().len()];
        critic.backward(&mut pass, &error.grad, &mut grads, None);
        assert_grads_close(&grads, &torch.0.grads(), &what);
        // With ∂J/∂s (what a pixel encoder below the critics is trained by): the same ∂J/∂θ.
        let mut grad_s = Vec::new();
        critic.q(&s, &a, 7, &mut pass);
        critic.backward(&mut pass, &error.grad, &mut grads, Some(&mut grad_s));
        assert_grads_close(&grads, &torch.0.grads(), &what);
        assert_grads_close(&grad_s, &to_vec(&ts.grad()), &format!("{what}: ∂J/∂s"));
        let mut mean_abs = Vec::new();
        error.mean_abs_over_members(7, &mut mean_abs);
        let expected: Vec<f32> =
            (0..7).map(|i| (0..members).map(|c| td[c * 7 + i].abs()).sum::<f32>() / members as f32).collect();
        assert_close(&mean_abs, &expected, 1e-6, "|δ| over the members");
    }
}

#[test]
fn written_out_mlp_gradients_are_autograds_at_any_depth() {
    for hidden in [&[16][..], &[16, 8], &[16, 8, 8]] {
        let net = mlp(3, hidden, 2, 1, 5);
        let mut rng = crate::rng::seeded(6);
        let (x, g) = (standard_normal_values(6 * 3, &mut rng), standard_normal_values(6 * 2, &mut rng));
        let torch = TorchMlp::of(&net, true);
        let tx = matrix(&x, 6).set_requires_grad(true);
        (torch.forward(&tx, 0) * matrix(&g, 6)).sum(Kind::Float).backward();
        let mut pass = Pass::default();
        pass.set_input(&x, 6);
        net.forward(&mut pass, 1);
        assert_close(net.backward_input(&mut pass, &g), &to_vec(&tx.grad()), 1e-6, "∂L/∂x");
        let mut grads = vec![0.0; net.params().len()];
        net.backward(&mut pass, 6, &g, &mut grads);
        let expected = torch.grads();
        assert_grads_close(&grads, &expected, &format!("MLP {hidden:?}"));
        assert_eq!(net.layers().len(), hidden.len() + 1, "a layer per hidden width, and the output layer");

        // The first 4 rows of a 6-row pass: the gradient of the loss on those rows.
        let torch = TorchMlp::of(&net, true);
        (torch.forward(&matrix(&x[..12], 4), 0) * matrix(&g[..8], 4)).sum(Kind::Float).backward();
        net.forward(&mut pass, 1);
        net.backward(&mut pass, 4, &g[..8], &mut grads);
        assert_grads_close(&grads, &torch.grads(), "a prefix of the rows");
    }
}

#[test]
fn written_out_deterministic_policy_gradients_are_autograds() {
    let mut rng = crate::rng::seeded(6);
    let s = standard_normal_values(7 * 3, &mut rng);
    let ts = matrix(&s, 7);
    let action = ActionScale { action_scale: vec![2.0], action_bias: vec![0.5], linear: false };
    let actor = mlp(3, &[16, 8], 1, 1, 9);
    // DDPG's one critic, TD3's Q1 of two; without and with the saturation guard.
    for (members, guard) in [(1, 0.0), (2, 0.0), (1, 0.3), (2, 1e-3)] {
        let critic = Critic::new(3, 1, &[16, 8], members, 0.5, &mut rng);
        let torch_actor = TorchMlp::of(&actor, true);
        let x = torch_actor.forward(&ts, 0);
        let mu = x.tanh() * row(&action.action_scale) + row(&action.action_bias);
        let penalty = x.square().sum_dim_intlist(1, false, Kind::Float).mean(None) * f64::from(guard);
        let loss = -TorchCritic::of(&critic, false).q(&ts, &mu, 0).mean(None) + penalty;
        loss.backward();
        let mut grads = vec![0.0; actor.params().len()];
        let mut work = PolicyWork::default();
        let got = losses::deterministic_policy_step(&actor, &critic, &s, 7, &action, guard, &mut work, &mut grads);
        let what = format!("−mean Q1(s, μ(s)) + {guard}·mean ‖x‖², {members} critics");
        assert!((got - loss.double_value(&[])).abs() < 1e-6, "J: {what}");
        assert_grads_close(&grads, &torch_actor.grads(), &what);
        let mut squashed = Vec::new();
        action.squash(&forward(&actor, &s, 7), &mut squashed);
        assert_close(&squashed, &to_vec(&mu), 1e-6, "μ(s)");
    }
}

/// Inverted gradients (Hausknecht & Stone 2016, eq. 4) on a linear actor:
/// ∂J/∂a from autograd through the critic, inverted by hand in f64 (scaled
/// by (a_max − a)/(a_max − a_min) where descent raises a, by
/// (a − a_min)/(a_max − a_min) where it lowers it), then through the actor by
/// autograd again: the written-out step gives the same gradient.
#[test]
fn written_out_inverted_gradients_are_the_papers() {
    let mut rng = crate::rng::seeded(8);
    let s = standard_normal_values(9 * 3, &mut rng);
    let ts = matrix(&s, 9);
    let action = ActionScale { action_scale: vec![2.0], action_bias: vec![0.5], linear: true };
    // A large last layer, so some actions leave [−1.5, 2.5] and their gradients reverse.
    let shape = MlpShape {
        inputs: 3,
        hidden: &[16, 8],
        outputs: 1,
        members: 1,
        activation: Activation::Relu,
        final_bound: 6.0,
    };
    let actor = Mlp::new(&shape, &mut crate::rng::seeded(9));
    let critic = Critic::new(3, 1, &[16, 8], 1, 0.5, &mut rng);
    let torch_actor = TorchMlp::of(&actor, true);
    let x = torch_actor.forward(&ts, 0);
    let a = (&x * 2.0 + 0.5).detach().set_requires_grad(true);
    let loss = -TorchCritic::of(&critic, false).q(&ts, &a, 0).mean(None);
    loss.backward();
    let (a_values, grad_a) = (to_vec(&a), to_vec(&a.grad()));
    let inverted: Vec<f32> = a_values
        .iter()
        .zip(&grad_a)
        .map(|(&a, &g)| {
            let (a, g) = (f64::from(a), f64::from(g));
            let room = if g < 0.0 { 2.5 - a } else { a + 1.5 };
            (g * room / 4.0) as f32
        })
        .collect();
    assert!(a_values.iter().any(|&a| !(-1.5..=2.5).contains(&a)), "some actions past the bounds: {a_values:?}");
    // Σ (2x) · g̃ has the gradient g̃ with respect to a = 2x + 0.5.
    ((&x * 2.0) * matrix(&inverted, 9)).sum(Kind::Float).backward();
    let mut grads = vec![0.0; actor.params().len()];
    losses::deterministic_policy_step(&actor, &critic, &s, 9, &action, 0.0, &mut PolicyWork::default(), &mut grads);
    let expected = torch_actor.grads();
    assert_grads_close(&grads, &expected, "inverted gradients through a linear actor");
    let mut acted = Vec::new();
    action.squash(&forward(&actor, &s, 9), &mut acted);
    assert!(acted.iter().all(|a| (-1.5..=2.5).contains(a)), "acting clips to the bounds: {acted:?}");
}

/// D4PG's actor step, end to end: J = −1/N Σ Σ_k softmax(Z(s, μ(s)))_k z_k
/// through a distributional critic of 7 atoms and a 2-dimensional action,
/// against autograd; then with dQ/da clipped to [−1, 1] (acme's `clipping`:
/// the actor follows −1/N Σ μ · clip(dQ/dμ) with dQ/dμ held fixed, as rlax's
/// `dpg_loss` builds it).
#[test]
fn written_out_distributional_policy_gradients_are_autograds() {
    use super::categorical::{MeanValue, Support};
    let (rows, atoms) = (9, 7);
    let mut rng = crate::rng::seeded(12);
    let s = standard_normal_values(rows * 3, &mut rng);
    let ts = matrix(&s, rows);
    let action = ActionScale { action_scale: vec![2.0, 0.5], action_bias: vec![0.0, 0.25], linear: false };
    let actor = mlp(3, &[16, 8], 2, 1, 13);
    // A wide support makes |dQ/da| exceed 1 at some rows and not at others.
    let support = Support::new(-40.0, 25.0, atoms);
    let critic = Critic::with_outputs(3, 2, &[16, 8], 1, atoms, 3.0, &mut rng);
    let z = row(&(0..atoms).map(|k| support.atom(k)).collect::<Vec<_>>());
    for clipping in [false, true] {
        let torch_actor = TorchMlp::of(&actor, true);
        let mu = torch_actor.forward(&ts, 0).tanh() * row(&action.action_scale) + row(&action.action_bias);
        let q = (TorchCritic::of(&critic, false).q(&ts, &mu, 0).softmax(1, Kind::Float) * &z).sum_dim_intlist(
            1,
            false,
            Kind::Float,
        );
        let loss = -q.mean(None);
        let dqda = Tensor::run_backward(&[q.sum(None)], &[&mu], true, false).remove(0);
        let dqda_values = to_vec(&dqda);
        let surrogate = if clipping {
            let clipped = dqda.clamp(-1.0, 1.0).detach();
            let n_clipped = dqda_values.iter().filter(|g| g.abs() > 1.0).count();
            assert!(n_clipped > 0 && n_clipped < dqda_values.len(), "{n_clipped} of {} clipped", dqda_values.len());
            -(&mu * clipped).sum(None) / rows as f64
        } else {
            loss.shallow_clone()
        };
        surrogate.backward();
        let mut grads = vec![0.0; actor.params().len()];
        let mut objective = MeanValue::new(support.clone(), clipping);
        let got = losses::policy_step(
            &actor,
            &critic,
            &s,
            rows,
            &action,
            &mut objective,
            0.0,
            &mut PolicyWork::default(),
            &mut grads,
        );
        let what = format!("−mean Σ p_k z_k, dQ/da clipped: {clipping}");
        assert!((got - loss.double_value(&[])).abs() < 1e-5 * loss.double_value(&[]).abs().max(1.0), "J: {what}");
        assert_close(&grads, &torch_actor.grads(), 1e-5, &what);
        assert!(torch_actor.grads().iter().any(|&g| g != 0.0), "{what}: a gradient to compare");
    }
}
