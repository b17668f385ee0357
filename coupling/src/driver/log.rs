//! The coupling log: one CSV row per window (iterations, residuals, contact count, interface
//! power on both sides, compute, wait and exchange wall times), written with one `write_all`
//! per window so that a stopped run leaves whole rows.

use crate::error::CouplingError;
use std::io::Write;
use std::path::{Path, PathBuf};

/// One row of the coupling log.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WindowStats {
    /// Window `n`.
    pub window: u64,
    /// `t_{n+1}` [s].
    pub time: f64,
    /// Iterations done (1 in explicit mode).
    pub iterations: u32,
    /// Last displacement residual [m].
    pub res_d: f64,
    /// Last velocity residual [m/s].
    pub res_v: f64,
    /// Whether the tolerances held (always true... except under policy `warn`, or explicit).
    pub converged: bool,
    /// Number of contact loads at `t_{n+1}`.
    pub contacts: usize,
    /// Power of the contact loads on the rail as the vehicle sees it, `Σ F·v_guess` [W].
    pub power_vehicle: f64,
    /// The same with the FE rail velocities, `Σ F·v_FE` [W].
    pub power_track: f64,
    /// Wall time in MB compute [s].
    pub mb_compute: f64,
    /// Wall time in FE compute [s].
    pub fe_compute: f64,
    /// Wall time waiting for replies beyond the peers' compute [s].
    pub wait: f64,
    /// Wall time writing/reading messages [s].
    pub exchange: f64,
}

/// Header of the coupling log CSV.
pub const COUPLING_LOG_HEADER: &str = "window,time_s,iterations,res_displacement_m,res_velocity_m_per_s,converged,contacts,power_vehicle_W,power_track_W,mb_compute_s,fe_compute_s,wait_s,exchange_s\n";

/// Number of leading columns of the coupling log that are deterministic (the rest are wall
/// times).
pub const COUPLING_LOG_DETERMINISTIC_COLUMNS: usize = 9;

/// The open coupling log file.
#[derive(Debug)]
pub(super) struct CouplingLog {
    file: std::fs::File,
    path: PathBuf,
    row: String,
}

impl CouplingLog {
    /// Create the log with its header, if a path is given.
    pub(super) fn create(path: Option<&Path>) -> Result<Option<CouplingLog>, CouplingError> {
        let Some(p) = path else {
            return Ok(None);
        };
        let mut file = std::fs::File::create(p).map_err(CouplingError::io(p))?;
        file.write_all(COUPLING_LOG_HEADER.as_bytes())
            .map_err(CouplingError::io(p))?;
        Ok(Some(CouplingLog {
            file,
            path: p.to_path_buf(),
            row: String::with_capacity(256),
        }))
    }

    /// Append the row of one window.
    pub(super) fn write(&mut self, st: &WindowStats) -> Result<(), CouplingError> {
        use std::fmt::Write as _;
        self.row.clear();
        let _ = writeln!(
            self.row,
            "{},{:e},{},{:e},{:e},{},{},{:e},{:e},{:e},{:e},{:e},{:e}",
            st.window,
            st.time,
            st.iterations,
            st.res_d,
            st.res_v,
            st.converged as u8,
            st.contacts,
            st.power_vehicle,
            st.power_track,
            st.mb_compute,
            st.fe_compute,
            st.wait,
            st.exchange
        );
        self.file
            .write_all(self.row.as_bytes())
            .map_err(CouplingError::io(&self.path))
    }
}
