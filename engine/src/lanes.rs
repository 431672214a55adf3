//! Several games' numbers side by side: one lane per game, every operation
//! applied to every lane. Each lane's result is the plain IEEE operation on
//! that lane's operands (addition, multiplication, division and square roots
//! are exactly rounded, lane by lane, by any instruction set), so a lane
//! holds the same bits as the scalar code computing the same thing alone.
//! Branches become masks: both sides are computed and each lane keeps its
//! own.

use std::ops::{Add, AddAssign, BitAnd, BitOr, Div, Mul, MulAssign, Neg, Not, Sub, SubAssign};

/// `L` float64 values, one per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lanes<const L: usize>(pub [f64; L]);

/// A truth value per lane, held as all 64 bits set or clear (the form vector
/// comparisons give and blends take).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mask<const L: usize>(pub [u64; L]);

impl<const L: usize> Default for Lanes<L> {
    #[inline(always)]
    fn default() -> Self {
        Lanes([0.0; L])
    }
}

impl<const L: usize> Default for Mask<L> {
    #[inline(always)]
    fn default() -> Self {
        Mask([0; L])
    }
}

impl<const L: usize> Lanes<L> {
    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        Lanes([v; L])
    }

    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut out = self.0;
        for v in out.iter_mut() {
            *v = f(*v);
        }
        Lanes(out)
    }

    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut out = self.0;
        for (v, w) in out.iter_mut().zip(o.0) {
            *v = f(*v, w);
        }
        Lanes(out)
    }

    #[inline(always)]
    fn compare(self, o: Self, f: impl Fn(f64, f64) -> bool) -> Mask<L> {
        let mut out = [0u64; L];
        for ((m, v), w) in out.iter_mut().zip(self.0).zip(o.0) {
            *m = if f(v, w) { u64::MAX } else { 0 };
        }
        Mask(out)
    }

    #[inline(always)]
    pub fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }

    #[inline(always)]
    pub fn abs(self) -> Self {
        self.map(f64::abs)
    }

    #[inline(always)]
    pub fn lt(self, o: Self) -> Mask<L> {
        self.compare(o, |a, b| a < b)
    }

    #[inline(always)]
    pub fn le(self, o: Self) -> Mask<L> {
        self.compare(o, |a, b| a <= b)
    }

    #[inline(always)]
    pub fn gt(self, o: Self) -> Mask<L> {
        self.compare(o, |a, b| a > b)
    }

    #[inline(always)]
    pub fn ge(self, o: Self) -> Mask<L> {
        self.compare(o, |a, b| a >= b)
    }

    #[inline(always)]
    pub fn ne(self, o: Self) -> Mask<L> {
        self.compare(o, |a, b| a != b)
    }

    /// The game's `a < b ? a : b`, lane by lane.
    #[inline(always)]
    pub fn game_min(self, o: Self) -> Self {
        self.lt(o).select(self, o)
    }

    /// The game's `a > b ? a : b`, lane by lane.
    #[inline(always)]
    pub fn game_max(self, o: Self) -> Self {
        self.gt(o).select(self, o)
    }

    /// Clamped to `[lo, hi]`, tested below then above (as `math::clamp`).
    #[inline(always)]
    pub fn clamp(self, lo: Self, hi: Self) -> Self {
        self.lt(lo).select(lo, self.gt(hi).select(hi, self))
    }
}

impl<const L: usize> Mask<L> {
    #[inline(always)]
    pub fn splat(v: bool) -> Self {
        Mask([if v { u64::MAX } else { 0 }; L])
    }

    /// The mask of one truth value per lane.
    #[inline(always)]
    pub fn from_bools(v: [bool; L]) -> Self {
        Mask(v.map(|b| if b { u64::MAX } else { 0 }))
    }

    /// Whether the mask holds in lane `i`.
    #[inline(always)]
    pub fn get(self, i: usize) -> bool {
        self.0[i] != 0
    }

    /// Sets lane `i`.
    #[inline(always)]
    pub fn set(&mut self, i: usize, v: bool) {
        self.0[i] = if v { u64::MAX } else { 0 };
    }

    /// Lane by lane, `a` where the mask holds and `b` elsewhere (the bits of
    /// one or the other, unchanged).
    #[inline(always)]
    pub fn select(self, a: Lanes<L>, b: Lanes<L>) -> Lanes<L> {
        let mut out = [0.0; L];
        for (((o, m), x), y) in out.iter_mut().zip(self.0).zip(a.0).zip(b.0) {
            *o = f64::from_bits((x.to_bits() & m) | (y.to_bits() & !m));
        }
        Lanes(out)
    }

    /// Lane by lane `f` of the two masks' lanes.
    #[inline(always)]
    fn zip(mut self, o: Self, f: impl Fn(u64, u64) -> u64) -> Self {
        for (m, n) in self.0.iter_mut().zip(o.0) {
            *m = f(*m, n);
        }
        self
    }

    /// Whether the mask holds in any lane.
    #[inline(always)]
    pub fn any(self) -> bool {
        self.0.iter().fold(0, |acc, &m| acc | m) != 0
    }
}

/// An operator lane by lane: between two values of `$ty` (`Lanes` or `Mask`, through
/// their `zip`); without `$ty`, for `Lanes`, also between lanes and a number.
macro_rules! lanewise {
    ($ty:ident, $trait:ident, $method:ident, $op:tt) => {
        impl<const L: usize> $trait for $ty<L> {
            type Output = $ty<L>;
            #[inline(always)]
            fn $method(self, o: $ty<L>) -> $ty<L> {
                self.zip(o, |a, b| a $op b)
            }
        }
    };
    ($trait:ident, $method:ident, $op:tt) => {
        lanewise!(Lanes, $trait, $method, $op);
        impl<const L: usize> $trait<f64> for Lanes<L> {
            type Output = Lanes<L>;
            #[inline(always)]
            fn $method(self, o: f64) -> Lanes<L> {
                self.map(|a| a $op o)
            }
        }
        impl<const L: usize> $trait<Lanes<L>> for f64 {
            type Output = Lanes<L>;
            #[inline(always)]
            fn $method(self, o: Lanes<L>) -> Lanes<L> {
                o.map(|b| self $op b)
            }
        }
    };
}

lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);
lanewise!(Mask, BitAnd, bitand, &);
lanewise!(Mask, BitOr, bitor, |);

impl<const L: usize> Neg for Lanes<L> {
    type Output = Lanes<L>;
    #[inline(always)]
    fn neg(self) -> Lanes<L> {
        self.map(|a| -a)
    }
}

impl<const L: usize> AddAssign for Lanes<L> {
    #[inline(always)]
    fn add_assign(&mut self, o: Lanes<L>) {
        *self = *self + o;
    }
}

impl<const L: usize> SubAssign for Lanes<L> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Lanes<L>) {
        *self = *self - o;
    }
}

impl<const L: usize> MulAssign for Lanes<L> {
    #[inline(always)]
    fn mul_assign(&mut self, o: Lanes<L>) {
        *self = *self * o;
    }
}

impl<const L: usize> Not for Mask<L> {
    type Output = Mask<L>;
    #[inline(always)]
    fn not(self) -> Mask<L> {
        let mut out = self.0;
        for m in out.iter_mut() {
            *m = !*m;
        }
        Mask(out)
    }
}
