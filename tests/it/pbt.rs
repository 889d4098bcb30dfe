//! Population-Based Training: the bottom of each generation copies the top and
//! explores, an exploiting member's runs are its parent's continued with the new
//! settings (the bytes of the same run from scratch), the best member's schedule
//! is replayed on the held-out seeds, and a killed PBT started again ends with
//! the same decisions and bytes.

use super::search::{csvs, killed_after_its_first_decision, read, record, rlsweep, text};
use rlsweep::search::plan::Role;
use rlsweep::spec::sweep::Sweep;
use rlsweep::spec::RunSpec;

/// SAC × 4 sampled learning rates, temperatures and network shapes (not a
/// setting a stage changes), 2 tuning seeds, 3 generations of 4 episodes.
const PBT: &str = "
name: tiny-pbt
env: Pendulum-v0
params:
  algorithm: sac
  episode_max_len: 40
  random_episodes: 1
  batch_size: 16
  replay_min_size: 40
  hidden: [16, 16]
  test: {every_n_episode: 2, n_tests: 2}
search:
  space:
    lr: {log_uniform: [1e-4, 1e-2], set: [actor_lr, critic_lr]}
    alpha: {log_uniform: [0.05, 0.5]}
    shape: {choice: [[16, 16], [32]], set: [hidden]}
  configurations: 4
  tuning_seeds: 2
  objective: area
  scheduler: {pbt: {episodes: 12, interval: 4}}
  final: {seeds: 2}
";

#[test]
fn pbt_copies_the_top_into_the_bottom_continues_its_runs_exactly_and_replays_the_best_schedule() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("pbt.yaml"), PBT).unwrap();
    let o = rlsweep(&["sweep", "pbt.yaml", "--jobs", "2", "--out", "out"], dir.path());
    assert!(o.status.success(), "{}", text(&o));
    let (out, log) = (dir.path().join("out"), text(&o));
    let record = record(&out);
    assert_eq!(record.generations.iter().map(|g| g.episodes).collect::<Vec<_>>(), [4, 8, 12]);
    for (g, pair) in record.generations.windows(2).enumerate() {
        let (done, next) = (&pair[0], &pair[1]);
        // ⌈0.25 · 4⌉ = 1: the lowest-scored member copies the highest.
        let score = |m: usize| done.members[m].score.as_ref().unwrap().value;
        let top = (0..4).max_by(|&a, &b| score(a).total_cmp(&score(b)).then(b.cmp(&a))).unwrap();
        let bottom = (0..4).min_by(|&a, &b| score(a).total_cmp(&score(b)).then(b.cmp(&a))).unwrap();
        for (m, standing) in next.members.iter().enumerate() {
            if m != bottom {
                assert_eq!((standing.parent, &standing.state), (None, &done.members[m].state), "gen {g}: m{m} goes on");
                continue;
            }
            let parent = &done.members[top].state;
            assert_eq!(standing.parent, Some(top), "generation {}: the bottom copies the top", g + 1);
            assert_eq!(standing.state.root, parent.root, "its networks descend from the parent's");
            let (stage, inherited) = standing.state.schedule.split_last().unwrap();
            assert_eq!(inherited, &parent.schedule[..], "the parent's schedule, then a stage of its own");
            assert_eq!(stage.after, done.episodes);
            let value = |name: &str| standing.state.values.iter().find(|(n, _)| n == name).unwrap().1.clone();
            let lr = value("lr").as_f64().unwrap();
            assert_eq!((stage.actor_lr, stage.critic_lr, stage.alpha), (Some(lr), Some(lr), value("alpha").as_f64()));
            assert!((1e-4..=1e-2).contains(&lr), "explored within the range: {lr}");
            assert_eq!(value("shape"), parent.values[2].1, "a network's shape is not explored");
            // Its runs continue the parent's: the parent's episodes, then the new settings' —
            // the bytes of the same run trained from scratch.
            for (run, from) in standing.runs.iter().zip(&done.members[top].runs) {
                let (episodes, before) = (read(&out, run, "episodes.csv"), read(&out, from, "episodes.csv"));
                assert!(episodes.starts_with(&before), "generation {}: continues its parent's run", g + 1);
                let handed = format!("resuming after episode {} {}", done.episodes, &run[..12]);
                assert!(log.contains(&handed), "trained on from the parent's checkpoint: `{handed}` in\n{log}");
                let spec: RunSpec = serde_json::from_str(&read(&out, run, "spec.json")).unwrap();
                assert_eq!(spec.schedule, standing.state.schedule);
                let fresh = dir.path().join(format!("fresh-{run}"));
                let o = rlsweep(
                    &[
                        "run",
                        &out.join("runs").join(run).join("spec.json").to_string_lossy(),
                        "--out",
                        &fresh.to_string_lossy(),
                    ],
                    dir.path(),
                );
                assert!(o.status.success(), "{}", text(&o));
                assert_eq!(read(&fresh, run, "episodes.csv"), episodes, "the same bytes from scratch");
            }
        }
    }
    // The best of the last generation, replayed: its root and schedule on the held-out seeds.
    let last = record.generations.last().unwrap();
    let best = (0..4).max_by(|&a, &b| {
        let s = |m: usize| last.members[m].score.as_ref().unwrap().value;
        s(a).total_cmp(&s(b)).then(b.cmp(&a))
    });
    let best = &last.members[best.unwrap()].state;
    assert_eq!(record.chosen, [best.root]);
    let plan: Sweep = serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    let finals: Vec<_> = plan.runs.iter().filter(|r| r.role == Some(Role::Final)).collect();
    assert_eq!(finals.iter().map(|r| r.seed).collect::<Vec<_>>(), [2, 3]);
    for run in finals {
        let base = &plan.search.as_ref().unwrap().configs[best.root].spec;
        let expected = RunSpec { seed: run.seed, episodes: 12, schedule: best.schedule.clone(), ..base.clone() };
        assert_eq!(run.spec, expected, "the replay of the best member's schedule");
    }
    let explored = record.generations.iter().flat_map(|g| &g.members).any(|m| !m.state.schedule.is_empty());
    assert!(explored, "some member explored");
    // The report: the best member and its replay, the lineage, every member of every generation.
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(page.contains("Population-Based Training") && page.contains("id=\"pbt-lineage\""));
    let copies = record.generations.iter().flat_map(|g| &g.members).filter(|m| m.parent.is_some()).count();
    let marks =
        page.match_indices("<b>← m").filter(|(i, m)| page[i + m.len()..].starts_with(|c: char| c.is_ascii_digit()));
    assert_eq!(marks.count(), copies, "each copy marked in the lineage");
    let csv = std::fs::read_to_string(out.join("summary/search.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3 * 4, "a row per member and generation");

    // Killed once the first generation is decided, started again: the same decisions and bytes.
    killed_after_its_first_decision("pbt.yaml", "again", dir.path());
    let again = dir.path().join("again");
    assert!(self::record(&again).chosen.is_empty(), "killed mid-search");
    let o = rlsweep(&["sweep", "pbt.yaml", "--jobs", "1", "--out", "again"], dir.path());
    assert!(o.status.success(), "{}", text(&o));
    let b = self::record(&again);
    assert_eq!((&record.generations, &record.chosen), (&b.generations, &b.chosen), "the same decisions");
    assert_eq!(record.budget.tuning_episodes, b.budget.tuning_episodes);
    assert_eq!(csvs(&out), csvs(&again), "the same runs, byte for byte");
}
