//! What the joint and the contact solvers share within one step: the step's
//! timing, the slop tolerances, and the borrow of a constraint's two bodies.
//! It sits below both solvers so that neither imports the other.

/// Penetration the position solvers leave uncorrected (world units): it keeps
/// resting contacts touching from one step to the next.
pub const LINEAR_SLOP: f64 = 0.005;
/// Angular error the joint limits leave uncorrected (radians).
pub const ANGULAR_SLOP: f64 = 2.0 / 180.0 * std::f64::consts::PI;

/// The timing of one step, handed to every solver.
pub(crate) struct StepInfo {
    pub(crate) dt: f64,
    pub(crate) inv_dt: f64,
    /// `dt` of this step over `dt` of the last: scales warm-start impulses.
    pub(crate) dt_ratio: f64,
}

impl StepInfo {
    /// Whether two steps have the same timing, bit for bit.
    pub(crate) fn same_as(&self, o: &StepInfo) -> bool {
        self.dt.to_bits() == o.dt.to_bits()
            && self.inv_dt.to_bits() == o.inv_dt.to_bits()
            && self.dt_ratio.to_bits() == o.dt_ratio.to_bits()
    }
}

/// Both bodies of a constraint, mutably (`i != j`).
#[inline(always)]
pub(crate) fn pair_mut<T>(bodies: &mut [T], i: usize, j: usize) -> (&mut T, &mut T) {
    assert!(i != j);
    if i < j {
        let (lo, hi) = bodies.split_at_mut(j);
        (&mut lo[i], &mut hi[0])
    } else {
        let (lo, hi) = bodies.split_at_mut(i);
        (&mut hi[0], &mut lo[j])
    }
}
