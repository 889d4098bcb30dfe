//! Polyak averaging of a target network: θ' ← τθ + (1 − τ)θ'.

/// θ' ← τθ + (1 − τ)θ' over two equally laid-out parameter buffers, in the
/// form of libtorch's `lerp_`: θ' + τ(θ − θ') for τ < ½, and
/// θ − (θ − θ')(1 − τ) otherwise (exact at τ = 1, a hard copy). libtorch's
/// vectorised kernel fuses the multiply-add, so it can differ in the last bit.
pub fn soft_update(target: &mut [f32], online: &[f32], tau: f64) {
    assert_eq!(target.len(), online.len(), "a target laid out as its network");
    let tau = tau as f32;
    if tau < 0.5 {
        for (t, &o) in target.iter_mut().zip(online) {
            *t += tau * (o - *t);
        }
    } else {
        for (t, &o) in target.iter_mut().zip(online) {
            *t = o - (o - *t) * (1.0 - tau);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn soft_update_is_tau_online_plus_one_minus_tau_target() {
        let online = [3.0f32, -1.0];
        let mut target = [1.0f32, 1.0];
        soft_update(&mut target, &online, 0.1);
        // 0.1·3 + 0.9·1 = 1.2;  0.1·(−1) + 0.9·1 = 0.8
        assert!((target[0] - 1.2).abs() < 1e-6 && (target[1] - 0.8).abs() < 1e-6, "{target:?}");
        soft_update(&mut target, &online, 0.1);
        // 0.1·3 + 0.9·1.2 = 1.38;  0.1·(−1) + 0.9·0.8 = 0.62
        assert!((target[0] - 1.38).abs() < 1e-6 && (target[1] - 0.62).abs() < 1e-6, "{target:?}");
        soft_update(&mut target, &online, 1.0);
        assert_eq!(target, online, "τ = 1 is a hard copy");
    }

    #[test]
    fn soft_update_is_libtorchs_lerp_to_an_ulp() {
        let mut rng = crate::rng::seeded(3);
        let online = super::super::reference::standard_normal_values(257, &mut rng);
        let target0 = super::super::reference::standard_normal_values(257, &mut rng);
        for tau in [0.005, 0.3, 0.7] {
            let mut target = target0.clone();
            soft_update(&mut target, &online, tau);
            let t = tch::Tensor::from_slice(&target0);
            let expected = t.lerp(&tch::Tensor::from_slice(&online), tau);
            for (x, y) in target.iter().zip(super::super::reference::to_vec(&expected)) {
                assert!((x - y).abs() <= f32::EPSILON * y.abs().max(1.0), "τ {tau}: {x} vs {y}");
            }
        }
    }
}
