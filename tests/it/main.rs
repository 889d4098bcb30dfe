//! rlsweep's integration tests, one module per area, in one binary (so
//! libtorch is linked once). Run one area with a filter:
//! `cargo test --workspace --release --test it sweep::`.

mod common;

mod allocations;
mod check;
mod cli;
mod cluster;
mod continuation;
mod envs;
mod fuzz_sweep;
mod learn;
mod pbt;
mod program;
mod render;
mod replay;
mod report;
mod report_browser;
mod resume;
mod robust_stats;
mod runtime;
mod search;
mod sweep;
mod tensorboard;
mod train;
