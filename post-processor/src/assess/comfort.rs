//! Ride comfort of the record: Sperling Wz and EN 12299 N_MV.

use super::{ComfortResult, Record};
use crate::comfort::{self, SperlingDirection, Weighting};
use crate::spectrum;

/// Sperling Wz per carbody channel and EN 12299 N_MV per end.
pub(super) fn comfort_results(rec: &Record) -> ComfortResult {
    let mut out = ComfortResult::default();
    let s = &rec.signals;
    let nseg = (10.0 * rec.fs) as usize;
    for (l, v) in &s.body_lat {
        out.sperling.push((
            l.clone(),
            "lateral".into(),
            comfort::sperling_wz(
                &spectrum::welch(v, rec.fs, nseg),
                SperlingDirection::Lateral,
            ),
        ));
    }
    for (l, v) in &s.body_vert {
        out.sperling.push((
            l.clone(),
            "vertical".into(),
            comfort::sperling_wz(
                &spectrum::welch(v, rec.fs, nseg),
                SperlingDirection::Vertical,
            ),
        ));
    }
    let n = s.body_lat.len().min(s.body_vert.len());
    for j in 0..n {
        let ax = s.body_long.get(j).map(|v| v.1.as_slice());
        let vals = comfort::n_mv(
            ax,
            &s.body_lat[j].1,
            &s.body_vert[j].1,
            rec.fs,
            &Weighting::WD,
            &Weighting::WB,
        );
        out.n_mv.push((format!("end {}", j + 1), vals));
    }
    if n > 0 && s.body_long.is_empty() {
        out.notes
            .push("no carbody longitudinal channel: N_MV is computed without its x term".into());
    }
    let dur = rec.time[rec.time.len() - 1] - rec.time[0];
    if n > 0 && dur < 300.0 {
        out.notes.push(format!("record is {dur:.1} s long, shorter than the 5 min of EN 12299: N_MV uses the 5 s windows available"));
    }
    out.notes.push("N_MV formula and 5 s / 5 min windows per EN 12299 as noted in the standards README [unverified]; Wb with the README parameters (K = 0.4)".into());
    out
}
