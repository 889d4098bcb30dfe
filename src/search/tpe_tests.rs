use super::*;
use crate::rng;
use serde_json::{json, Value};

/// The distribution of a fixture row's kind, range and (for a choice) count.
fn distribution(kind: &str, low: f64, high: f64) -> Distribution {
    match kind {
        "uniform" => Distribution::Uniform { low, high },
        "log" => Distribution::LogUniform { low, high },
        "int" => Distribution::Int { low: low as i64, high: high as i64 },
        "choice" => Distribution::Choice((0..=high as i64).map(Value::from).collect()),
        other => panic!("kind {other}"),
    }
}

fn value(kind: &str, x: f64) -> Value {
    match kind {
        "int" | "choice" => Value::from(x as i64),
        _ => Value::from(x),
    }
}

#[test]
fn the_parzen_estimators_are_optunas() {
    // tests/data/tpe_parzen.csv: Optuna 5.1.0's _ParzenEstimator (made by tpe_parzen.py).
    let text = include_str!("../../tests/data/tpe_parzen.csv");
    let mut rows = 0;
    for line in text.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        let (kind, low, high) = (c[1], c[2].parse::<f64>().unwrap(), c[3].parse::<f64>().unwrap());
        let d = distribution(kind, low, high);
        let obs: Vec<f64> =
            c[4].split_whitespace().map(|v| quantile(&d, &value(kind, v.parse().unwrap())).unwrap()).collect();
        let (x, expected) = (c[5].parse::<f64>().unwrap(), c[6].parse::<f64>().unwrap());
        let parzen = Parzen::fit(Axis::of(&d), &obs);
        let mut got = parzen.ln_pdf(quantile(&d, &value(kind, x)).unwrap());
        // Optuna's density is over x (or ln x); the cube's u is that over the range's width.
        got -= match d {
            Distribution::Uniform { low, high } => math::ln(high - low),
            Distribution::LogUniform { low, high } => math::ln(math::ln(high) - math::ln(low)),
            _ => 0.0,
        };
        assert!((got - expected).abs() < 1e-9, "{}: at {x}: {got} vs Optuna's {expected}", c[0]);
        rows += 1;
    }
    assert_eq!(rows, 42);
}

#[test]
fn the_bandwidths_are_the_gaps_to_the_neighbours_clipped() {
    // Observations 0.2, 0.7, 0.9 between the ends 0 and 1: gaps 0.2 | 0.5 0.2 | 0.1.
    // The outermost take their inner gap (0.5 and 0.2), 0.7 the larger of its two (0.5);
    // the clip is [1/5, 1]. The prior: μ 0.5, σ 1; every weight ¼.
    let p = Parzen::fit(Axis::Continuous, &[0.2, 0.7, 0.9]);
    assert_eq!(p.mu, [0.2, 0.7, 0.9, 0.5]);
    let expected = [0.5, 0.5, 0.2, 1.0];
    assert!(p.sigma.iter().zip(expected).all(|(s, e)| (s - e).abs() < 1e-15), "{:?}", p.sigma);
    assert_eq!(p.weights, [0.25; 4]);
    // The density by hand: ¼ Σ φ((u − μ)/σ)/σ / (Φ((1 − μ)/σ) − Φ(−μ/σ)), Φ by Simpson's rule.
    let phi = |t: f64| (-0.5 * t * t).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let big_phi = |z: f64| {
        let (n, a) = (2000, -12.0);
        let h = (z - a) / n as f64;
        (0..=n)
            .map(|i| {
                phi(a + i as f64 * h)
                    * if i == 0 || i == n {
                        1.0
                    } else if i % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    }
            })
            .sum::<f64>()
            * h
            / 3.0
    };
    for u in [0.0, 0.2, 0.45, 0.8, 0.999] {
        let hand: f64 =
            p.mu.iter()
                .zip(&p.sigma)
                .map(|(&m, &s)| 0.25 * phi((u - m) / s) / s / (big_phi((1.0 - m) / s) - big_phi(-m / s)))
                .sum();
        assert!((p.ln_pdf(u) - hand.ln()).abs() < 1e-9, "at {u}: {} vs {}", p.ln_pdf(u), hand.ln());
    }
    // Many observations: the clip's floor is 1/100.
    let dense: Vec<f64> = (0..150).map(|i| i as f64 / 150.0).collect();
    assert!(Parzen::fit(Axis::Continuous, &dense).sigma[..150].iter().all(|&s| s == 0.01));
}

#[test]
fn gamma_and_the_weights_are_optunas_defaults() {
    let gamma: Vec<usize> = [0, 1, 10, 11, 40, 249, 251, 1000].iter().map(|&n| below_count(n)).collect();
    assert_eq!(gamma, [0, 1, 1, 2, 4, 25, 25, 25]);
    assert_eq!(weights(24), vec![1.0; 24]);
    let w = weights(30);
    // np.linspace(1/30, 1, 5) then 25 ones.
    let ramp = [
        1.0 / 30.0,
        1.0 / 30.0 + 0.25 * 29.0 / 30.0,
        1.0 / 30.0 + 0.5 * 29.0 / 30.0,
        1.0 / 30.0 + 0.75 * 29.0 / 30.0,
        1.0,
    ];
    assert!(w[..5].iter().zip(ramp).all(|(a, b)| (a - b).abs() < 1e-15), "{w:?}");
    assert_eq!(w[5..], [1.0; 25]);
}

#[test]
fn draws_follow_the_estimators_density() {
    // A choice: counts of 40,000 draws against the mixture's probabilities.
    let p = Parzen::fit(Axis::Categories(3), &[1.0 / 6.0, 5.0 / 6.0, 5.0 / 6.0]);
    let mut rng = rng::seeded(2);
    let mut counts = [0usize; 3];
    for _ in 0..40_000 {
        counts[Axis::Categories(3).bin(p.sample(&mut rng))] += 1;
    }
    for (c, &n) in counts.iter().enumerate() {
        let expected = math::exp(p.ln_pdf(Axis::Categories(3).centre(c)));
        assert!((n as f64 / 40_000.0 - expected).abs() < 0.01, "value {c}: {n} vs {expected}");
    }
    // A continuous axis: the share of draws below 0.3 against the density's integral.
    let p = Parzen::fit(Axis::Continuous, &[0.1, 0.15, 0.6]);
    let below = (0..40_000).filter(|_| p.sample(&mut rng) < 0.3).count() as f64 / 40_000.0;
    let integral: f64 = (0..3000).map(|i| math::exp(p.ln_pdf((i as f64 + 0.5) * 1e-4))).sum::<f64>() * 1e-4;
    assert!((below - integral).abs() < 0.01, "{below} vs {integral}");
}

/// A space of the SAC search's kinds: a log-uniform rate, a uniform, an integer and a choice.
fn space() -> Space {
    Space {
        params: vec![
            ("lr".into(), Distribution::LogUniform { low: 1e-5, high: 1e-1 }),
            ("tau".into(), Distribution::Uniform { low: 0.0, high: 1.0 }),
            ("batch".into(), Distribution::Int { low: 0, high: 15 }),
            (
                "hidden".into(),
                Distribution::Choice(vec![json!([64]), json!([256]), json!([64, 64]), json!([256, 256])]),
            ),
        ],
    }
}

/// A known optimum: lr 3e-4, τ 0.7, batch 11, hidden [64, 64]; its value 0, each term ≤ 0.
fn objective(config: &[(String, Value)]) -> f64 {
    let lr = config[0].1.as_f64().unwrap();
    let tau = config[1].1.as_f64().unwrap();
    let batch = config[2].1.as_i64().unwrap() as f64;
    let hidden = if config[3].1 == json!([64, 64]) { 0.0 } else { -0.5 };
    -(lr.log10() + 3.5).powi(2) / 4.0 - (tau - 0.7).powi(2) * 4.0 - ((batch - 11.0) / 8.0).powi(2) + hidden
}

/// The best value a TPE search of `evaluations` reaches from `seed` (its startup Sobol, then batches).
fn tpe_best(seed: u64, evaluations: usize, settings: &TpeSettings) -> f64 {
    let space = space();
    let mut points: Vec<Vec<f64>> = space
        .sample(crate::search::Sampler::Sobol, settings.startup, &mut rng::seeded(seed))
        .iter()
        .map(|c| space.params.iter().zip(c).map(|((_, d), (_, v))| quantile(d, v).unwrap()).collect())
        .collect();
    let mut scores: Vec<f64> = Vec::new();
    let mut round = 0;
    loop {
        for u in &points[scores.len()..] {
            let config: Vec<(String, Value)> =
                space.params.iter().zip(u).map(|((n, d), &u)| (n.clone(), d.at(u))).collect();
            scores.push(objective(&config));
        }
        if scores.len() >= evaluations {
            return scores[..evaluations].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        }
        let mut ranked: Vec<(usize, Vec<f64>)> = points.iter().cloned().enumerate().collect();
        ranked.sort_by(|a, b| scores[b.0].total_cmp(&scores[a.0]).then(a.0.cmp(&b.0)));
        round += 1;
        let mut rng = rng::seeded(seed);
        rng.set_stream(round);
        points.extend(propose(&space, &ranked, settings.batch, settings, &mut rng));
    }
}

fn random_best(seed: u64, evaluations: usize) -> f64 {
    let configs = space().sample(crate::search::Sampler::Random, evaluations, &mut rng::seeded(1000 + seed));
    configs.iter().map(|c| objective(c)).fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn tpe_beats_random_search_at_equal_evaluations_on_a_known_optimum() {
    let settings = TpeSettings::default();
    let (seeds, evaluations) = (30, 60);
    let mut tpe: Vec<f64> = (0..seeds).map(|s| -tpe_best(s, evaluations, &settings)).collect();
    let mut random: Vec<f64> = (0..seeds).map(|s| -random_best(s, evaluations)).collect();
    tpe.sort_by(f64::total_cmp);
    random.sort_by(f64::total_cmp);
    // Regrets (distance below the optimum), seeds pooled: TPE's median and mean are lower, and
    // it wins more than three seeds in four when each TPE seed meets each random one.
    let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
    let wins = tpe.iter().map(|t| random.iter().filter(|r| t < r).count()).sum::<usize>() as f64;
    let share = wins / (seeds * seeds) as f64;
    assert!(
        tpe[15] < random[15] && mean(&tpe) < mean(&random) && share > 0.75,
        "median regret {} vs {}, mean {} vs {}, P(TPE better) {share}",
        tpe[15],
        random[15],
        mean(&tpe),
        mean(&random)
    );
}

#[test]
fn proposals_are_a_function_of_the_scores_and_the_seed_and_a_batch_spreads() {
    let space = space();
    let ranked: Vec<(usize, Vec<f64>)> =
        (0..12).map(|i| (i, vec![(i as f64 * 0.37) % 1.0, (i as f64 * 0.61) % 1.0, 0.5, 0.1])).collect();
    let settings = TpeSettings::default();
    let a = propose(&space, &ranked, 4, &settings, &mut rng::seeded(3));
    assert_eq!(a, propose(&space, &ranked, 4, &settings, &mut rng::seeded(3)));
    assert_ne!(a, propose(&space, &ranked, 4, &settings, &mut rng::seeded(4)));
    for (i, p) in a.iter().enumerate() {
        assert!(p.iter().all(|u| (0.0..1.0).contains(u)), "{p:?}");
        assert!(a[..i].iter().all(|q| q[..2] != p[..2]), "proposal {i} repeats one before it");
    }
    // The first proposal of a batch of 4 is the batch of 1's.
    assert_eq!(propose(&space, &ranked, 1, &settings, &mut rng::seeded(3))[0], a[0]);
}

#[test]
fn quantiles_invert_the_distributions() {
    for (d, v, u) in [
        (Distribution::Uniform { low: -1.0, high: 3.0 }, json!(0.0), 0.25),
        (Distribution::LogUniform { low: 1e-4, high: 1e-2 }, json!(1e-3), 0.5),
        (Distribution::Int { low: 16, high: 19 }, json!(17), 0.375),
        (Distribution::Choice(vec![json!("a"), json!("b")]), json!("b"), 0.75),
    ] {
        let q = quantile(&d, &v).unwrap();
        assert!((q - u).abs() < 1e-12, "{d:?}: {q}");
        let back = d.at(q);
        assert!(back == v || (back.as_f64().unwrap() / v.as_f64().unwrap() - 1.0).abs() < 1e-12, "{d:?}: {back}");
    }
    assert_eq!(quantile(&Distribution::Choice(vec![json!(1)]), &json!(2)), None);
}
