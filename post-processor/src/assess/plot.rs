//! Plot data for the report.

/// Decimate to at most `n` points by min/max pairs per bucket (keeps peaks visible).
pub(super) fn decimate(x: &[f64], y: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    if x.len() <= n {
        return (x.to_vec(), y.to_vec());
    }
    let buckets = n / 2;
    let per = x.len().div_ceil(buckets);
    let (mut xo, mut yo) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for (cx, cy) in x.chunks(per).zip(y.chunks(per)) {
        let (mut imin, mut imax) = (0, 0);
        for i in 0..cy.len() {
            if cy[i] < cy[imin] {
                imin = i;
            }
            if cy[i] > cy[imax] {
                imax = i;
            }
        }
        let (a, b) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        xo.push(cx[a]);
        yo.push(cy[a]);
        xo.push(cx[b]);
        yo.push(cy[b]);
    }
    (xo, yo)
}
