//! The elementary functions a run computes, from one pure-Rust
//! implementation (the `libm` crate, a port of musl's), never the platform's
//! libm: glibc picks its exp, log, sin, … per CPU (FMA or not), and another
//! OS has another libm, so calling them would make a run's bytes depend on
//! the machine. Everything the agents, the environments and the replay
//! compute beyond + − × ÷ √ goes through here.

/// tanh x.
#[inline]
pub fn tanh_f32(x: f32) -> f32 {
    libm::tanhf(x)
}

/// tanh x.
#[inline]
pub fn tanh(x: f64) -> f64 {
    libm::tanh(x)
}

/// eˣ.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// eˣ.
#[inline]
pub fn exp_f32(x: f32) -> f32 {
    libm::expf(x)
}

/// ln x.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// ln x.
#[inline]
pub fn ln_f32(x: f32) -> f32 {
    libm::logf(x)
}

/// ln(1 + x), accurate near 0.
#[inline]
pub fn ln_1p(x: f64) -> f64 {
    libm::log1p(x)
}

/// softplus(x) = ln(1 + eˣ), without overflow: max(x, 0) + ln(1 + e^−|x|).
#[inline]
pub fn softplus(x: f64) -> f64 {
    x.max(0.0) + ln_1p(exp(-x.abs()))
}

/// sin x (radians).
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// cos x (radians).
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// erfc x = 1 − erf x, accurate where erf x is near 1.
#[inline]
pub fn erfc(x: f64) -> f64 {
    libm::erfc(x)
}

/// xʸ.
#[inline]
pub fn pow(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// xⁿ by repeated squaring (the same multiplications whatever the platform).
pub fn powi(x: f64, n: i32) -> f64 {
    let (mut base, mut e, mut result) = (x, n.unsigned_abs(), 1.0);
    while e > 0 {
        if e & 1 == 1 {
            result *= base;
        }
        base *= base;
        e >>= 1;
    }
    if n < 0 {
        1.0 / result
    } else {
        result
    }
}

/// A standard normal draw from `rng`, by the Box–Muller transform of two
/// uniform draws: √(−2 ln u₁) · cos(2π u₂) with u₁ ∈ (0, 1], u₂ ∈ [0, 1).
/// (rand_distr's ziggurat calls the platform's exp and ln.)
pub fn standard_normal(rng: &mut crate::rng::Rng) -> f64 {
    use rand::Rng as _;
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * ln(u1)).sqrt() * cos(2.0 * std::f64::consts::PI * u2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_functions_agree_with_the_platforms_to_an_ulp_or_two() {
        let close = |x: f64, y: f64| (x - y).abs() <= 4.0 * f64::EPSILON * y.abs().max(f64::MIN_POSITIVE);
        for i in -2000..=2000 {
            let x = i as f64 / 97.0;
            assert!(close(tanh(x), x.tanh()) && close(exp(x), x.exp()) && close(sin(x), x.sin()), "at {x}");
            assert!(close(cos(x), x.cos()) && close(ln_1p(x.abs()), x.abs().ln_1p()), "at {x}");
            if x > 0.0 {
                assert!(close(ln(x), x.ln()) && close(pow(x, 0.6), x.powf(0.6)), "at {x}");
            }
            let xf = x as f32;
            let closef = |a: f32, b: f32| (a - b).abs() <= 4.0 * f32::EPSILON * b.abs().max(f32::MIN_POSITIVE);
            assert!(closef(tanh_f32(xf), xf.tanh()) && closef(exp_f32(xf.min(80.0)), xf.min(80.0).exp()), "at {x}");
        }
        assert_eq!(softplus(1000.0), 1000.0);
        assert!((softplus(0.0) - std::f64::consts::LN_2).abs() < 1e-15);
        assert!(softplus(-800.0) >= 0.0 && softplus(-800.0) < 1e-300);
    }

    #[test]
    fn standard_normal_draws_have_its_moments() {
        let mut rng = crate::rng::seeded(5);
        let n = 200_000;
        let draws: Vec<f64> = (0..n).map(|_| standard_normal(&mut rng)).collect();
        let mean = draws.iter().sum::<f64>() / n as f64;
        let var = draws.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        let kurtosis = draws.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n as f64 / (var * var);
        // Standard errors: 0.0022 for the mean, 0.0032 for the variance, 0.011 for the kurtosis.
        assert!(mean.abs() < 0.01 && (var - 1.0).abs() < 0.015 && (kurtosis - 3.0).abs() < 0.06);
        let below = draws.iter().filter(|&&x| x < -1.959964).count() as f64 / n as f64;
        assert!((below - 0.025).abs() < 0.002, "P(Z < −1.96) ≈ 0.025: {below}");
        assert!(draws.iter().all(|x| x.is_finite()));
    }
}
