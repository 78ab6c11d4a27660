//! Piecewise-linear curves and exact integrals of their lower and upper envelopes.
//!
//! Every rate-independent law here is piecewise linear in its deflection, so the work along
//! a deflection increment is the integral of the lower (loading) or upper (unloading)
//! envelope of a few piecewise-linear functions. That integral is computed exactly, which
//! is what lets the energy tests demand that no law ever returns more work than it took.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// A piecewise-linear function through points with strictly increasing abscissae,
/// extrapolated linearly beyond both ends (as LS-DYNA does with its load curves).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "CurvePoints", into = "CurvePoints")]
pub struct Curve {
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// Each segment with its slope precomputed, as the step's lookup reads it (the step
    /// evaluates curves millions of times).
    segments: Vec<Segment>,
}

/// One segment for `eval_near`: it serves lo < x <= hi, the end segments' outer bounds
/// infinite (they extrapolate), so that a lookup reads one array and needs no end tests.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Segment {
    lo: f64,
    hi: f64,
    x0: f64,
    y0: f64,
    k: f64,
}

/// The serialised form of a curve: `points = [[x, y], ...]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CurvePoints {
    pub points: Vec<[f64; 2]>,
}

impl TryFrom<CurvePoints> for Curve {
    type Error = Error;
    fn try_from(p: CurvePoints) -> Result<Self> {
        crate::error::validated(Curve::checked(p))
    }
}

impl Curve {
    /// The law from its parameters, each checked (errors name the parameter).
    fn checked(p: CurvePoints) -> Result<Self> {
        Curve::new(p.points.iter().map(|q| (q[0], q[1])))
    }
}

impl From<Curve> for CurvePoints {
    fn from(c: Curve) -> Self {
        CurvePoints {
            points: c.xs.iter().zip(&c.ys).map(|(&x, &y)| [x, y]).collect(),
        }
    }
}

impl Curve {
    /// Build a curve; errors name the offending point as `points[i]`.
    pub fn new(points: impl IntoIterator<Item = (f64, f64)>) -> Result<Self> {
        let (xs, ys): (Vec<f64>, Vec<f64>) = points.into_iter().unzip();
        if xs.len() < 2 {
            return Err(Error::invalid(
                "points",
                format!("{} point(s)", xs.len()),
                "at least 2 points",
            ));
        }
        for i in 0..xs.len() {
            if !xs[i].is_finite() || !ys[i].is_finite() {
                return Err(Error::invalid(
                    format!("points[{i}]"),
                    format!("[{}, {}]", xs[i], ys[i]),
                    "finite numbers",
                ));
            }
            if i > 0 && xs[i] <= xs[i - 1] {
                return Err(Error::invalid(
                    format!("points[{i}]"),
                    format!("deflection {} after {}", xs[i], xs[i - 1]),
                    "strictly increasing deflections",
                ));
            }
        }
        let ks = xs
            .windows(2)
            .zip(ys.windows(2))
            .map(|(x, y)| (y[1] - y[0]) / (x[1] - x[0]))
            .collect::<Vec<f64>>();
        let last = ks.len() - 1;
        let segments = (0..=last)
            .map(|i| Segment {
                lo: if i == 0 { f64::NEG_INFINITY } else { xs[i] },
                hi: if i == last { f64::INFINITY } else { xs[i + 1] },
                x0: xs[i],
                y0: ys[i],
                k: ks[i],
            })
            .collect();
        Ok(Curve { xs, ys, segments })
    }

    pub fn xs(&self) -> &[f64] {
        &self.xs
    }
    pub fn ys(&self) -> &[f64] {
        &self.ys
    }

    /// Index of the segment [i, i+1] used at x (end segments extrapolate).
    #[inline]
    fn segment(&self, x: f64) -> usize {
        // Curves are short (a handful of points): a linear scan beats a binary search.
        let mut i = 0;
        while x > self.segments[i].hi {
            i += 1;
        }
        i
    }

    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let s = &self.segments[self.segment(x)];
        s.y0 + s.k * (x - s.x0)
    }

    /// `eval(x)`, its segment searched from `hint` (the one used last, which a
    /// deflection that moves a little per step seldom leaves) and left there: the same
    /// segment as `segment(x)`, so the same force to the bit.
    #[inline(always)]
    pub fn eval_near(&self, x: f64, hint: &mut u32) -> f64 {
        let segments = &self.segments[..];
        let mut i = (*hint as usize).min(segments.len() - 1);
        let mut s = &segments[i];
        if !(x > s.lo && x <= s.hi) {
            // Moved to another segment (or x is not a number): search from here.
            while i > 0 && x <= segments[i].lo {
                i -= 1;
            }
            while x > segments[i].hi {
                i += 1;
            }
            s = &segments[i];
        }
        *hint = i as u32;
        s.y0 + s.k * (x - s.x0)
    }

    /// Slope of the segment used at x.
    pub fn slope(&self, x: f64) -> f64 {
        self.segments[self.segment(x)].k
    }

    /// Largest |slope| of any segment (the stiffest tangent the curve can present).
    pub fn max_abs_slope(&self) -> f64 {
        self.segments.iter().fold(0.0, |m, s| m.max(s.k.abs()))
    }

    /// Smallest breakpoint strictly above x, or +inf.
    #[inline]
    pub(crate) fn next_break(&self, x: f64) -> f64 {
        self.xs
            .iter()
            .copied()
            .find(|&b| b > x)
            .unwrap_or(f64::INFINITY)
    }

    /// Exact integral of the curve from a to b (b < a gives the negative).
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        integrate_envelope(&[Pl::Curve(self, 0.0)], a, b, Envelope::Lower)
    }
}

/// A piecewise-linear function of the deflection x, as the envelopes below see it.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Pl<'a> {
    /// `curve(x - shift)`
    Curve(&'a Curve, f64),
    /// A straight line `y0 + k (x - x0)`.
    Line { x0: f64, y0: f64, k: f64 },
    /// A constant.
    Const(f64),
}

impl Pl<'_> {
    #[inline]
    pub(crate) fn eval(&self, x: f64) -> f64 {
        match *self {
            Pl::Curve(c, s) => c.eval(x - s),
            Pl::Line { x0, y0, k } => y0 + k * (x - x0),
            Pl::Const(c) => c,
        }
    }
    #[inline]
    fn next_break(&self, x: f64) -> f64 {
        match *self {
            Pl::Curve(c, s) => {
                // Shifting back and forth can round onto x itself: step past it.
                let mut b = c.next_break(x - s);
                while b + s <= x {
                    b = c.next_break(b);
                }
                b + s
            }
            _ => f64::INFINITY,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Envelope {
    Lower,
    Upper,
}

const MAX_FUNCS: usize = 4;

/// Exact integral over [a, b] of the pointwise minimum (`Lower`) or maximum (`Upper`) of up
/// to four piecewise-linear functions. Between consecutive breakpoints every function is
/// linear, so the envelope changes line only where two lines cross; splitting there makes
/// the trapezoid rule exact. Allocates nothing.
pub(crate) fn integrate_envelope(funcs: &[Pl], a: f64, b: f64, env: Envelope) -> f64 {
    assert!(!funcs.is_empty() && funcs.len() <= MAX_FUNCS);
    if a == b {
        return 0.0;
    }
    let (lo, hi, sign) = if a < b { (a, b, 1.0) } else { (b, a, -1.0) };
    let pick = |v: &[f64]| -> f64 {
        let it = v.iter().copied();
        match env {
            Envelope::Lower => it.fold(f64::INFINITY, f64::min),
            Envelope::Upper => it.fold(f64::NEG_INFINITY, f64::max),
        }
    };
    let n = funcs.len();
    let mut total = 0.0;
    let mut x = lo;
    while x < hi {
        let nx = funcs.iter().map(|f| f.next_break(x)).fold(hi, f64::min);
        let h = nx - x;
        let mut v0 = [0.0; MAX_FUNCS];
        let mut v1 = [0.0; MAX_FUNCS];
        for i in 0..n {
            v0[i] = funcs[i].eval(x);
            v1[i] = funcs[i].eval(nx);
        }
        // Crossing points (as fractions of the piece) between every pair of lines.
        let mut ts = [0.0; 8];
        let mut nt = 0;
        ts[nt] = 0.0;
        nt += 1;
        for i in 0..n {
            for j in i + 1..n {
                let d0 = v0[i] - v0[j];
                let d1 = v1[i] - v1[j];
                if d0 * d1 < 0.0 && nt < ts.len() - 1 {
                    ts[nt] = d0 / (d0 - d1);
                    nt += 1;
                }
            }
        }
        ts[nt] = 1.0;
        nt += 1;
        ts[1..nt - 1].sort_by(|p, q| p.total_cmp(q));
        let at = |t: f64| -> f64 {
            let mut v = [0.0; MAX_FUNCS];
            for i in 0..n {
                v[i] = v0[i] + (v1[i] - v0[i]) * t;
            }
            pick(&v[..n])
        };
        let mut prev_t = 0.0;
        let mut prev_y = at(0.0);
        for &t in &ts[1..nt] {
            let y = at(t);
            total += 0.5 * (prev_y + y) * (t - prev_t) * h;
            prev_t = t;
            prev_y = y;
        }
        x = nx;
    }
    sign * total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eval_and_extrapolate() {
        let c = Curve::new([(0.0, 0.0), (1.0, 2.0), (2.0, 2.0)]).unwrap();
        assert_eq!(c.eval(0.5), 1.0);
        assert_eq!(c.eval(3.0), 2.0);
        assert_eq!(c.eval(-1.0), -2.0);
        assert_eq!(c.integral(0.0, 2.0), 1.0 + 2.0);
        assert_eq!(c.integral(2.0, 0.0), -3.0);
    }

    #[test]
    fn a_lookup_from_any_hint_finds_the_segment_a_scan_finds() {
        // Breakpoints, points between them and beyond both ends, from every hint (one past
        // the last segment too): the same segment, so the same force to the bit.
        let c = Curve::new([
            (0.0, 0.0),
            (0.06, 1e6),
            (0.061, 1.5e6),
            (0.56, 1.5e6),
            (0.64, 5e6),
        ])
        .unwrap();
        let mut xs = c.xs().to_vec();
        xs.extend([-0.1, 0.03, 0.0605, 0.3, 0.6, 0.9]);
        for x in xs {
            for start in 0..6 {
                let mut hint = start;
                assert_eq!(c.eval_near(x, &mut hint).to_bits(), c.eval(x).to_bits());
                assert_eq!(hint as usize, c.segment(x), "x = {x}, from {start}");
            }
        }
    }

    #[test]
    fn rejects_non_increasing_points() {
        let e = Curve::new([(0.0, 0.0), (1.0, 2.0), (1.0, 3.0)]).unwrap_err();
        assert!(e.to_string().contains("points[2]"), "{e}");
    }

    #[test]
    fn envelope_of_crossing_lines_is_exact() {
        // min(x, 1 - x) on [0, 1] is a tent of area 1/4.
        let f = [
            Pl::Line {
                x0: 0.0,
                y0: 0.0,
                k: 1.0,
            },
            Pl::Line {
                x0: 0.0,
                y0: 1.0,
                k: -1.0,
            },
        ];
        let area = integrate_envelope(&f, 0.0, 1.0, Envelope::Lower);
        assert!((area - 0.25).abs() < 1e-15);
        let area = integrate_envelope(&f, 0.0, 1.0, Envelope::Upper);
        assert!((area - 0.75).abs() < 1e-15);
    }
}
