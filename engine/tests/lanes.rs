//! Games stepped in lock-step (`Game::update_lanes`, and the batch paths
//! that use it) equal the same games stepped alone, to the bit, whatever
//! their neighbours do: games that fall, that touch the hurdle, that finish
//! (and pause), that end at different updates, and lanes left empty.

use std::sync::Mutex;
use totter_engine::continuation::{continue_many_in_lanes, Row};
use totter_engine::lockstep::LANE_WIDTHS;
use totter_engine::prefix::{PrefixCache, PrefixCacheConfig};
use totter_engine::qwop::Game;
use totter_engine::rollout::{run_many, run_many_in_lanes, Batch};
use totter_engine::run::{spawn_game, spawn_game_after, RunResult};
use totter_engine::snapshot;

/// A deterministic Bitmask-like gait: letter k held for 5 or 4 updates.
fn gait(seed: u64, n: usize) -> Vec<u8> {
    let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let letters: Vec<u8> = (0..20 + next() % 21).map(|_| (next() % 16) as u8).collect();
    (0..n)
        .map(|k| letters[(2 * k / 9) % letters.len()])
        .collect()
}

/// The masks of `tests/data/finishing-run.json`: a run that clears the
/// hurdle (touching it) and finishes 100 m.
fn finishing_run() -> Vec<u8> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/data/finishing-run.json"
    );
    let text = std::fs::read_to_string(path).expect("the finishing run is in tests/data");
    let at = text.find("\"schedule\"").expect("the file has a schedule");
    let open = at + text[at..].find('[').expect("a list");
    let close = open + text[open..].find(']').expect("a closed list");
    text[open + 1..close]
        .split(',')
        .map(|v| v.trim().parse().expect("a mask"))
        .collect()
}

/// Schedules of every kind: the finishing run; it with its keys changed
/// from some update on (most of them fall at or after the hurdle); random
/// gaits (which mostly fall early); a gait that stands; no keys at all.
fn schedules() -> Vec<Vec<u8>> {
    let fin = finishing_run();
    let mut out = vec![fin.clone()];
    for (i, cut) in [900usize, 1200, 1300, 1400, 1500, 1650, 1800]
        .iter()
        .enumerate()
    {
        let cut = (*cut).min(fin.len() - 1);
        let mut s = fin[..cut].to_vec();
        s.extend(gait(50 + i as u64, fin.len() - cut));
        out.push(s);
    }
    for i in 0..10 {
        out.push(gait(i, 600));
    }
    out.push(
        (0..700)
            .map(|k| if (k / 6) % 2 == 0 { 9 } else { 6 })
            .collect(),
    );
    out.push(vec![0; 300]);
    out
}

fn assert_same(a: &Game, b: &Game, what: &str) {
    assert_eq!(
        snapshot::to_bytes(a),
        snapshot::to_bytes(b),
        "{what}: states differ"
    );
}

fn same_result(a: &RunResult, b: &RunResult) -> bool {
    a.outcome == b.outcome
        && a.updates == b.updates
        && a.distance.to_bits() == b.distance.to_bits()
        && a.game_seconds.to_bits() == b.game_seconds.to_bits()
}

/// Steps `L` games in lock-step for `n` updates, lane `i` empty (`None`) on
/// the updates where `empty(i, u)`, against each game stepped alone; every
/// update's state must be equal.
fn lock_step_against_alone<const L: usize>(
    starts: Vec<Game>,
    keys: &[Vec<u8>],
    n: usize,
    empty: impl Fn(usize, usize) -> bool,
) {
    let mut alone = starts.clone();
    let mut lanes = starts;
    for u in 0..n {
        let masks: [u8; L] = std::array::from_fn(|i| keys[i][u % keys[i].len()]);
        let mut refs: [Option<&mut Game>; L] = std::array::from_fn(|_| None);
        for (i, (r, g)) in refs.iter_mut().zip(lanes.iter_mut()).enumerate() {
            if !empty(i, u) {
                *r = Some(g);
            }
        }
        let reports = Game::update_lanes(&mut refs, masks);
        for (i, g) in alone.iter_mut().enumerate() {
            if !empty(i, u) {
                let r = g.update(masks[i]);
                assert_eq!(r.ended_now, reports[i].ended_now, "lane {i} update {u}");
                assert_eq!(g.state(), lanes[i].state(), "lane {i} update {u}");
            }
        }
    }
    for i in 0..L {
        assert_same(&alone[i], &lanes[i], &format!("lane {i}"));
    }
}

#[test]
fn lock_step_equals_alone_for_random_gaits() {
    for group in 0..6u64 {
        let keys: Vec<Vec<u8>> = (0..4).map(|i| gait(group * 4 + i, 700)).collect();
        let starts = (0..4).map(|_| spawn_game()).collect();
        lock_step_against_alone::<4>(starts, &keys, 700, |_, _| false);
    }
}

#[test]
fn lock_step_equals_alone_through_the_hurdle_and_the_finish() {
    // Eight lanes: the finishing run, its variants that touch the hurdle and
    // fall, and gaits that fall early and go on being stepped after their end.
    let all = schedules();
    let keys: Vec<Vec<u8>> = all[..8].to_vec();
    let n = keys[0].len() + 30;
    let starts = (0..8).map(|_| spawn_game()).collect();
    lock_step_against_alone::<8>(starts, &keys, n, |_, _| false);
    // What the test covers: the finish, and the hurdle knocked by others.
    let played: Vec<Game> = keys
        .iter()
        .map(|k| {
            let mut g = spawn_game();
            k.iter().take(n).for_each(|&m| {
                g.update(m);
            });
            g
        })
        .collect();
    assert!(played[0].finished);
    let spawn = spawn_game();
    assert_eq!(spawn.world.bodies[spawn.layout.hurdle_top].a, 0.0);
    let moved = played
        .iter()
        .filter(|g| g.world.bodies[g.layout.hurdle_top].a != 0.0)
        .count();
    assert!(moved >= 3, "only {moved} games move the hurdle");
    assert!(played.iter().filter(|g| g.fallen).count() >= 3);
}

#[test]
fn lock_step_equals_alone_when_lanes_start_from_different_states_or_sit_out() {
    // Lanes at different points of their games (one fallen, one just
    // spawned, two mid-run), some of them sitting out some updates.
    let starts: Vec<Game> = (0..8u64)
        .map(|i| {
            // Some clicked late.
            let mut g = spawn_game_after([0, 5, 0, 1][i as usize % 4]);
            for &m in gait(100 + i, 40 * i as usize).iter() {
                g.update(m);
            }
            g
        })
        .collect();
    let keys: Vec<Vec<u8>> = (0..8).map(|i| gait(200 + i, 400)).collect();
    lock_step_against_alone::<8>(starts.clone(), &keys, 400, |_, _| false);
    lock_step_against_alone::<8>(starts.clone(), &keys, 400, |i, u| (u / 7 + i) % 3 == 0);
    lock_step_against_alone::<2>(starts[..2].to_vec(), &keys, 400, |i, u| i == 1 && u > 200);
}

#[test]
fn continuing_in_lanes_equals_continuing_alone() {
    // Starts at several points of several games; rows of every length
    // (none, short, past their game's end), more rows than one chunk.
    let all = schedules();
    let starts: Vec<Game> = all
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let mut g = spawn_game();
            for &m in &s[..(i * 97) % s.len().min(1400)] {
                if g.ended {
                    break;
                }
                g.update(m);
            }
            g
        })
        .collect();
    let tails: Vec<Vec<u8>> = (0..90u64)
        .map(|i| {
            let mut t = all[i as usize % all.len()].clone();
            let len = t.len();
            t.rotate_left((i as usize * 131) % len);
            t.truncate([0, 1, 7, 60, 250, 2000][i as usize % 6]);
            if i % 4 == 1 {
                t = gait(300 + i, t.len());
            }
            t
        })
        .collect();
    let rows: Vec<Row> = tails
        .iter()
        .enumerate()
        .map(|(i, k)| Row {
            start: (i * 7) % starts.len(),
            keys: k,
        })
        .collect();
    let mut f_alone = vec![0.0; rows.len() * 72];
    let alone = continue_many_in_lanes(&starts, &rows, 1, true, Some(&mut f_alone), 1);
    for &lanes in &LANE_WIDTHS {
        for threads in [1, 2] {
            let mut f = vec![0.0; rows.len() * 72];
            let got = continue_many_in_lanes(&starts, &rows, threads, true, Some(&mut f), lanes);
            assert_eq!(got.len(), alone.len());
            for (i, (a, b)) in alone.iter().zip(&got).enumerate() {
                assert_eq!(a.0, b.0, "row {i}, {lanes} lanes, {threads} threads");
                assert_same(
                    a.1.as_ref().unwrap(),
                    b.1.as_ref().unwrap(),
                    &format!("row {i}"),
                );
            }
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&f_alone), bits(&f), "{lanes} lanes, {threads} threads");
        }
    }
}

#[test]
fn rollout_in_lanes_equals_rollout_alone_with_and_without_trace_or_cache() {
    let all = schedules();
    let mut many: Vec<Vec<u8>> = Vec::new();
    for rep in 0..3 {
        many.extend(all.iter().cloned());
        // Repeats and shared starts, so that a cache has snapshots to give.
        many.extend(all.iter().map(|s| {
            let mut s = s.clone();
            let cut = s.len() * (rep + 1) / 5;
            s[cut..].iter_mut().for_each(|m| *m = 15 - *m);
            s
        }));
    }
    let refs: Vec<&[u8]> = many.iter().map(|s| &s[..]).collect();
    let n = 1900;
    // Some games clicked late (these play without the cache).
    let pre: Vec<u32> = (0..refs.len()).map(|i| [0, 0, 3, 0, 40][i % 5]).collect();
    let alone = run_many(&refs, n, false, &pre, 1, None, None);
    let config = PrefixCacheConfig {
        every: 10,
        horizon: 450,
        checkpoints: 200,
        final_max_updates: 900,
        finals: 20,
        outcomes: 500,
    };
    for &lanes in &LANE_WIDTHS {
        for threads in [1, 2] {
            for looped in [false, true] {
                let base = if looped {
                    run_many(&refs, n, true, &pre, 1, None, None)
                } else {
                    alone.clone()
                };
                let batch = Batch {
                    max_updates: n,
                    looped,
                    pre_click: &pre,
                };
                let got = run_many_in_lanes(&refs, &batch, threads, None, None, lanes);
                let cache = Mutex::new(PrefixCache::new(config));
                let cached = run_many_in_lanes(&refs, &batch, threads, None, Some(&cache), lanes);
                let again = run_many_in_lanes(&refs, &batch, threads, None, Some(&cache), lanes);
                for (i, a) in base.iter().enumerate() {
                    let what = format!("schedule {i}, {lanes} lanes, {threads} threads");
                    assert!(same_result(a, &got[i]), "{what}");
                    assert!(same_result(a, &cached[i]), "{what}, cached");
                    assert!(same_result(a, &again[i]), "{what}, cached again");
                }
            }
        }
    }
    // Traces, update by update.
    let few = &refs[..12];
    let m = 1500;
    let mut t_alone = vec![f64::NAN; few.len() * (m + 1) * 72];
    run_many(few, m, false, &pre[..12], 1, Some(&mut t_alone), None);
    let batch = Batch {
        max_updates: m,
        looped: false,
        pre_click: &pre[..12],
    };
    for &lanes in &LANE_WIDTHS {
        let mut t = vec![f64::NAN; few.len() * (m + 1) * 72];
        run_many_in_lanes(few, &batch, 2, Some(&mut t), None, lanes);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&t_alone), bits(&t), "{lanes} lanes");
    }
}

/// What a step keeps from the last one (the first island's members while
/// its touching contacts are the same, the lane layout, each thread's lane
/// buffers) changes nothing: games stepped on, alone and in four lanes, equal
/// copies of themselves made afresh before every update (a copy keeps none of
/// it) and stepped on a thread that has not stepped before, update by update,
/// with the same last island.
#[test]
fn what_a_step_keeps_from_the_last_changes_nothing() {
    let all = schedules();
    let picks = [0usize, 3, 8, 12, all.len() - 2];
    let keys: Vec<Vec<u8>> = picks.iter().map(|&k| all[k].clone()).collect();
    let n = 900;
    let mut kept: Vec<Game> = (0..keys.len()).map(|_| spawn_game()).collect();
    let mut kept_islands = 0usize;
    for u in 0..n {
        let masks: Vec<u8> = keys.iter().map(|k| k[u % k.len()]).collect();
        // Fresh: copies, stepped on a new thread (new lane buffers).
        let fresh: Vec<Game> = std::thread::scope(|s| {
            s.spawn(|| {
                let mut copies: Vec<Game> = kept.to_vec();
                let (four, rest) = copies.split_at_mut(4);
                let mut refs: [Option<&mut Game>; 4] = std::array::from_fn(|_| None);
                for (r, g) in refs.iter_mut().zip(four.iter_mut()) {
                    *r = Some(g);
                }
                Game::update_lanes(&mut refs, std::array::from_fn(|i| masks[i]));
                rest[0].update(masks[4]);
                copies
            })
            .join()
            .expect("the fresh steps run")
        });
        let before: Vec<Vec<usize>> = kept
            .iter()
            .map(|g| g.world.last_island().1.to_vec())
            .collect();
        {
            let (four, rest) = kept.split_at_mut(4);
            let mut refs: [Option<&mut Game>; 4] = std::array::from_fn(|_| None);
            for (r, g) in refs.iter_mut().zip(four.iter_mut()) {
                *r = Some(g);
            }
            Game::update_lanes(&mut refs, std::array::from_fn(|i| masks[i]));
            rest[0].update(masks[4]);
        }
        for (i, (k, f)) in kept.iter().zip(&fresh).enumerate() {
            assert_same(k, f, &format!("game {i} update {u}"));
            // A copy's last island is empty until it solves one (a game
            // whose bodies all sleep solves none).
            if !f.world.last_island().0.is_empty() {
                assert_eq!(
                    k.world.last_island(),
                    f.world.last_island(),
                    "game {i} update {u}: islands differ"
                );
            }
            let island = k.world.last_island().1;
            if u > 0 && !island.is_empty() && island == before[i].as_slice() {
                kept_islands += 1;
            }
        }
    }
    // The kept island must actually be used, or the test proves nothing.
    eprintln!("{kept_islands} steps kept their island's contacts");
    assert!(
        kept_islands > 200,
        "only {kept_islands} steps with touching contacts kept"
    );
}
