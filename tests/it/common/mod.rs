//! Helpers shared by the integration tests: synthetic sweep folders (from
//! `rlsweep-testkit`, which the benchmarks use too) and a TFRecord codec.

pub mod tfrecord;

pub use rlsweep_testkit::*;
