//! A fixed workload for profiling the engine (e.g. under callgrind):
//! `cargo run --release --example profile_rollout -- [runs]`.

use totter_engine::rollout::run_one;

mod common;
use common::workload;

fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let total: u64 = workload(runs)
        .iter()
        .map(|schedule| u64::from(run_one(schedule, 1350, true, 0, None).updates))
        .sum();
    println!("{total} updates");
}
