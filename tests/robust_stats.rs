//! Robust statistics against rliable 1.2.0 on `tests/data/rliable_synthetic_scores.csv`
//! (values from shared/ref/README.md).

use rlsweep::rng;
use rlsweep::stats::robust::{bootstrap, bootstrap_improvement, iqm, mean, probability_of_improvement};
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
