//! The rail geometry shared by both solvers of a co-simulation, and its hash.
//!
//! Both participants read the **track config file** of the case (`[track] config`, the
//! `fe-track` format) and build a [`TrackGeometry`] from its `[track.geometry]` table
//! (`kind = "straight"` → [`TrackGeometry::straight`], `"layout"` →
//! [`TrackGeometry::from_layout`], `"table"` → [`TrackGeometry::read_table`]). The
//! **rail-geometry hash** announced in the handshake is the SHA-256 of that geometry's Table A.1
//! export ([`TrackGeometry::write_table`]: every sample of both rails, shortest round-trip
//! formatting). Two solvers agree on the hash exactly when they would export the same Table
//! A.1 database. Irregularities are not part of the export (the FE track config has none).

use crate::error::CouplingError;
use serde::Deserialize;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use track_geometry::{LayoutConfig, TrackGeometry};

/// The `[track.geometry]` table of a track config (mirrors `fe_track::config::GeometryConfig`;
/// the other keys of the file are the FE solver's business and ignored here).
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum GeometrySpec {
    Straight { length: f64, rail_spacing: f64 },
    Layout { layout: LayoutConfig },
    Table { path: String },
}

fn cfg(file: &Path, field: &str, expected: String) -> CouplingError {
    CouplingError::Config {
        file: file.display().to_string(),
        field: field.into(),
        expected,
    }
}

/// Build the rail geometry named by the `[track.geometry]` table of the track config `path`.
pub fn track_geometry_from_config(path: &Path) -> Result<TrackGeometry, CouplingError> {
    let text = std::fs::read_to_string(path).map_err(|source| CouplingError::Io {
        path: path.into(),
        source,
    })?;
    let mut table: toml::Table =
        toml::from_str(&text).map_err(|e| cfg(path, "track", e.message().to_string()))?;
    let track = match table.remove("track") {
        Some(toml::Value::Table(t)) => t,
        _ => table,
    };
    let g = track
        .get("geometry")
        .cloned()
        .ok_or_else(|| cfg(path, "track.geometry", "a [track.geometry] table".into()))?;
    let spec: GeometrySpec = g
        .try_into()
        .map_err(|e: toml::de::Error| cfg(path, "track.geometry", e.message().to_string()))?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    match spec {
        GeometrySpec::Straight {
            length,
            rail_spacing,
        } => TrackGeometry::try_straight(length, rail_spacing)
            .map_err(|e| cfg(path, "track.geometry", e.to_string())),
        GeometrySpec::Layout { layout } => TrackGeometry::from_layout(&layout)
            .map_err(|e| cfg(path, "track.geometry.layout", e.to_string())),
        GeometrySpec::Table { path: p } => {
            let p: PathBuf = base.join(p);
            TrackGeometry::read_table(&p)
                .map_err(|e| cfg(path, "track.geometry.path", e.to_string()))
        }
    }
}

/// SHA-256 of the Table A.1 export of `g` (written to a temporary file and read back).
pub fn rail_geometry_hash(g: &TrackGeometry) -> Result<[u8; 32], CouplingError> {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let tmp = std::env::temp_dir().join(format!(
        "railsim-geometry-{}-{nanos}.csv",
        std::process::id()
    ));
    g.write_table(&tmp).map_err(|e| CouplingError::Config {
        file: tmp.display().to_string(),
        field: "rail geometry export".into(),
        expected: e.to_string(),
    })?;
    let bytes = std::fs::read(&tmp).map_err(|source| CouplingError::Io {
        path: tmp.clone(),
        source,
    });
    let _ = std::fs::remove_file(&tmp);
    Ok(Sha256::digest(bytes?).into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_geometry_same_hash_other_geometry_other_hash() {
        let a = rail_geometry_hash(&TrackGeometry::straight(60.0, 1.7)).unwrap();
        let b = rail_geometry_hash(&TrackGeometry::straight(60.0, 1.7)).unwrap();
        let c = rail_geometry_hash(&TrackGeometry::straight(60.0, 1.5)).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
