//! Exact continuation: a run promoted to a longer budget trains on from the
//! last checkpoint of its shorter self instead of from scratch.
//!
//! Nothing of a built-in run's first E episodes depends on how many episodes
//! it has in all (the ε schedule, the β schedule and the test phases have
//! their own lengths), so the checkpoint a run of E episodes writes after its
//! last one ([`crate::train::Control::checkpoint_last`]) is the state a run of
//! E' > E episodes of the same configuration has after episode E, and the
//! longer run continued from it writes the bytes it writes from scratch.
//! The same holds when the longer run's schedule adds stages from episode E
//! on ([`crate::spec::Stage`]): Population-Based Training's exploited and
//! perturbed member is its parent continued with new settings.

use crate::checkpoint::{self, Corrupt};
use crate::spec::{self, RunSpec};

/// The checkpoint `bytes`, written by run `from` after its last episode,
/// addressed to run `to`, so that `to` continues from it: `to` must be `from`
/// with as many episodes or more (and any checkpoint interval), its schedule
/// `from`'s with stages after `from`'s last episode added, and the checkpoint
/// `from`'s own, at its last episode, of this trajectory version.
pub fn continuation(bytes: &[u8], from: &RunSpec, to: &RunSpec) -> Result<Vec<u8>, Corrupt> {
    if from.program.is_some() || to.program.is_some() {
        return Err(Corrupt("a program run restarts: rlsweep cannot continue the user's own program".into()));
    }
    let before_end = to.schedule.iter().filter(|stage| stage.after < from.episodes).cloned().collect();
    let same =
        RunSpec { episodes: from.episodes, checkpoint: from.checkpoint.clone(), schedule: before_end, ..to.clone() };
    if same != *from {
        return Err(Corrupt(
            "the runs differ in more than their number of episodes and the stages of the longer one's schedule after              the shorter one's end"
                .into(),
        ));
    }
    if to.episodes < from.episodes {
        return Err(Corrupt(format!("a run of {} episodes cannot continue one of {}", to.episodes, from.episodes)));
    }
    let (header, _) = checkpoint::decode(bytes)?;
    let want = spec::run_id(from);
    if header.run_id != want || header.episode != from.episodes || header.trajectory != spec::TRAJECTORY_VERSION {
        return Err(Corrupt(format!(
            "it is of run {} at episode {} (trajectory version {}), not of run {want} at its last episode {} \
             (trajectory version {})",
            header.run_id,
            header.episode,
            header.trajectory,
            from.episodes,
            spec::TRAJECTORY_VERSION
        )));
    }
    checkpoint::readdress(bytes, &spec::run_id(to))
}
