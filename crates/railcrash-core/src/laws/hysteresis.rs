//! The bounded-hysteresis update shared by every plastic and hysteretic law.
//!
//! The force lives between a lower bound L(d) and an upper bound U(d) and moves between
//! them with one elastic stiffness k: f <- clamp(f + k·Δd, L(d), U(d)). Loading on U is
//! plastic (the history moves), moving between the bounds is elastic, and unloading on L is
//! the law's unloading branch. The rule is exact for finite increments as long as k is at
//! least the steepest slope of either bound, which every constructor checks; the work of an
//! increment then follows exactly from the envelope integrals in `curve`.
//!
//! An element whose lower bound is zero (a crush zone, a contact) can open: the force
//! reaches zero on the elastic line and the element moves on, carrying nothing. It then
//! remembers where that line reached zero force (its permanent set) and carries nothing
//! until it is pushed back past it: the elastic line runs through (set, 0), not through
//! wherever the element happened to be when it was pushed again.

use super::curve::{integrate_envelope, Envelope, Pl};

/// The set after an update from (d0, f0, set) to the force f1 on an elastic line of
/// stiffness k: where that line reached zero force if the element has just opened.
#[inline]
pub(crate) fn set_after(k: f64, d0: f64, f0: f64, set: f64, f1: f64) -> f64 {
    if f1 == 0.0 && f0 != 0.0 {
        d0 - f0 / k
    } else {
        set
    }
}

/// Upper and lower bounds of a law in its current history state, each the min (upper) or
/// max (lower) of up to two piecewise-linear functions.
pub(crate) struct Bounds<'a> {
    pub upper: [Option<Pl<'a>>; 2],
    pub lower: [Option<Pl<'a>>; 2],
    pub stiffness: f64,
}

impl Bounds<'_> {
    #[inline]
    pub fn upper_at(&self, x: f64) -> f64 {
        let mut u = f64::INFINITY;
        for f in self.upper.iter().flatten() {
            u = u.min(f.eval(x));
        }
        u
    }
    #[inline]
    pub fn lower_at(&self, x: f64) -> f64 {
        let mut l = f64::NEG_INFINITY;
        for f in self.lower.iter().flatten() {
            l = l.max(f.eval(x));
        }
        l
    }

    /// The point the elastic line of the state (d0, f0, set) runs through: the state
    /// itself, or (set, 0) while the element is open below its set.
    #[inline]
    pub fn origin(d0: f64, f0: f64, set: f64) -> (f64, f64) {
        if f0 == 0.0 && d0 < set {
            (set, 0.0)
        } else {
            (d0, f0)
        }
    }

    /// The force and the upper bound after moving from the state (d0, f0, set) to d1.
    #[inline]
    pub fn update_from(&self, d0: f64, f0: f64, set: f64, d1: f64) -> (f64, f64) {
        let (x0, y0) = Self::origin(d0, f0, set);
        self.update_with_upper(x0, y0, d1)
    }

    /// The set after an update from (d0, f0, set) to the force f1: where the elastic line
    /// reached zero force if the element has just opened, else unchanged.
    #[inline]
    pub fn set_after(&self, d0: f64, f0: f64, set: f64, f1: f64) -> f64 {
        set_after(self.stiffness, d0, f0, set, f1)
    }

    /// Exact work from the state (d0, f0, set) to d1: nothing while the element stays
    /// open below its set.
    pub fn work_from(&self, d0: f64, f0: f64, set: f64, d1: f64) -> f64 {
        if f0 == 0.0 && d0 < set {
            if d1 > set {
                self.work(set, 0.0, d1)
            } else {
                0.0
            }
        } else {
            self.work(d0, f0, d1)
        }
    }

    /// The force after moving from (d0, f0) to d1, and the upper bound there (for laws
    /// that need to know whether the force is on it).
    #[inline]
    pub fn update_with_upper(&self, d0: f64, f0: f64, d1: f64) -> (f64, f64) {
        // The upper bound is applied last: a lower bound that still reflects the history
        // before a large loading increment must never lift the force above the envelope.
        let trial = f0 + self.stiffness * (d1 - d0);
        let upper = self.upper_at(d1);
        (trial.max(self.lower_at(d1)).min(upper), upper)
    }

    fn trial_line(&self, d0: f64, f0: f64) -> Pl<'static> {
        Pl::Line {
            x0: d0,
            y0: f0,
            k: self.stiffness,
        }
    }

    /// Exact work of the force from (d0, f0) to d1: on loading the force is min(U, trial
    /// line), on unloading max(L, trial line).
    pub fn work(&self, d0: f64, f0: f64, d1: f64) -> f64 {
        let mut fs = [Pl::Const(0.0); 3];
        let mut n = 0;
        let (side, env) = if d1 >= d0 {
            (&self.upper, Envelope::Lower)
        } else {
            (&self.lower, Envelope::Upper)
        };
        for f in side.iter().flatten() {
            fs[n] = *f;
            n += 1;
        }
        fs[n] = self.trial_line(d0, f0);
        n += 1;
        integrate_envelope(&fs[..n], d0, d1, env)
    }

    /// Recoverable energy at (d, f): the work returned when unloading to zero force along
    /// max(L, trial line). `zero_of_lower` is the largest deflection at which L <= 0.
    pub fn stored(&self, d: f64, f: f64, zero_of_lower: f64) -> f64 {
        if f <= 0.0 {
            // In tension (a lower bound below zero) the element springs back along its
            // elastic line.
            return 0.5 * f * f / self.stiffness;
        }
        let x_line = d - f / self.stiffness;
        let lower_never_positive = self
            .lower
            .iter()
            .flatten()
            .all(|l| matches!(l, Pl::Const(c) if *c <= 0.0));
        if lower_never_positive && x_line <= zero_of_lower {
            // Unloading follows the elastic line all the way to zero force: a triangle,
            // without integrating the envelope (most elements, every sample).
            return 0.5 * f * f / self.stiffness;
        }
        let x0 = x_line.min(zero_of_lower).min(d);
        -self.work(d, f, x0)
    }
}
