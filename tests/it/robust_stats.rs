//! Robust statistics against rliable 1.2.0 on `tests/data/rliable_synthetic_scores.csv`
//! (values from shared/ref/README.md) and on `tests/data/rliable_curves.csv`.

use rlsweep::rng;
use rlsweep::stats::efficiency;
use rlsweep::stats::robust::{bootstrap, bootstrap_improvement, iqm, mean, probability_of_improvement, Estimate};
use std::collections::BTreeMap;

fn scores() -> BTreeMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/rliable_synthetic_scores.csv"))
        .unwrap();
    let mut out: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for line in text.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        out.entry(cells[0].to_owned()).or_default().push(cells[2].parse().unwrap());
    }
    out
}

#[test]
fn iqm_and_mean_match_rliable() {
    let s = scores();
    for (algo, iqm_ref, mean_ref) in [
        ("random_like", -1111.0363, -1112.1789),
        ("sac_like", -172.3035, -171.0424),
        ("td3_like", -166.9483, -167.2477),
    ] {
        assert_eq!(s[algo].len(), 10);
        assert!((iqm(&s[algo]) - iqm_ref).abs() < 1e-4, "{algo}: IQM {}", iqm(&s[algo]));
        assert!((mean(&s[algo]) - mean_ref).abs() < 1e-4, "{algo}: mean {}", mean(&s[algo]));
    }
}

#[test]
fn probability_of_improvement_matches_rliable() {
    let s = scores();
    assert_eq!(probability_of_improvement(&s["sac_like"], &s["td3_like"]), 0.48);
    assert_eq!(probability_of_improvement(&s["td3_like"], &s["sac_like"]), 0.52);
    assert_eq!(probability_of_improvement(&s["sac_like"], &s["random_like"]), 1.0);
}

#[test]
fn bootstrap_intervals_are_within_15_percent_of_rliables() {
    let s = scores();
    let close = |what: &str, (low, high): (f64, f64), (ref_low, ref_high): (f64, f64)| {
        let tol = 0.15 * (ref_high - ref_low);
        assert!(
            (low - ref_low).abs() <= tol && (high - ref_high).abs() <= tol,
            "{what}: [{low:.2}, {high:.2}] vs rliable [{ref_low}, {ref_high}]"
        );
    };
    let mut rng = rng::seeded(0);
    let sac = bootstrap(&s["sac_like"], iqm, 2000, &mut rng);
    close("IQM sac_like", (sac.low, sac.high), (-189.98, -152.98));
    let td3 = bootstrap(&s["td3_like"], iqm, 2000, &mut rng);
    close("IQM td3_like", (td3.low, td3.high), (-199.06, -138.45));
    let p = bootstrap_improvement(&s["sac_like"], &s["td3_like"], 2000, &mut rng);
    assert_eq!(p.value, 0.48);
    close("P(sac_like > td3_like)", (p.low, p.high), (0.21, 0.75));
    // Seeded: the same generator state gives the same interval.
    let again = bootstrap(&s["sac_like"], iqm, 2000, &mut rng::seeded(0));
    assert_eq!(again, sac);
}

/// rliable 1.2.0 on `tests/data/rliable_curves.csv` (`tests/data/rliable_curves.py` made both, 50,000 resamples).
fn curves() -> BTreeMap<(String, String), Vec<Vec<(i64, f64)>>> {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/rliable_curves.csv")).unwrap();
    // (algorithm, env) → runs → (episode, test mean)
    let mut out: BTreeMap<(String, String), Vec<Vec<(i64, f64)>>> = BTreeMap::new();
    for line in text.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        let runs = out.entry((c[0].to_owned(), c[2].to_owned())).or_default();
        let run: usize = c[1].parse().unwrap();
        if runs.len() <= run {
            runs.resize(run + 1, Vec::new());
        }
        runs[run].push((c[3].parse().unwrap(), c[4].parse().unwrap()));
    }
    out
}

/// Within 15% of rliable's interval width at each end (bootstrap noise at 2,000 resamples).
fn close_interval(what: &str, got: &Estimate, (low, high): (f64, f64)) {
    let tol = 0.15 * (high - low);
    assert!(
        (got.low - low).abs() <= tol && (got.high - high).abs() <= tol,
        "{what}: [{:.4}, {:.4}] vs rliable [{low}, {high}]",
        got.low,
        got.high
    );
}

#[test]
fn iqm_sample_efficiency_curves_match_rliable() {
    let data = curves();
    let expected: [(&str, [f64; 6], [f64; 6], [f64; 6]); 2] = [
        (
            "fast",
            [-1194.4035, -930.7892, -621.553, -528.8852, -495.7148, -334.0143],
            [-1269.7757, -1067.9013, -728.6457, -591.2892, -593.3255, -458.7108],
            [-1103.4947, -787.6192, -546.2438, -401.2738, -381.0632, -250.425],
        ),
        (
            "slow",
            [-1352.2572, -1261.7595, -1092.1077, -863.8723, -849.39, -814.7698],
            [-1471.7672, -1331.3823, -1165.1047, -1052.9345, -949.4325, -945.3905],
            [-1261.222, -1231.794, -978.8107, -750.2363, -737.2282, -700.097],
        ),
    ];
    for (algo, iqm_ref, low_ref, high_ref) in expected {
        let runs = &data[&(algo.to_owned(), "Pendulum-v0".to_owned())];
        let runs: Vec<&[(i64, f64)]> = runs.iter().map(Vec::as_slice).collect();
        let curve = efficiency::iqm_curve(&runs, &mut rng::seeded(0));
        assert_eq!(curve.iter().map(|p| p.0).collect::<Vec<_>>(), [4, 8, 12, 16, 20, 24]);
        for (i, (episode, n, e)) in curve.iter().enumerate() {
            assert_eq!(*n, 10);
            assert!((e.value - iqm_ref[i]).abs() < 1e-3, "{algo} IQM at {episode}: {} vs {}", e.value, iqm_ref[i]);
            close_interval(&format!("{algo} IQM at episode {episode}"), e, (low_ref[i], high_ref[i]));
        }
    }
}

#[test]
fn normalized_final_aggregates_over_two_environments_match_rliable() {
    let data = curves();
    let reference = BTreeMap::from([("Pendulum-v0", (-1600.0, -150.0)), ("MountainCarContinuous-v0", (-100.0, 95.0))]);
    let expected: [(&str, [f64; 4], [f64; 4], [f64; 4]); 2] = [
        ("fast", [0.87, 0.887, 0.87, 0.1302], [0.8288, 0.8333, 0.8288, 0.0916], [0.9086, 0.9282, 0.9086, 0.1712]),
        ("slow", [0.5399, 0.5393, 0.5399, 0.4601], [0.4947, 0.4833, 0.4947, 0.4141], [0.5859, 0.5932, 0.5859, 0.5053]),
    ];
    for (algo, point, low, high) in expected {
        // rliable's task order: Pendulum, then MountainCar; the last test phase of each run, normalised.
        let strata: Vec<Vec<f64>> = ["Pendulum-v0", "MountainCarContinuous-v0"]
            .iter()
            .map(|env| {
                let (lo, hi) = reference[env];
                data[&(algo.to_owned(), (*env).to_owned())]
                    .iter()
                    .map(|run| (run.last().unwrap().1 - lo) / (hi - lo))
                    .collect()
            })
            .collect();
        let got = efficiency::aggregates(&strata, true, &mut rng::seeded(0));
        for (i, name) in ["median", "IQM", "mean", "optimality gap"].iter().enumerate() {
            let e = got[i].as_ref().unwrap();
            assert!((e.value - point[i]).abs() < 1e-4, "{algo} {name}: {} vs {}", e.value, point[i]);
            close_interval(&format!("{algo} {name}"), e, (low[i], high[i]));
        }
    }
    assert!(
        efficiency::aggregates(&[vec![0.5, 0.7]], false, &mut rng::seeded(0))[3].is_none(),
        "no gap on raw returns"
    );
}
