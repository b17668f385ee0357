//! Recording of the converged contact-load stream (DESIGN §5), in postcard.
//!
//! File layout: the 8 bytes `RSIMREC\0`, then a length-prefixed (u32 little endian) postcard
//! [`RecordingHeader`], then one length-prefixed postcard frame per converged window
//! (`window`, loads). Each frame is written with one `write_all` and the file is flushed per
//! window, so a run that stops early leaves a readable file of its complete windows; a
//! truncated last frame is reported as such (and [`Recording::read`] can keep the complete
//! ones).
//!
//! bincode was the thesis-era choice for such files; it is not used because its 1.x/2.x lines
//! are unmaintained (RUSTSEC-2025-0141) and 3.0.0 is an empty release. postcard is maintained
//! and serde-based.

use crate::contract::ContactLoad;
use crate::contract::PROTOCOL_VERSION;
use crate::error::CouplingError;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Magic bytes at the start of a recording.
pub const RECORDING_MAGIC: &[u8; 8] = b"RSIMREC\0";

/// Version of the recording format.
pub const RECORDING_FORMAT: u32 = 2;

/// The header of a recording.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecordingHeader {
    /// [`RECORDING_FORMAT`].
    pub format: u32,
    /// Protocol version of the run that wrote it.
    pub protocol_version: u32,
    /// Model hash of the track side of that run.
    pub track_model_hash: [u8; 32],
    /// Model hash of the vehicle side.
    pub vehicle_model_hash: [u8; 32],
    /// Rail-geometry hash both sides agreed on.
    pub track_hash: [u8; 32],
    /// Window length Δt [s].
    pub time_step: f64,
    /// Number of windows the run was set up for.
    pub windows: u64,
    /// The vehicle's contact loads at t0 of a `static_equilibrium` start (the FE track starts
    /// in static equilibrium under them); empty for a start at rest. Format 2.
    pub initial_loads: Vec<ContactLoad>,
}

#[derive(Serialize)]
struct FrameRef<'a> {
    window: u64,
    loads: &'a [ContactLoad],
}

/// One converged window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Window `n`; the loads act at `t_{n+1}`.
    pub window: u64,
    /// The converged contact loads.
    pub loads: Vec<ContactLoad>,
}

/// Writes a recording, one frame per converged window.
#[derive(Debug)]
pub struct RecordingWriter {
    file: std::fs::File,
    path: PathBuf,
    buf: Vec<u8>,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> CouplingError + '_ {
    move |source| CouplingError::Io {
        path: path.to_path_buf(),
        source,
    }
}

impl RecordingWriter {
    /// Create the file and write its header.
    pub fn create(
        path: &Path,
        track_model_hash: &[u8; 32],
        vehicle_model_hash: &[u8; 32],
        track_hash: &[u8; 32],
        time_step: f64,
        windows: u64,
        initial_loads: &[ContactLoad],
    ) -> Result<Self, CouplingError> {
        let mut file = std::fs::File::create(path).map_err(io(path))?;
        let h = RecordingHeader {
            format: RECORDING_FORMAT,
            protocol_version: PROTOCOL_VERSION,
            track_model_hash: *track_model_hash,
            vehicle_model_hash: *vehicle_model_hash,
            track_hash: *track_hash,
            time_step,
            windows,
            initial_loads: initial_loads.to_vec(),
        };
        let hb = postcard::to_stdvec(&h).map_err(|e| CouplingError::Recording {
            path: path.into(),
            detail: format!("cannot encode header: {e}"),
        })?;
        let mut bytes = RECORDING_MAGIC.to_vec();
        bytes.extend_from_slice(&(hb.len() as u32).to_le_bytes());
        bytes.extend_from_slice(&hb);
        file.write_all(&bytes).map_err(io(path))?;
        Ok(RecordingWriter {
            file,
            path: path.into(),
            // 4-byte length + window + count + 128 loads of at most ~130 postcard bytes.
            buf: vec![0; 4 + 32 + 128 * 160],
        })
    }

    /// Append one converged window (one write; no allocation after creation).
    pub fn write_window(
        &mut self,
        window: u64,
        loads: &[ContactLoad],
    ) -> Result<(), CouplingError> {
        let (len_part, body) = self.buf.split_at_mut(4);
        let used = postcard::to_slice(&FrameRef { window, loads }, body)
            .map_err(|e| CouplingError::Recording {
                path: self.path.clone(),
                detail: format!("cannot encode window {window}: {e}"),
            })?
            .len();
        len_part.copy_from_slice(&(used as u32).to_le_bytes());
        self.file
            .write_all(&self.buf[..4 + used])
            .map_err(io(&self.path))
    }

    /// Flush and close.
    pub fn finish(mut self) -> Result<(), CouplingError> {
        self.file.flush().map_err(io(&self.path))?;
        self.file.sync_data().map_err(io(&self.path))
    }
}

/// A recording read back.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// The header.
    pub header: RecordingHeader,
    /// The frames, in window order.
    pub frames: Vec<Frame>,
    /// True when the file ended in the middle of a frame (a run that stopped early).
    pub truncated: bool,
}

impl Recording {
    /// Read a recording. Frames must be consecutive windows from 0. A truncated last frame is
    /// dropped and flagged (`truncated`); any other defect is an error naming the byte offset.
    pub fn read(path: &Path) -> Result<Recording, CouplingError> {
        let bytes = std::fs::read(path).map_err(io(path))?;
        let bad = |detail: String| CouplingError::Recording {
            path: path.into(),
            detail,
        };
        if bytes.len() < 12 || &bytes[..8] != RECORDING_MAGIC {
            return Err(bad("not a railsim recording (bad magic bytes)".into()));
        }
        let hl = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize;
        let hend = 12 + hl;
        if bytes.len() < hend {
            return Err(bad("truncated header".into()));
        }
        let header: RecordingHeader =
            postcard::from_bytes(&bytes[12..hend]).map_err(|e| bad(format!("bad header: {e}")))?;
        if header.format != RECORDING_FORMAT {
            return Err(bad(format!(
                "recording format {} (this build reads {RECORDING_FORMAT})",
                header.format
            )));
        }
        let mut frames = Vec::new();
        let mut pos = hend;
        let mut truncated = false;
        while pos < bytes.len() {
            if bytes.len() - pos < 4 {
                truncated = true;
                break;
            }
            let l = u32::from_le_bytes([bytes[pos], bytes[pos + 1], bytes[pos + 2], bytes[pos + 3]])
                as usize;
            if bytes.len() - pos - 4 < l {
                truncated = true;
                break;
            }
            let f: Frame = postcard::from_bytes(&bytes[pos + 4..pos + 4 + l])
                .map_err(|e| bad(format!("bad frame at byte {pos}: {e}")))?;
            if f.window != frames.len() as u64 {
                return Err(bad(format!(
                    "frame at byte {pos} is window {}, expected {}",
                    f.window,
                    frames.len()
                )));
            }
            if f.loads.len() > crate::MAX_CONTACT_POINTS {
                return Err(bad(format!(
                    "window {} has {} loads, capacity {}",
                    f.window,
                    f.loads.len(),
                    crate::MAX_CONTACT_POINTS
                )));
            }
            if let Some(i) = f.loads.iter().position(|l| !l.is_finite()) {
                return Err(bad(format!("window {}: load {i} is not finite", f.window)));
            }
            frames.push(f);
            pos += 4 + l;
        }
        Ok(Recording {
            header,
            frames,
            truncated,
        })
    }
}

/// Cut a recording after its first `frames` frames (a stopped run's outputs are reconciled to
/// its last complete window). A truncated last frame is removed too. Returns the number of
/// frames kept.
pub fn truncate_frames(path: &Path, frames: u64) -> Result<u64, CouplingError> {
    let bytes = std::fs::read(path).map_err(io(path))?;
    let r = Recording::read(path)?;
    if (r.frames.len() as u64) <= frames && !r.truncated {
        return Ok(r.frames.len() as u64);
    }
    // Walk the length prefixes to the end of frame `frames`.
    let hl = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize;
    let mut pos = 12 + hl;
    let keep = frames.min(r.frames.len() as u64);
    for _ in 0..keep {
        let l = u32::from_le_bytes([bytes[pos], bytes[pos + 1], bytes[pos + 2], bytes[pos + 3]])
            as usize;
        pos += 4 + l;
    }
    std::fs::write(path, &bytes[..pos]).map_err(io(path))?;
    Ok(keep)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contract::RailPoint;

    #[test]
    fn write_read_round_trip_and_truncation() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("r.rec");
        let mut w =
            RecordingWriter::create(&p, &[1; 32], &[2; 32], &[3; 32], 1e-4, 3, &[]).unwrap();
        let l = ContactLoad {
            wheel: 1,
            patch: 0,
            point: RailPoint {
                rail: 1,
                _pad: 0,
                s: 12.5,
                offset: [0.0, 0.0],
            },
            force: [1.0, -2.0, -5e4],
            moment: [0.1, 0.2, 0.3],
        };
        for n in 0..3 {
            w.write_window(n, &[l, l]).unwrap();
        }
        w.finish().unwrap();
        let r = Recording::read(&p).unwrap();
        assert_eq!(r.frames.len(), 3);
        assert!(!r.truncated);
        assert_eq!(r.frames[2].loads[1], l);
        assert_eq!(r.header.track_model_hash, [1; 32]);
        // Cut after two frames, then back to the full file.
        let full = std::fs::read(&p).unwrap();
        assert_eq!(truncate_frames(&p, 2).unwrap(), 2);
        let r = Recording::read(&p).unwrap();
        assert_eq!((r.frames.len(), r.truncated), (2, false));
        assert_eq!(truncate_frames(&p, 5).unwrap(), 2);
        std::fs::write(&p, &full).unwrap();
        // Cut the file in the middle of the last frame.
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() - 5]).unwrap();
        let r = Recording::read(&p).unwrap();
        assert_eq!(r.frames.len(), 2);
        assert!(r.truncated);
        std::fs::write(&p, b"garbage!garbage").unwrap();
        let e = Recording::read(&p).unwrap_err();
        assert!(e.to_string().contains("bad magic"));
    }
}
