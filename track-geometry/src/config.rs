//! The `[track.geometry]` table of a track config: where the rail geometry comes from.

use crate::layout::LayoutConfig;
use crate::rail::{RailGeometry, StraightTrack};
use crate::{GeometryError, TrackGeometry};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

/// Where the rail geometry comes from (`kind = "straight" | "layout" | "table"`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum GeometryConfig {
    /// A straight, level track along global x, starting at the origin.
    Straight {
        /// Centreline length \[m\], > 0.
        length: f64,
        /// Distance between the two rail reference points \[m\], > 0 (1.7 m for Annex C).
        rail_spacing: f64,
    },
    /// A layout of straights, clothoids and circular curves with cant, built by
    /// [`TrackGeometry::from_layout`] (fields: see [`LayoutConfig`]).
    Layout {
        /// The layout (rail spacing, elements, cant …).
        layout: LayoutConfig,
    },
    /// A Table A.1 file, read by [`TrackGeometry::read_table`].
    Table {
        /// Path of the table, relative to the config file.
        path: String,
    },
}

impl GeometryConfig {
    /// The geometry as the FE pre-processor meshes it: a `straight` track is the exact
    /// [`StraightTrack`], the other kinds the Table A.1 database ([`Self::track_geometry`]).
    /// A relative table path resolves against `base_dir`.
    pub fn rail_geometry(&self, base_dir: &Path) -> Result<Arc<dyn RailGeometry>, GeometryError> {
        Ok(match self {
            GeometryConfig::Straight {
                length,
                rail_spacing,
            } => Arc::new(StraightTrack {
                length: *length,
                rail_spacing: *rail_spacing,
            }),
            _ => Arc::new(self.track_geometry(base_dir)?),
        })
    }

    /// The geometry as the Table A.1 database, which the vehicle's contact search uses: a
    /// `straight` track is [`TrackGeometry::try_straight`], a layout
    /// [`TrackGeometry::from_layout`], a table [`TrackGeometry::read_table`] (a relative path
    /// resolves against `base_dir`). Its [`RailGeometry::digest`] equals that of
    /// [`Self::rail_geometry`].
    pub fn track_geometry(&self, base_dir: &Path) -> Result<TrackGeometry, GeometryError> {
        match self {
            GeometryConfig::Straight {
                length,
                rail_spacing,
            } => TrackGeometry::try_straight(*length, *rail_spacing),
            GeometryConfig::Layout { layout } => TrackGeometry::from_layout(layout),
            GeometryConfig::Table { path } => TrackGeometry::read_table(&base_dir.join(path)),
        }
    }

    /// The `[track.geometry]` table of the track config file `path` (the `[track]` contents,
    /// or a file with a top-level `[track]` table); the other keys are not read.
    pub fn from_track_file(path: &Path) -> Result<Self, GeometryError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| GeometryError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let toml_err = |message: String| GeometryError::Toml {
            origin: origin.clone(),
            message,
        };
        let mut table: toml::Table =
            toml::from_str(&text).map_err(|e| toml_err(e.message().to_string()))?;
        let track = match table.remove("track") {
            Some(toml::Value::Table(t)) => t,
            _ => table,
        };
        let g = track
            .get("geometry")
            .cloned()
            .ok_or_else(|| toml_err("expected a [track.geometry] table".into()))?;
        g.try_into()
            .map_err(|e: toml::de::Error| toml_err(format!("in `track.geometry`: {}", e.message())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_builds_of_a_config_have_one_digest() {
        let dir = tempfile::tempdir().expect("temporary folder");
        let file = dir.path().join("track.toml");
        std::fs::write(
            &file,
            "[track.geometry]\nkind = \"straight\"\nlength = 60.0\nrail_spacing = 1.5\n\
             [[track.segments]]\nname = \"a\"\n",
        )
        .expect("write");
        let cfg = GeometryConfig::from_track_file(&file).expect("config");
        assert_eq!(
            cfg,
            GeometryConfig::Straight {
                length: 60.0,
                rail_spacing: 1.5
            }
        );
        let fe = cfg.rail_geometry(dir.path()).expect("fe");
        let mb = cfg.track_geometry(dir.path()).expect("mb");
        assert_eq!(fe.digest(), mb.digest());
        let layout = GeometryConfig::Layout {
            layout: LayoutConfig::straight(60.0, 1.5),
        };
        // The same rails from a layout: the same digest.
        assert_eq!(
            layout.track_geometry(dir.path()).expect("layout").digest(),
            fe.digest()
        );
        std::fs::write(&file, "[track]\ngauge = 1\n").expect("write");
        assert!(GeometryConfig::from_track_file(&file).is_err());
    }
}
