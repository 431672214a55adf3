//! The sine and cosine of several angles at once, lane by lane: each lane
//! gets exactly [`super::sin_cos`]'s bits.
//!
//! Every lane runs the same operations: the reductions of every range a lane
//! falls in (below 0.855, up to 2.426, up to about 10^8), the remainder's
//! series and its table part, each computed only when some lane needs it;
//! then each lane keeps the values of its own range. A value a lane keeps is
//! computed by the same operations in the same order as the scalar code, so
//! its bits are the scalar bits. Angles beyond 10^8, infinite or NaN (which
//! the game never reaches) go lane by lane through the scalar code.

use super::fma::FusedMulAdd;
use super::tables::*;
use super::{sin_cos_with, LARGE, MEDIUM, ROW_ROUNDER, SERIES_ONLY, SMALL};
use super::{COS_TINY, SIN_TINY, TO_INTEGER};
use crate::lanes::{Lanes, Mask};

/// `a * b + c` lane by lane, rounded once.
#[inline(always)]
fn fma<F: FusedMulAdd, const L: usize>(a: Lanes<L>, b: Lanes<L>, c: Lanes<L>) -> Lanes<L> {
    let mut out = [0.0; L];
    for (((o, a), b), c) in out.iter_mut().zip(a.0).zip(b.0).zip(c.0) {
        *o = F::fma(a, b, c);
    }
    Lanes(out)
}

#[inline(always)]
fn splat<const L: usize>(v: f64) -> Lanes<L> {
    Lanes::splat(v)
}

/// `|a|` with the sign of `s`, lane by lane.
#[inline(always)]
fn copysign<const L: usize>(a: Lanes<L>, s: Lanes<L>) -> Lanes<L> {
    let mut out = a.0;
    for (o, s) in out.iter_mut().zip(s.0) {
        *o = o.copysign(s);
    }
    Lanes(out)
}

/// The table row of each lane's `rounded = ROW_ROUNDER + |r|`.
#[inline(always)]
fn rows<const L: usize>(rounded: Lanes<L>) -> [Lanes<L>; 4] {
    let mut out = [[0.0; L]; 4];
    for i in 0..L {
        // A lane whose value it will not keep may point anywhere: clamped.
        let k = (rounded.0[i].to_bits() as u32 as usize).min(SIN_COS_128THS.len() - 1);
        let r = &SIN_COS_128THS[k];
        for (o, &bits) in out.iter_mut().zip(r) {
            o[i] = f64::from_bits(bits);
        }
    }
    out.map(Lanes)
}

/// `super::series_sin`, lane by lane.
#[inline(always)]
fn series_sin<F: FusedMulAdd, const L: usize>(a: Lanes<L>, da: Lanes<L>) -> Lanes<L> {
    let xx = a * a;
    let p = fma::<F, L>(xx, splat(S5), splat(S4));
    let p = fma::<F, L>(p, xx, splat(S3));
    let p = fma::<F, L>(p, xx, splat(S2));
    let p = fma::<F, L>(p, xx, splat(S1));
    let t = fma::<F, L>(xx, fma::<F, L>(p, a, -(da * 0.5)), da);
    a + t
}

/// `super::rem_sin` lane by lane (the series below 0.126, else the table),
/// with the table rows of `ROW_ROUNDER + |a|` already read.
#[inline(always)]
fn rem_sin<F: FusedMulAdd, const L: usize>(
    a: Lanes<L>,
    da: Lanes<L>,
    row: [Lanes<L>; 4],
) -> Lanes<L> {
    let aa = a.abs();
    let series = aa.lt(splat(SERIES_ONLY));
    let mut out = splat(0.0);
    if series.any() {
        out = series_sin::<F, L>(a, da);
    }
    if (!series).any() {
        let d = a.le(splat(0.0)).select(-da, da);
        let u = aa + ROW_ROUNDER;
        let r = aa - (u - ROW_ROUNDER);
        let [sn, ssn, cs, ccs] = row;
        let xx = r * r;
        let s = r + fma::<F, L>(r * xx, fma::<F, L>(xx, splat(SN5), splat(SN3)), d);
        let c = fma::<F, L>(
            r,
            d,
            xx * fma::<F, L>(xx, fma::<F, L>(xx, splat(CS6), splat(CS4)), splat(CS2)),
        );
        let cor = fma::<F, L>(s, cs, fma::<F, L>(-c, sn, fma::<F, L>(s, ccs, ssn)));
        out = series.select(out, copysign(sn + cor, a));
    }
    out
}

/// `super::rem_cos`, lane by lane, with the table rows of
/// `ROW_ROUNDER + |a|` already read.
#[inline(always)]
fn rem_cos<F: FusedMulAdd, const L: usize>(
    a: Lanes<L>,
    da: Lanes<L>,
    row: [Lanes<L>; 4],
) -> Lanes<L> {
    let d = a.lt(splat(0.0)).select(-da, da);
    let aa = a.abs();
    let u = aa + ROW_ROUNDER;
    let r = aa - (u - ROW_ROUNDER) + d;
    let [sn, ssn, cs, ccs] = row;
    let xx = r * r;
    let s = fma::<F, L>(r * xx, fma::<F, L>(xx, splat(SN5), splat(SN3)), r);
    let c = xx * fma::<F, L>(xx, fma::<F, L>(xx, splat(CS6), splat(CS4)), splat(CS2));
    let cor = fma::<F, L>(-s, sn, fma::<F, L>(-c, cs, fma::<F, L>(-s, ssn, ccs)));
    cs + cor
}

/// `super::reduce_medium`, lane by lane: the remainder and the quadrant's
/// two bits as masks (odd, and the half turn).
#[inline(always)]
fn reduce_medium<F: FusedMulAdd, const L: usize>(
    x: Lanes<L>,
) -> (Lanes<L>, Lanes<L>, Mask<L>, Mask<L>) {
    let t = fma::<F, L>(x, splat(HPINV), splat(TO_INTEGER));
    let xn = t - TO_INTEGER;
    let mut odd = [false; L];
    let mut half = [false; L];
    for i in 0..L {
        let n = (t.0[i].to_bits() as u32) & 3;
        odd[i] = n & 1 != 0;
        half[i] = n & 2 != 0;
    }
    let nxn = -xn;
    let y = fma::<F, L>(nxn, splat(MP2), fma::<F, L>(nxn, splat(MP1), x));
    let t2 = fma::<F, L>(nxn, splat(PP3), y);
    let db = fma::<F, L>(nxn, splat(PP3), y - t2);
    let b = fma::<F, L>(nxn, splat(PP4), t2);
    let db = db + fma::<F, L>(nxn, splat(PP4), t2 - b);
    (b, db, Mask::from_bools(odd), Mask::from_bools(half))
}

/// `(sin x, cos x)` of every lane, with the fused multiply-add `F`.
#[inline(always)]
pub(crate) fn sin_cos_lanes<F: FusedMulAdd, const L: usize>(x: Lanes<L>) -> (Lanes<L>, Lanes<L>) {
    let ax = x.abs();
    // |x| below a bound on its high word is |x| below that bound's value (a
    // NaN is below none, so it takes the scalar code with the large angles).
    let below = |word: u32| ax.lt(splat(f64::from_bits(u64::from(word) << 32)));
    if L == 1 || (!below(LARGE)).any() {
        let (mut s, mut c) = ([0.0; L], [0.0; L]);
        for i in 0..L {
            (s[i], c[i]) = sin_cos_with::<F>(x.0[i]);
        }
        return (Lanes(s), Lanes(c));
    }
    let small = below(SMALL);
    let medium = !small & below(MEDIUM);
    let beyond = !(small | medium);
    let zero = splat(0.0);
    // The sine-type remainder (a, da) and the cosine-type one (ac, dac) of
    // every lane: below 0.855 the angle itself; up to 2.426, pi/2 - |x|
    // (renormalised for the sine type); beyond, x less its multiple of pi/2.
    let (mut a, mut da) = (x, zero);
    let (mut ac, mut dac) = (x, zero);
    if medium.any() {
        let y = splat(HP0) - x.abs();
        let ma = y + HP1;
        let mda = (y - ma) + HP1;
        a = medium.select(ma, a);
        da = medium.select(mda, da);
        ac = medium.select(y, ac);
        dac = medium.select(splat(HP1), dac);
    }
    let (mut odd, mut half) = (Mask::splat(false), Mask::splat(false));
    if beyond.any() {
        let (b, db, o, h) = reduce_medium::<F, L>(x);
        a = beyond.select(b, a);
        da = beyond.select(db, da);
        ac = beyond.select(b, ac);
        dac = beyond.select(db, dac);
        odd = beyond & o;
        half = beyond & h;
    }
    // One table row serves both remainders where they fall in the same row
    // (always below 0.855 and beyond 2.426, where they are one remainder).
    let u_sin = a.abs() + ROW_ROUNDER;
    let u_cos = ac.abs() + ROW_ROUNDER;
    let row_cos = rows(u_cos);
    let same_row = (0..L).all(|i| u_sin.0[i].to_bits() as u32 == u_cos.0[i].to_bits() as u32);
    let row_sin = if same_row { row_cos } else { rows(u_sin) };
    let s = rem_sin::<F, L>(a, da, row_sin);
    let c = rem_cos::<F, L>(ac, dac, row_cos);
    // Below 0.855: (s, c), tiny angles answering themselves.
    let sin_tiny = below(SIN_TINY);
    let cos_tiny = below(COS_TINY);
    let mut sin = sin_tiny.select(x, s);
    let mut cos = cos_tiny.select(splat(1.0), c);
    // Up to 2.426: the sine is the cosine type's value, signed as x; the
    // cosine the sine type's.
    sin = medium.select(copysign(c, x), sin);
    cos = medium.select(s, cos);
    // Beyond: the quadrant turns (s, c) into (c, -s), and the half turn
    // negates both.
    sin = odd.select(c, sin);
    cos = odd.select(-s, cos);
    sin = half.select(-sin, sin);
    cos = half.select(-cos, cos);
    (sin, cos)
}

#[cfg(test)]
mod tests {
    use super::super::fma::{Hardware, Software};
    use super::*;

    /// A small deterministic generator (splitmix64).
    fn mix(state: &mut u64) -> u64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Angles of every range the lanes handle and their boundaries: uniform
    /// over the game's range and wider, near each range bound and table
    /// row, tiny ones, zeros, and values beyond 10^8, infinite and NaN.
    fn angles(n: usize) -> Vec<f64> {
        let mut st = 22u64;
        let mut out = vec![0.0, -0.0, f64::INFINITY, f64::NAN, 1e9, -3e8, 1e300];
        let bounds = [
            f64::from_bits((u64::from(SIN_TINY)) << 32),
            f64::from_bits((u64::from(COS_TINY)) << 32),
            f64::from_bits((u64::from(SMALL)) << 32),
            f64::from_bits((u64::from(MEDIUM)) << 32),
            f64::from_bits((u64::from(LARGE)) << 32),
            SERIES_ONLY,
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::PI,
            std::f64::consts::FRAC_PI_4,
        ];
        for b in bounds {
            for d in -40i64..=40 {
                let v = f64::from_bits((b.to_bits() as i64 + d) as u64);
                out.extend([v, -v]);
            }
        }
        for j in 0..110 {
            let v = j as f64 / 128.0;
            for d in -3i64..=3 {
                let w = f64::from_bits((v.to_bits() as i64 + d) as u64);
                out.extend([
                    w,
                    -w,
                    std::f64::consts::FRAC_PI_2 - w,
                    std::f64::consts::PI + w,
                ]);
            }
        }
        while out.len() < n {
            let r = mix(&mut st);
            let u = (r >> 11) as f64 / (1u64 << 53) as f64;
            let v = match r & 3 {
                0 => -40.0 + 80.0 * u,
                1 => -3.0 + 6.0 * u,
                2 => (u - 0.5) * 2e3,
                _ => f64::from_bits(r >> 2) * if r & 4 != 0 { -1.0 } else { 1.0 },
            };
            out.push(if v.is_finite() { v } else { u });
        }
        out
    }

    fn check<F: FusedMulAdd, const L: usize>(xs: &[f64]) {
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        for chunk in xs.chunks_exact(L) {
            let x: [f64; L] = chunk.try_into().unwrap();
            let (s, c) = sin_cos_lanes::<F, L>(Lanes(x));
            for i in 0..L {
                let (es, ec) = sin_cos_with::<F>(x[i]);
                assert!(same(s.0[i], es), "sin({:e}) in lanes {:?}", x[i], x);
                assert!(same(c.0[i], ec), "cos({:e}) in lanes {:?}", x[i], x);
            }
        }
    }

    #[test]
    fn every_lane_equals_the_scalar_sine_and_cosine() {
        let mut xs = angles(2_000_000);
        // Neighbours of every kind in one group of lanes, in many orders.
        check::<Hardware, 4>(&xs);
        check::<Hardware, 8>(&xs);
        check::<Hardware, 16>(&xs);
        check::<Hardware, 2>(&xs);
        xs.reverse();
        check::<Hardware, 4>(&xs[1..]);
        let few: Vec<f64> = xs.iter().step_by(40).copied().collect();
        check::<Software, 4>(&few);
    }
}
