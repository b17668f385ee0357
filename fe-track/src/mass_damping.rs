//! The mass and damping matrices on their own compact pattern, for the per-step product of
//! eq. (3.25).
//!
//! [`crate::System`] stores M, C and K on one shared pattern (the union of their entries), which
//! the factorisation of K̂ (eq. 3.24) needs. The step only multiplies by M and C, so they are
//! copied once onto the entries where M or C is non-zero, and the product skips the entries where
//! only K is.

use crate::assembly::System;

/// The upper triangle of M and C (diagonal included) on their own compact pattern: the entries
/// where M or C is non-zero, in CSC form.
#[derive(Debug, Clone)]
pub(crate) struct MassDamping {
    col_ptr: Vec<u32>,
    row: Vec<u32>,
    m: Vec<f64>,
    c: Vec<f64>,
}

impl MassDamping {
    /// From the whole assembled system.
    pub(crate) fn new(sys: &System) -> MassDamping {
        let mut col_ptr = Vec::with_capacity(sys.n + 1);
        let (mut row, mut m, mut c) = (Vec::new(), Vec::new(), Vec::new());
        col_ptr.push(0);
        for j in 0..sys.n {
            let a = sys.col_ptr[j] as usize;
            for p in a..a + sys.col_nnz_upper[j] as usize {
                if sys.m[p] != 0.0 || sys.c[p] != 0.0 {
                    row.push(sys.row_idx[p]);
                    m.push(sys.m[p]);
                    c.push(sys.c[p]);
                }
            }
            col_ptr.push(row.len() as u32);
        }
        MassDamping { col_ptr, row, m, c }
    }

    /// From an upper-triangle CSC matrix pair (a window's principal sub-matrices): column `j`
    /// holds the entries `col_ptr[j] .. col_ptr[j + 1]` with rows `row` and values `m`, `c`.
    pub(crate) fn from_upper(col_ptr: &[u32], row: &[u32], m: &[f64], c: &[f64]) -> MassDamping {
        let n = col_ptr.len() - 1;
        let mut out_ptr = Vec::with_capacity(n + 1);
        let (mut out_row, mut out_m, mut out_c) = (Vec::new(), Vec::new(), Vec::new());
        out_ptr.push(0);
        for j in 0..n {
            for p in col_ptr[j] as usize..col_ptr[j + 1] as usize {
                if m[p] != 0.0 || c[p] != 0.0 {
                    out_row.push(row[p]);
                    out_m.push(m[p]);
                    out_c.push(c[p]);
                }
            }
            out_ptr.push(out_row.len() as u32);
        }
        MassDamping {
            col_ptr: out_ptr,
            row: out_row,
            m: out_m,
            c: out_c,
        }
    }

    /// Number of stored entries.
    pub(crate) fn nnz(&self) -> usize {
        self.row.len()
    }

    /// `y = g + M x1 + C x2` using the symmetric upper storage (one pass over the values).
    pub(crate) fn apply(&self, g: &[f64], x1: &[f64], x2: &[f64], y: &mut [f64]) {
        y.copy_from_slice(g);
        for j in 0..y.len() {
            let (a, b) = (self.col_ptr[j] as usize, self.col_ptr[j + 1] as usize);
            let (u, w) = (x1[j], x2[j]);
            let mut acc = 0.0;
            for p in a..b {
                let i = self.row[p] as usize;
                let (mv, cv) = (self.m[p], self.c[p]);
                if i == j {
                    acc += mv * u + cv * w;
                } else {
                    y[i] += mv * u + cv * w;
                    acc += mv * x1[i] + cv * x2[i];
                }
            }
            y[j] += acc;
        }
    }
}
