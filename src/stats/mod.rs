//! Statistics of stored runs: robust aggregates of final returns.
pub mod robust;
