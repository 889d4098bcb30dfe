//! Searches: successive halving on the tuning seeds, promoted runs continued
//! from their shorter selves, the chosen configurations re-run on held-out
//! seeds, a killed search started again, and searches that cannot rank.

use rlsweep::search::driver::Record;
use rlsweep::search::plan::Role;
use rlsweep::spec::sweep::Sweep;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::{Command, Output};

pub(super) fn rlsweep(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rlsweep")).args(args).current_dir(dir).output().unwrap()
}

pub(super) fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// DDPG and SAC × 4 sampled learning rates and batch sizes, 2 tuning seeds,
/// rungs of 4, 8 and 16 episodes, the best 2 on 3 held-out seeds.
const SEARCH: &str = "
name: tiny-search
env: Pendulum-v0
grid:
  algorithm: [ddpg, sac]
params:
  episode_max_len: 40
  random_episodes: 2
  replay_min_size: 80
  hidden: [16, 16]
  test: {every_n_episode: 2, n_tests: 2}
search:
  space:
    lr: {log_uniform: [1e-4, 1e-2], set: [actor_lr, critic_lr]}
    batch_size: {int: [16, 64]}
  configurations: 4
  tuning_seeds: 2
  objective: area
  aggregate: mean
  scheduler: {min_episodes: 4, max_episodes: 16, eta: 2}
  final: {top: 2, seeds: 3}
";

fn plan(out: &Path) -> Sweep {
    serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap()
}

pub(super) fn record(out: &Path) -> Record {
    serde_json::from_str(&std::fs::read_to_string(out.join("search.json")).unwrap()).unwrap()
}

pub(super) fn read(out: &Path, id: &str, file: &str) -> String {
    std::fs::read_to_string(out.join("runs").join(id).join(file)).unwrap()
}

/// (run id → (episodes.csv, tests.csv)) of every complete run of a folder.
pub(super) fn csvs(out: &Path) -> BTreeMap<String, (String, String)> {
    std::fs::read_dir(out.join("runs"))
        .unwrap()
        .flatten()
        .filter(|e| !e.file_name().to_string_lossy().contains('.'))
        .map(|e| {
            let id = e.file_name().to_string_lossy().into_owned();
            let pair = (read(out, &id, "episodes.csv"), read(out, &id, "tests.csv"));
            (id, pair)
        })
        .collect()
}

#[test]
fn a_search_promotes_on_its_tuning_seeds_continues_promoted_runs_and_holds_out_seeds() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("search.yaml"), SEARCH).unwrap();
    let o = rlsweep(&["sweep", "search.yaml", "--jobs", "2", "--out", "out"], dir.path());
    assert!(o.status.success(), "{}", text(&o));
    let out = dir.path().join("out");
    let (sweep, record) = (plan(&out), record(&out));
    let search = sweep.search.as_ref().unwrap();
    assert_eq!(search.configs.len(), 8, "4 sampled points × 2 algorithms");
    // The ladder: 8 → 4 → 2 configurations, and the last rung chooses final.top.
    let sizes: Vec<(usize, usize, usize)> = record
        .rungs
        .iter()
        .map(|r| (r.episodes, r.decisions.len(), r.decisions.iter().filter(|d| d.decision.promoted).count()))
        .collect();
    assert_eq!(sizes, [(4, 8, 4), (8, 4, 2), (16, 2, 2)]);
    for (r, rung) in record.rungs.iter().enumerate() {
        for d in &rung.decisions {
            // Each score is the objective recomputed from the run's tests.csv:
            // the mean test return over every phase up to the rung's budget.
            for (&seed, &score) in search.tuning_seeds.iter().zip(&d.decision.scores) {
                let run = search.run(d.decision.config, seed, rung.episodes, Role::Rung { rung: r });
                let means: Vec<f64> = read(&out, &run.id, "tests.csv")
                    .lines()
                    .skip(1)
                    .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
                    .collect();
                assert_eq!(means.len(), rung.episodes / 2);
                assert!((score - means.iter().sum::<f64>() / means.len() as f64).abs() < 1e-9);
            }
            let mean = d.decision.scores.iter().sum::<f64>() / d.decision.scores.len() as f64;
            assert!((d.decision.estimate.value - mean).abs() < 1e-9, "aggregated by the mean over the seeds");
            assert!(d.decision.estimate.low <= mean && mean <= d.decision.estimate.high);
        }
        let values: Vec<f64> = rung.decisions.iter().map(|d| d.decision.estimate.value).collect();
        assert!(values.windows(2).all(|w| w[0] >= w[1]), "best first: {values:?}");
        // The promoted configurations, and only they, are trained at the next rung.
        let promoted: BTreeSet<usize> =
            rung.decisions.iter().filter(|d| d.decision.promoted).map(|d| d.decision.config).collect();
        let next: BTreeSet<usize> = match record.rungs.get(r + 1) {
            Some(next) => next.decisions.iter().map(|d| d.decision.config).collect(),
            None => record.chosen.iter().copied().collect(),
        };
        assert_eq!(promoted, next, "rung {r}");
    }
    // Held-out seeds: disjoint from the tuning seeds, and only the chosen configurations run on them.
    let tuning: BTreeSet<u64> = search.tuning_seeds.iter().copied().collect();
    let held_out: BTreeSet<u64> = search.final_seeds.iter().copied().collect();
    assert_eq!(tuning, BTreeSet::from([0, 1]));
    assert_eq!(held_out, BTreeSet::from([2, 3, 4]));
    let finals: Vec<_> = sweep.runs.iter().filter(|r| r.role == Some(Role::Final)).collect();
    assert_eq!(finals.len(), 2 * 3);
    assert!(finals.iter().all(|r| held_out.contains(&r.seed) && r.spec.episodes == 16));
    let rung_seeds: BTreeSet<u64> =
        sweep.runs.iter().filter(|r| matches!(r.role, Some(Role::Rung { .. }))).map(|r| r.seed).collect();
    assert!(rung_seeds.is_subset(&tuning) && tuning.is_disjoint(&held_out));
    // Promoted runs continued: a rung-r run trained only the episodes after rung r − 1's budget …
    for run in &sweep.runs {
        if let Some(Role::Rung { rung: r @ 1.. }) = run.role {
            let first = read(&out, &run.id, "times.csv").lines().nth(1).unwrap().split(',').next().unwrap().to_owned();
            assert_eq!(first, (record.rungs[r - 1].episodes + 1).to_string(), "{} seed {}", run.config, run.seed);
        }
    }
    // … no kept checkpoint outlives its use (the last rung's runs keep none) …
    let kept: Vec<String> = std::fs::read_dir(out.join("runs"))
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".last.partial"))
        .collect();
    assert!(kept.is_empty(), "{kept:?}");
    // … and every run, continued or not, is what a fresh run of its spec writes.
    let o = rlsweep(&["verify", "out", "--sample", "all"], dir.path());
    assert!(
        o.status.success() && text(&o).contains(&format!("{n} of {n} re-run(s) reproduced", n = sweep.runs.len())),
        "{}",
        text(&o)
    );
    let status = rlsweep(&["status", "out"], dir.path());
    assert!(text(&status).contains("rung 1 (8 episodes): 4 scored, 0 unscored; keeps 2"), "{}", text(&status));
    compared_with_one_configuration(dir.path(), &sweep, &record);
}

/// `rlsweep compare`: each chosen configuration's held-out runs against a sweep
/// of one configuration on seeds 2–5, paired on the seeds both hold (2–4), the
/// final return by the reference's rule (its last 2 test phases) — the numbers
/// recomputed here from the runs' tests.csv.
fn compared_with_one_configuration(dir: &Path, sweep: &Sweep, record: &Record) {
    let fixed = "name: fixed\nenv: Pendulum-v0\nseeds: [2, 3, 4, 5]\nparams:\n  episodes: 16\n  episode_max_len: 40\n  \
                 random_episodes: 2\n  replay_min_size: 80\n  hidden: [16, 16]\n  test: {every_n_episode: 2, n_tests: 2}\n\
                 report: {final_return: {last_tests: 2}}\n";
    std::fs::write(dir.join("fixed.yaml"), fixed).unwrap();
    let o = rlsweep(&["sweep", "fixed.yaml", "--jobs", "2", "--out", "fixed"], dir);
    assert!(o.status.success(), "{}", text(&o));
    let o = rlsweep(&["compare", "out", "fixed", "--against", "fixed", "--out", "compared"], dir);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o)
        .contains("| out | 8 configurations of Sobol points, successive halving over [4, 8, 16] episodes (η 2) |"));
    assert!(dir.join("compared/comparison.csv").exists() && dir.join("compared/comparison.md").exists());
    let means = |out: &str, id: &str| -> Vec<f64> {
        read(&dir.join(out), id, "tests.csv")
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
            .collect()
    };
    let scores = |out: &str, id: &str| {
        let m = means(out, id);
        (m.iter().sum::<f64>() / m.len() as f64, m[m.len() - 2..].iter().sum::<f64>() / 2.0)
    };
    let reference: BTreeMap<u64, (f64, f64)> =
        plan(&dir.join("fixed")).runs.iter().map(|r| (r.seed, scores("fixed", &r.id))).collect();
    let against = rlsweep::compare::entries(&dir.join("fixed"), 2).unwrap().remove(0);
    let found = rlsweep::compare::entries(&dir.join("out"), 2).unwrap();
    assert_eq!(found.len(), 2, "one entry per chosen configuration");
    let search = sweep.search.as_ref().unwrap();
    for (row, &c) in rlsweep::compare::rows(found, &against).iter().zip(&record.chosen) {
        let runs = search.final_runs(&[c]);
        assert_eq!(row.entry.chosen, search.configs[c].label);
        assert_eq!((row.area.seeds, row.entry.planned), (3, 3));
        let own: Vec<(f64, f64)> = runs.iter().map(|r| scores("out", &r.id)).collect();
        let diffs: Vec<(f64, f64)> =
            runs.iter().zip(&own).map(|(r, s)| (s.0 - reference[&r.seed].0, s.1 - reference[&r.seed].1)).collect();
        let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        assert!(close(row.area.estimate.value, mean(&own.iter().map(|s| s.0).collect::<Vec<_>>())));
        assert!(close(row.final_return.estimate.value, mean(&own.iter().map(|s| s.1).collect::<Vec<_>>())));
        let paired_area: Vec<f64> = diffs.iter().map(|d| d.0).collect();
        assert!(close(row.paired_area.estimate.value, mean(&paired_area)) && row.paired_area.seeds == 3);
        assert_eq!(row.paired_area.wins, paired_area.iter().filter(|&&d| d > 0.0).count());
        assert!(close(row.paired_final.estimate.value, mean(&diffs.iter().map(|d| d.1).collect::<Vec<_>>())));
        for p in [&row.area, &row.final_return, &row.paired_area, &row.paired_final] {
            assert!(p.estimate.low <= p.estimate.value && p.estimate.value <= p.estimate.high, "{p:?}");
        }
    }
    assert_eq!(against.scores.len(), 4);
    // A folder of several configurations, or a search folder paired against that chose two, is refused.
    let o = rlsweep(&["compare", "fixed", "--against", "out"], dir);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("chose 2 configurations; the folder paired against holds one"), "{}", text(&o));
}

/// `rlsweep sweep FILE --jobs 1 --out OUT` in `dir`, killed (SIGKILL: no checkpoint, no
/// clean-up) once its first decision is in OUT/search.json; it must not have ended.
pub(super) fn killed_after_its_first_decision(file: &str, out: &str, dir: &Path) {
    use std::time::{Duration, Instant};
    let mut child = Command::new(env!("CARGO_BIN_EXE_rlsweep"))
        .args(["sweep", file, "--jobs", "1", "--out", out])
        .current_dir(dir)
        .stderr(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let decided = dir.join(out).join("search.json");
    let deadline = Instant::now() + Duration::from_secs(120);
    while !decided.exists() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(1));
    }
    child.kill().unwrap();
    assert!(!child.wait().unwrap().success(), "killed before the end");
}

#[test]
fn a_killed_search_started_again_ends_with_the_same_decisions_and_bytes() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("search.yaml"), SEARCH).unwrap();
    let o = rlsweep(&["sweep", "search.yaml", "--jobs", "1", "--out", "ref"], dir.path());
    assert!(o.status.success(), "{}", text(&o));
    killed_after_its_first_decision("search.yaml", "out", dir.path());
    let out = dir.path().join("out");
    assert!(record(&out).chosen.is_empty(), "killed mid-search: {:?}", record(&out).rungs.len());
    let o = rlsweep(&["sweep", "search.yaml", "--jobs", "1", "--out", "out"], dir.path());
    assert!(o.status.success(), "{}", text(&o));
    let (a, b) = (record(&dir.path().join("ref")), record(&out));
    assert_eq!(a.rungs, b.rungs, "the same decisions");
    assert_eq!((a.chosen, a.final_seeds), (b.chosen, b.final_seeds));
    assert_eq!(csvs(&dir.path().join("ref")), csvs(&out), "the same runs, byte for byte");
}

#[test]
fn a_search_whose_every_run_fails_ends_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let diverging = SEARCH.replace("[1e-4, 1e-2], set: [actor_lr, critic_lr]", "[1e29, 1e30], set: [critic_lr]");
    std::fs::write(dir.path().join("search.yaml"), diverging).unwrap();
    let o = rlsweep(&["sweep", "search.yaml", "--jobs", "2", "--out", "out"], dir.path());
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("ended at rung 0: no configuration could be scored (8 failed; the first: #0"), "{t}");
    assert!(t.contains("non-finite"), "the runs' reason is given: {t}");
    assert!(!t.contains("panicked"), "{t}");
}

/// A program that logs `{episodes}` training episodes and a test phase every
/// 2, its test return −100·(x − 0.3)² (or a constant, with `flat`).
fn program_search(flat: bool) -> String {
    let ret = if flat { "-50" } else { "-100*({x}-0.3)*({x}-0.3)" };
    format!(
        "
name: program-search
seeds: [0]
program:
  command:
    - sh
    - -c
    - >-
      echo episode,return > ep.csv && echo episode,mean > te.csv &&
      awk 'BEGIN {{{{ for (e = 1; e <= {{episodes}}; e++) {{{{ print e \",\" ({ret}); if (e % 2 == 0) print e \",\" ({ret}) >> \"te.csv\" }}}} }}}}' >> ep.csv
  metrics: {{format: csv, path: ep.csv, test_path: te.csv, x: episode, episode_return: return, test_return: mean}}
search:
  space:
    x: {{uniform: [0, 1]}}
  configurations: 8
  tuning_seeds: 2
  objective: {{last_tests: 1}}
  scheduler: {{min_episodes: 2, max_episodes: 8, eta: 2}}
  final: {{top: 1, seeds: 1}}
"
    )
}

#[test]
fn a_program_search_fills_the_budget_placeholder_and_a_flat_objective_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("p.yaml"), program_search(false).replace("seeds: [0]\n", "")).unwrap();
    let o = rlsweep(&["sweep", "p.yaml", "--jobs", "2", "--out", "out"], dir.path());
    assert!(o.status.success(), "{}", text(&o));
    let out = dir.path().join("out");
    let (sweep, record) = (plan(&out), record(&out));
    // Each rung's runs were given its budget: 2, 4, then 8 episodes.
    for run in &sweep.runs {
        let program = run.spec.program.as_ref().unwrap();
        let episodes = program.params["episodes"].as_u64().unwrap() as usize;
        let want = match run.role.unwrap() {
            Role::Rung { rung } => record.rungs[rung].episodes,
            Role::Final => 8,
        };
        assert_eq!(episodes, want);
        assert_eq!(read(&out, &run.id, "episodes.csv").lines().count(), 1 + want, "the program trained its budget");
    }
    // The best x is the one nearest 0.3 of the sampled eight.
    let search = sweep.search.as_ref().unwrap();
    let x = |c: usize| search.configs[c].values[0].1.as_f64().unwrap();
    let nearest = (0..8).min_by(|&a, &b| (x(a) - 0.3).abs().total_cmp(&(x(b) - 0.3).abs())).unwrap();
    assert_eq!(record.chosen, [nearest]);

    std::fs::write(dir.path().join("flat.yaml"), program_search(true).replace("seeds: [0]\n", "")).unwrap();
    let o = rlsweep(&["sweep", "flat.yaml", "--out", "flat"], dir.path());
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("ended at rung 0: the objective is -50 for every configuration"), "{}", text(&o));
}

#[test]
fn a_program_without_test_phases_is_judged_on_its_training_returns_at_its_timestep_budget() {
    let dir = tempfile::tempdir().unwrap();
    let file = "
name: timesteps
program:
  command:
    - sh
    - -c
    - >-
      echo episode,return > ep.csv &&
      awk 'BEGIN {{ for (e = 1; e <= {total_timesteps} / 2; e++) print e \",\" (-100*({x}-0.3)*({x}-0.3)) }}' >> ep.csv
  metrics: {format: csv, path: ep.csv, x: episode, episode_return: return}
search:
  space:
    x: {uniform: [0, 1]}
  configurations: 8
  tuning_seeds: 2
  objective: {last_tests: 2}
  scheduler: {min_timesteps: 4, max_timesteps: 16, eta: 2}
  final: {top: 1, seeds: 1}
";
    std::fs::write(dir.path().join("t.yaml"), file).unwrap();
    let o = rlsweep(&["sweep", "t.yaml", "--jobs", "2", "--out", "out"], dir.path());
    assert!(o.status.success(), "{}", text(&o));
    let out = dir.path().join("out");
    let (sweep, record) = (plan(&out), record(&out));
    assert_eq!(record.rungs.iter().map(|r| r.episodes).collect::<Vec<_>>(), [4, 8, 16], "budgets in timesteps");
    for run in &sweep.runs {
        let steps = run.spec.program.as_ref().unwrap().params["total_timesteps"].as_u64().unwrap() as usize;
        assert_eq!(read(&out, &run.id, "episodes.csv").lines().count(), 1 + steps / 2, "the program ran its budget");
    }
    let search = sweep.search.as_ref().unwrap();
    let x = |c: usize| search.configs[c].values[0].1.as_f64().unwrap();
    for rung in &record.rungs {
        for d in &rung.decisions {
            // The last 2 training returns, each −100·(x − 0.3)².
            let want = -100.0 * (x(d.decision.config) - 0.3).powi(2);
            assert!(d.decision.scores.iter().all(|s| (s - want).abs() < 1e-3), "{:?} vs {want}", d.decision.scores);
        }
    }
    let nearest = (0..8).min_by(|&a, &b| (x(a) - 0.3).abs().total_cmp(&(x(b) - 0.3).abs())).unwrap();
    assert_eq!(record.chosen, [nearest]);
}

/// `program_search`'s objective −100·(x − 0.3)² searched by TPE: 4 Sobol
/// points, then rounds of 2 proposals, 10 points in all.
fn tpe_search() -> String {
    program_search(false)
        .replace("seeds: [0]\n", "")
        .replace("  configurations: 8\n", "  sampler: {tpe: {startup: 4, batch: 2}}\n  configurations: 10\n")
}

#[test]
fn a_tpe_search_proposes_each_round_from_the_scores_before_it_and_restarts_to_the_same_bytes() {
    use rlsweep::search::{tpe, Space};
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("t.yaml"), tpe_search()).unwrap();
    let o = rlsweep(&["sweep", "t.yaml", "--jobs", "2", "--out", "out"], dir.path());
    assert!(o.status.success(), "{}", text(&o));
    let out = dir.path().join("out");
    let (sweep, record) = (plan(&out), record(&out));
    let search = sweep.search.as_ref().unwrap();
    assert_eq!(search.configs.len(), 10);
    // Round 0 is the Sobol search of its 4 points; rounds 1–3 halve their 2 each (2 → 1 → 1).
    let sobol = rlsweep::spec::sweep::parse_sweep(
        &tpe_search()
            .replace("  sampler: {tpe: {startup: 4, batch: 2}}\n  configurations: 10\n", "  configurations: 4\n"),
        Path::new("s.yaml"),
    )
    .unwrap();
    let values = |c: &rlsweep::search::plan::Config| c.values.clone();
    assert_eq!(
        sobol.search.unwrap().configs.iter().map(values).collect::<Vec<_>>(),
        search.configs[..4].iter().map(values).collect::<Vec<_>>()
    );
    let shape: Vec<(usize, usize, usize)> =
        record.rungs.iter().map(|r| (r.round, r.episodes, r.decisions.len())).collect();
    assert_eq!(shape[..3], [(0, 2, 4), (0, 4, 2), (0, 8, 1)]);
    assert_eq!(
        shape[3..],
        [(1, 2, 2), (1, 4, 1), (1, 8, 1), (2, 2, 2), (2, 4, 1), (2, 8, 1), (3, 2, 2), (3, 4, 1), (3, 8, 1)]
    );
    // Each round's points are TPE's proposals from the scores of the rounds before it: ranked by
    // the highest rung reached, then the score there; the generator is the seed's round stream.
    let space = Space { params: search.params.iter().map(|p| (p.name.clone(), p.distribution.clone())).collect() };
    let x = |c: usize| search.configs[c].values[0].1.as_f64().unwrap();
    for round in 1..=3 {
        let mut reached: BTreeMap<usize, (usize, f64)> = BTreeMap::new();
        for r in record.rungs.iter().filter(|r| r.round < round) {
            for d in &r.decisions {
                reached.insert(d.decision.config, (r.rung, d.decision.estimate.value));
            }
        }
        let mut ranked: Vec<(usize, (usize, f64))> = reached.into_iter().collect();
        ranked.sort_by(|(a, p), (b, q)| q.0.cmp(&p.0).then(q.1.total_cmp(&p.1)).then(a.cmp(b)));
        let ranked: Vec<(usize, Vec<f64>)> = ranked.iter().map(|&(c, _)| (c, vec![x(c)])).collect();
        let mut rng = rlsweep::rng::seeded(search.seed);
        rng.set_stream((1 << 32) | round as u64);
        let settings = search.tpe.unwrap().settings;
        let proposed = tpe::propose(&space, &ranked, 2, &settings, &mut rng);
        let first = 4 + 2 * (round - 1);
        assert_eq!([x(first), x(first + 1)], [proposed[0][0], proposed[1][0]], "round {round}");
    }
    // The chosen configuration is the best at the last rung over every round: the x nearest 0.3.
    let nearest = (0..10).min_by(|&a, &b| (x(a) - 0.3).abs().total_cmp(&(x(b) - 0.3).abs())).unwrap();
    assert_eq!(record.chosen, [nearest]);
    let finals = sweep.runs.iter().filter(|r| r.role == Some(Role::Final)).count();
    assert_eq!(finals, 1);

    // Killed once round 1 has begun, and started again: the same plan and decisions, byte for byte.
    let copy = dir.path().join("again");
    std::fs::create_dir_all(copy.join("runs")).unwrap();
    for run in sweep.runs.iter().filter(|r| search.configs.iter().position(|c| c.label == r.config) < Some(5)) {
        let from = out.join("runs").join(&run.id);
        if from.exists() && run.role != Some(Role::Final) {
            assert!(Command::new("cp").arg("-r").arg(&from).arg(copy.join("runs")).status().unwrap().success());
        }
    }
    let o = rlsweep(&["sweep", "t.yaml", "--jobs", "2", "--out", "again"], dir.path());
    assert!(o.status.success(), "{}", text(&o));
    assert!(std::fs::read(out.join("plan.json")).unwrap() == std::fs::read(copy.join("plan.json")).unwrap());
    let (a, b) = (record, self::record(&copy));
    assert_eq!((a.rungs, a.chosen, a.final_seeds), (b.rungs, b.chosen, b.final_seeds), "the same decisions");
    assert_eq!(a.budget.tuning_episodes, b.budget.tuning_episodes);
    assert_eq!(csvs(&out), csvs(&copy));
}
