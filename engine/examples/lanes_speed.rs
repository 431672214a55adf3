//! The profiling workload of `profile_rollout` played alone or in lock-step
//! lanes, on one thread: `cargo run --release --example lanes_speed --
//! [lanes] [runs]` plays it once with that lane width (1: the scalar path;
//! for callgrind), `... -- time [runs]` times every lane width in turn.

use std::time::Instant;
use totter_engine::lockstep::LANE_WIDTHS;
use totter_engine::rollout::{run_many_in_lanes, Batch};

mod common;
use common::workload;

fn play(schedules: &[Vec<u8>], lanes: usize) -> u64 {
    let refs: Vec<&[u8]> = schedules.iter().map(|s| &s[..]).collect();
    let batch = Batch {
        max_updates: 1350,
        looped: true,
        pre_click: &[0],
    };
    run_many_in_lanes(&refs, &batch, 1, None, None, lanes)
        .iter()
        .map(|r| u64::from(r.updates))
        .sum()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let runs = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(40);
    let schedules = workload(runs);
    if args.first().map(String::as_str) == Some("time") {
        for round in 0..3 {
            let mut line = format!("round {round}:");
            let mut scalar = 0.0;
            for &lanes in &LANE_WIDTHS {
                let t = Instant::now();
                let u = play(&schedules, lanes);
                let rate = u as f64 / t.elapsed().as_secs_f64();
                if lanes == 1 {
                    scalar = rate;
                }
                line += &format!("  {lanes} lanes {rate:.0}/s ({:.2}x)", rate / scalar);
            }
            println!("{line}");
        }
        return;
    }
    let lanes = args.first().and_then(|s| s.parse().ok()).unwrap_or(1);
    println!("{} updates", play(&schedules, lanes));
}
