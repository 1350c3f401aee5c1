//! A feature set's validated summary ([`Extent`]): total mass, bounding box of channels and
//! times, time order. It bounds the largest cost of a problem (the solver's tolerance and
//! overflow check) and chooses the starting basis.
//!
//! It does not compare two sets. One pass over a set, no allocation, no panic: a NaN, an
//! infinity or a bad mass is an [`EmdError`].

use crate::error::EmdError;
use crate::motion::Feature;

/// One set's validated summary: total mass, bounding box of its channels and times, and
/// whether it is in time order (as features are). One pass ([`Extent::of`]).
///
/// A caller that compares the same sets many times (all pairs of a database) computes each
/// set's extent once and gives it to [`EmdSolver::start_known`]. An extent carries its set's
/// length and its first and last features: one that does not fit the set it is given with is
/// recomputed, so a stale extent costs a pass, not a wrong bound. (A set changed inside while
/// its length and ends stayed is the caller's error: its distance may then be wrong, but
/// nothing panics.)
///
/// The northwest-corner start suits a problem whose sets are both in time order and whose time
/// term weighs at least `TIME_SHARE` (0.25) of the largest channel span (lambda times the sets'
/// joint time span against it): the optimal flow is then close to the monotone one in time (the
/// soft Sakoe-Chiba band of docs/design.md), which the northwest corner is.
///
/// [`EmdSolver::start_known`]: super::EmdSolver::start_known
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extent {
    pub(super) len: usize,
    /// The first and last features' bits (x, y, z, t, m): the fit check.
    pub(super) ends: [[u32; 5]; 2],
    pub(super) mass: f32,
    pub(super) lo: [f32; 3],
    pub(super) hi: [f32; 3],
    pub(super) t0: f32,
    pub(super) t1: f32,
    pub(super) sorted: bool,
}

/// Masses from 2^-17 to below 2^16 (exponent fields 110 to 142) are whole multiples of 2^-40.
pub(super) const FIXED_EXP: (u32, u32) = (110, 142);
/// Sets up to this long sum such masses below 2^63 (each is under 2^56).
pub(super) const FIXED_LEN: usize = 128;

/// The sum of `s`'s masses, rounded once to f32. On 32-bit Arm, exact in 64-bit fixed point
/// (units of 2^-40) when every mass is 0 or between 2^-17 and 2^16 and there are at most 128 of
/// them, else summed in f64; elsewhere in f64 (exact for any realistic set, and a hardware add).
/// Both give the correctly rounded exact sum wherever the f64 sum is exact, as it is for
/// normalised masses of this size (at most 47 significant bits); the fixed point costs a shift
/// and an add a mass on a Cortex-M4F, whose f64 additions are library calls.
pub(super) fn mass_total(s: &[Feature]) -> f32 {
    let fixed = if cfg!(target_arch = "arm") {
        mass_total_fixed(s)
    } else {
        None
    };
    fixed.unwrap_or_else(|| s.iter().map(|f| f64::from(f.m)).sum::<f64>() as f32)
}

/// [`mass_total`] in fixed point, `None` for a set it cannot take.
pub(super) fn mass_total_fixed(s: &[Feature]) -> Option<f32> {
    let mut fixed = 0u64;
    let mut other = s.len() > FIXED_LEN;
    for f in s {
        let bits = f.m.to_bits();
        // The sign bit lands in `exp` too: negative masses (and -0.0) take the f64 path.
        let exp = bits >> 23;
        if (FIXED_EXP.0..=FIXED_EXP.1).contains(&exp) {
            let significand = u64::from(bits & 0x7f_ffff | 0x80_0000);
            fixed += significand << (exp - FIXED_EXP.0);
        } else {
            other |= bits != 0;
        }
    }
    // A u64 to f32 conversion rounds to nearest; the power of two is exact.
    (!other).then(|| fixed as f32 * f32::from_bits((127 - 40) << 23))
}

impl Extent {
    /// Validate a set's masses and coordinates and summarise it. The mass is summed exactly
    /// (in fixed point on Arm, else in f64) and rounded once, so that two orderings of the same
    /// masses give the same total and identical sets normalise to identical masses.
    ///
    /// # Errors
    /// [`EmdError::NonFinite`], [`EmdError::BadMass`], as [`EmdSolver::emd`] reports them.
    ///
    /// [`EmdSolver::emd`]: super::EmdSolver::emd
    pub fn of(s: &[Feature]) -> Result<Extent, EmdError> {
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        let mut sorted = true;
        let mut last_t = f32::NEG_INFINITY;
        // Checks folded without branches, the errors decided after the pass: `x * 0` is (plus
        // or minus) 0 for a finite `x` and NaN for an infinity or NaN, so `poison` stays 0
        // exactly when every number is finite (a multiply-accumulate a number on an FPU).
        let mut poison = 0.0f32;
        let mut negative = false;
        for f in s {
            poison += f.p[0] * 0.0;
            poison += f.p[1] * 0.0;
            poison += f.p[2] * 0.0;
            poison += f.t * 0.0;
            poison += f.m * 0.0;
            negative |= f.m < 0.0;
            for c in 0..3 {
                lo[c] = if f.p[c] < lo[c] { f.p[c] } else { lo[c] };
                hi[c] = if f.p[c] > hi[c] { f.p[c] } else { hi[c] };
            }
            sorted &= f.t >= last_t;
            last_t = f.t;
        }
        if poison != 0.0 {
            return Err(EmdError::NonFinite);
        }
        let mass = mass_total(s);
        if negative || mass.is_nan() || mass <= 0.0 || mass.is_infinite() {
            return Err(EmdError::BadMass);
        }
        let (t0, t1) = match (s.first(), s.last()) {
            (Some(a), Some(b)) if sorted => (a.t, b.t),
            _ => s
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), f| {
                    (a.min(f.t), b.max(f.t))
                }),
        };
        Ok(Extent {
            len: s.len(),
            ends: Self::ends(s),
            mass,
            lo,
            hi,
            t0,
            t1,
            sorted,
        })
    }

    pub(super) fn ends(s: &[Feature]) -> [[u32; 5]; 2] {
        let bits = |f: &Feature| {
            [
                f.p[0].to_bits(),
                f.p[1].to_bits(),
                f.p[2].to_bits(),
                f.t.to_bits(),
                f.m.to_bits(),
            ]
        };
        match (s.first(), s.last()) {
            (Some(a), Some(b)) => [bits(a), bits(b)],
            _ => [[0; 5]; 2],
        }
    }

    /// Whether this extent fits `s` (its length and end features).
    pub(super) fn fits(&self, s: &[Feature]) -> bool {
        self.len == s.len() && self.ends == Self::ends(s)
    }

    /// `known` if it fits `s`, else `s`'s own.
    pub(super) fn known_or_of(known: Option<&Extent>, s: &[Feature]) -> Result<Extent, EmdError> {
        match known {
            Some(e) if e.fits(s) => Ok(*e),
            _ => Extent::of(s),
        }
    }

    /// The bounding box of both sets (the mass and order are `self`'s).
    pub(super) fn union(&self, o: &Extent) -> Extent {
        let mut u = *self;
        for c in 0..3 {
            u.lo[c] = crate::float::min(u.lo[c], o.lo[c]);
            u.hi[c] = crate::float::max(u.hi[c], o.hi[c]);
        }
        u.t0 = crate::float::min(u.t0, o.t0);
        u.t1 = crate::float::max(u.t1, o.t1);
        u
    }

    /// The largest channel span.
    pub(super) fn space(&self) -> f32 {
        (0..3)
            .map(|c| self.hi[c] - self.lo[c])
            .fold(0.0f32, f32::max)
    }
}
