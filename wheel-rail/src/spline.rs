//! Natural cubic interpolating splines (C2) for profile curves.
//!
//! A profile is first interpolated through its raw points with a non-uniform natural spline,
//! then resampled on a uniform grid and interpolated again, so that evaluation in the hot contact
//! loop is O(1) (no search). Beyond the ends the spline continues linearly with its end slope.

/// A natural cubic spline `y(x)` (second derivative zero at both ends).
#[derive(Clone, Debug)]
pub struct CubicSpline {
    xs: Vec<f64>,
    /// `Some(h)` when the knots are uniform with spacing `h`.
    uniform: Option<f64>,
    /// Per interval `i`: `[x_i, c0, c1, c2, c3]` with `f = c0 + t(c1 + t(c2 + t c3))`,
    /// `t = x − x_i` (fast evaluation: one load of one record per evaluation).
    pieces: Vec<[f64; 5]>,
    /// `1/h` for uniform knots.
    inv_h: f64,
    /// First and last knot (`xs[0]`, `xs[n − 1]`), kept next to the pieces for the hot path.
    x_first: f64,
    x_last: f64,
}

/// Value and first two derivatives of a curve at one point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Eval {
    /// Value.
    pub f: f64,
    /// First derivative.
    pub d1: f64,
    /// Second derivative.
    pub d2: f64,
}

impl CubicSpline {
    /// Interpolate `ys` at strictly increasing `xs` (at least 3 points). Returns `None` when the
    /// abscissae are not strictly increasing or not finite.
    pub fn new(xs: Vec<f64>, ys: Vec<f64>) -> Option<Self> {
        let n = xs.len();
        if n < 3 || ys.len() != n {
            return None;
        }
        if xs.iter().chain(&ys).any(|v| !v.is_finite()) {
            return None;
        }
        if xs.windows(2).any(|w| w[1] <= w[0]) {
            return None;
        }
        // Tridiagonal system for the interior second derivatives (Thomas algorithm).
        let mut m = vec![0.0; n];
        let mut c_prime = vec![0.0; n];
        let mut d_prime = vec![0.0; n];
        for i in 1..n - 1 {
            let h0 = xs[i] - xs[i - 1];
            let h1 = xs[i + 1] - xs[i];
            let a = h0 / 6.0;
            let b = (h0 + h1) / 3.0;
            let c = h1 / 6.0;
            let d = (ys[i + 1] - ys[i]) / h1 - (ys[i] - ys[i - 1]) / h0;
            let denom = b - a * c_prime[i - 1];
            c_prime[i] = c / denom;
            d_prime[i] = (d - a * d_prime[i - 1]) / denom;
        }
        for i in (1..n - 1).rev() {
            m[i] = d_prime[i] - c_prime[i] * m[i + 1];
        }
        let h = (xs[n - 1] - xs[0]) / (n - 1) as f64;
        let uniform = xs
            .windows(2)
            .all(|w| ((w[1] - w[0]) - h).abs() <= 1e-9 * h)
            .then_some(h);
        let pieces = (0..n - 1)
            .map(|i| {
                let hi = xs[i + 1] - xs[i];
                [
                    xs[i],
                    ys[i],
                    (ys[i + 1] - ys[i]) / hi - hi * (2.0 * m[i] + m[i + 1]) / 6.0,
                    0.5 * m[i],
                    (m[i + 1] - m[i]) / (6.0 * hi),
                ]
            })
            .collect();
        Some(CubicSpline {
            x_first: xs[0],
            x_last: xs[n - 1],
            xs,
            uniform,
            pieces,
            inv_h: 1.0 / h,
        })
    }

    /// Resample this spline on `n` uniform knots over `[x0, x1]` and interpolate again.
    pub fn resampled(&self, x0: f64, x1: f64, n: usize) -> Option<Self> {
        let n = n.max(3);
        let h = (x1 - x0) / (n - 1) as f64;
        let xs: Vec<f64> = (0..n).map(|i| x0 + h * i as f64).collect();
        let ys: Vec<f64> = xs.iter().map(|&x| self.eval(x).f).collect();
        CubicSpline::new(xs, ys)
    }

    /// First knot.
    pub fn x_min(&self) -> f64 {
        self.x_first
    }

    /// Last knot.
    pub fn x_max(&self) -> f64 {
        self.x_last
    }

    #[inline]
    fn interval(&self, x: f64) -> usize {
        let last = self.pieces.len() - 1;
        match self.uniform {
            Some(_) => {
                // For a positive value the float-to-integer cast truncates, which equals
                // `floor` (and avoids a libm call on targets without SSE4.1 rounding).
                let i = (x - self.x_first) * self.inv_h;
                if i <= 0.0 {
                    0
                } else {
                    // (Through i64: the same index for the positive `i` here, and a cheaper
                    // conversion than the unsigned one without AVX-512.)
                    (i as i64 as usize).min(last)
                }
            }
            None => {
                // Binary search: last knot <= x.
                let i = self.xs.partition_point(|&k| k <= x);
                i.saturating_sub(1).min(last)
            }
        }
    }

    /// Value, slope and second derivative at `x` (linear continuation outside the knots).
    #[inline]
    pub fn eval(&self, x: f64) -> Eval {
        // Small enough to inline into the contact search; the linear continuation is out of
        // line. (NaN takes the inner path, as before: piece 0, NaN results.)
        if x < self.x_first || x > self.x_last {
            return self.eval_outside(x);
        }
        self.eval_in(self.interval(x), x)
    }

    /// Linear continuation beyond the knots (`x < x_first` or `x > x_last`).
    #[cold]
    #[inline(never)]
    fn eval_outside(&self, x: f64) -> Eval {
        let (i, x_end) = if x < self.x_first {
            (0, self.x_first)
        } else {
            (self.pieces.len() - 1, self.x_last)
        };
        let e = self.eval_in(i, x_end);
        Eval {
            f: e.f + e.d1 * (x - x_end),
            d1: e.d1,
            d2: 0.0,
        }
    }

    /// Rigorous bounds of the value and the slope over `[x0, x1]`, as evaluated by
    /// [`Self::eval`]: `([f_min, f_max], [d1_min, d1_max])`.
    ///
    /// Every cubic piece overlapping the interval (plus one neighbour on each side, because
    /// `eval` may pick the adjacent piece at a knot through rounding) contributes the exact
    /// extremes of its polynomial over the overlap: end values, the interior roots of the
    /// slope for the value, and the vertex of the quadratic slope. Outside the knots the linear
    /// continuation is included. The result is widened by a relative 1e-12 plus 1e-15 absolute
    /// to cover the rounding of the evaluation (≲ 1e-15 relative). For the contact search's
    /// exclusion test (crate::model).
    pub fn bounds(&self, x0: f64, x1: f64) -> ([f64; 2], [f64; 2]) {
        let n = self.xs.len();
        let (x0, x1) = if x0 <= x1 { (x0, x1) } else { (x1, x0) };
        let mut f = [f64::INFINITY, f64::NEG_INFINITY];
        let mut d = [f64::INFINITY, f64::NEG_INFINITY];
        let add = |e: Eval, f: &mut [f64; 2], d: &mut [f64; 2]| {
            f[0] = f[0].min(e.f);
            f[1] = f[1].max(e.f);
            d[0] = d[0].min(e.d1);
            d[1] = d[1].max(e.d1);
        };
        // Linear continuation beyond the ends.
        if x0 < self.xs[0] {
            add(self.eval(x0), &mut f, &mut d);
            add(self.eval(x1.min(self.xs[0])), &mut f, &mut d);
        }
        if x1 > self.xs[n - 1] {
            add(self.eval(x1), &mut f, &mut d);
            add(self.eval(x0.max(self.xs[n - 1])), &mut f, &mut d);
        }
        let lo = x0.max(self.xs[0]);
        let hi = x1.min(self.xs[n - 1]);
        if lo <= hi {
            let i0 = self.interval(lo).saturating_sub(1);
            let i1 = (self.interval(hi) + 1).min(n - 2);
            for i in i0..=i1 {
                // Overlap of piece i with [lo, hi], in local t; neighbour pieces that do not
                // overlap contribute their value at the nearest end (t slightly outside by
                // rounding).
                let (a, b) = (self.xs[i], self.xs[i + 1]);
                let ta = (lo.max(a).min(b)) - a;
                let tb = (hi.min(b).max(a)) - a;
                let [_, _, c1, c2, c3] = self.pieces[i];
                add(self.eval_in(i, a + ta), &mut f, &mut d);
                add(self.eval_in(i, a + tb), &mut f, &mut d);
                // Slope vertex: d1'(t) = 2c2 + 6c3 t = 0.
                if c3 != 0.0 {
                    let tv = -c2 / (3.0 * c3);
                    if tv > ta && tv < tb {
                        add(self.eval_in(i, a + tv), &mut f, &mut d);
                    }
                }
                // Roots of the slope c1 + 2c2 t + 3c3 t² (value extremes).
                let (qa, qb, qc) = (3.0 * c3, 2.0 * c2, c1);
                if qa != 0.0 {
                    let disc = qb * qb - 4.0 * qa * qc;
                    if disc >= 0.0 {
                        let sq = disc.sqrt();
                        for tr in [(-qb - sq) / (2.0 * qa), (-qb + sq) / (2.0 * qa)] {
                            if tr > ta && tr < tb {
                                add(self.eval_in(i, a + tr), &mut f, &mut d);
                            }
                        }
                    }
                } else if qb != 0.0 {
                    let tr = -qc / qb;
                    if tr > ta && tr < tb {
                        add(self.eval_in(i, a + tr), &mut f, &mut d);
                    }
                }
            }
        }
        let widen = |r: [f64; 2]| {
            let m = 1e-12 * r[0].abs().max(r[1].abs()) + 1e-15;
            [r[0] - m, r[1] + m]
        };
        (widen(f), widen(d))
    }

    #[inline]
    fn eval_in(&self, i: usize, x: f64) -> Eval {
        let [xi, c0, c1, c2, c3] = self.pieces[i];
        let t = x - xi;
        Eval {
            f: c0 + t * (c1 + t * (c2 + t * c3)),
            d1: c1 + t * (2.0 * c2 + 3.0 * t * c3),
            d2: 2.0 * c2 + 6.0 * t * c3,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_a_cubic_interior_to_interpolation_error() {
        // A natural spline through sin(x) samples, h = 0.05: interior error O(h^4 f''''/384)
        // ~ 2e-8; we allow 1e-6 because of the natural end conditions' influence near the ends.
        let xs: Vec<f64> = (0..=100).map(|i| i as f64 * 0.05).collect();
        let ys: Vec<f64> = xs.iter().map(|x| x.sin()).collect();
        let s = CubicSpline::new(xs, ys).unwrap();
        for k in 0..50 {
            let x = 1.0 + k as f64 * 0.05 + 0.013;
            let e = s.eval(x);
            assert!((e.f - x.sin()).abs() < 1e-6);
            assert!((e.d1 - x.cos()).abs() < 1e-4);
            assert!((e.d2 + x.sin()).abs() < 1e-2);
        }
    }

    #[test]
    fn continues_linearly_beyond_the_knots() {
        // Outside the knots `eval` (its out-of-line branch) must return the end value plus the
        // end slope times the distance, zero curvature; the same expressions, so the tolerance
        // is a few ulps of the values (|f| ≲ 2 here).
        let xs: Vec<f64> = (0..=40).map(|i| i as f64 * 0.05).collect();
        let ys: Vec<f64> = xs.iter().map(|x| x.sin()).collect();
        let s = CubicSpline::new(xs, ys).unwrap();
        let (a, b) = (s.x_min(), s.x_max());
        for (x, end) in [(a - 0.3, a), (a - 1e-9, a), (b + 1e-9, b), (b + 0.7, b)] {
            let e_end = s.eval(end);
            let e = s.eval(x);
            assert!((e.f - (e_end.f + e_end.d1 * (x - end))).abs() < 1e-15);
            assert_eq!(e.d1, e_end.d1);
            assert_eq!(e.d2, 0.0);
        }
        // Inside, the ends are ordinary knots (curvature of the natural spline: zero).
        assert!(s.eval(a).d2.abs() < 1e-12 && s.eval(b).d2.abs() < 1e-12);
        assert!(s.eval(f64::NAN).f.is_nan());
    }

    #[test]
    fn rejects_unsorted_knots() {
        assert!(CubicSpline::new(vec![0.0, 1.0, 1.0], vec![0.0; 3]).is_none());
    }
}
