//! Case files for `railsim static` and `railsim fe`.
//!
//! A case file starts with the `[case]` header (`name`, `kind`), then names its track either by a
//! path relative to the case file (`[track]` with only `file = "../tracks/annex-c-as-printed.toml"`)
//! or inline (`[track] …` with the fields of [`TrackConfig`]), then the kind-specific tables (`[static]`, or `[solver]`, `[[loads]]`,
//! `[output]` for `fe`).

use crate::config::TrackConfig;
use crate::error::{FeError, Result};
use crate::model::read_track_file;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The `[case]` header.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CaseHeader {
    /// Case name (default output folder `out/<name>`).
    pub name: String,
    /// Case kind (`static` or `fe` here).
    pub kind: String,
}

/// A parsed case file: header, track, the kind-specific body, and the files it read.
#[derive(Clone, Debug)]
pub struct CaseFile<B> {
    /// Header.
    pub header: CaseHeader,
    /// The track config.
    pub track: TrackConfig,
    /// Where the track config came from (the case file itself when inline).
    pub track_file: PathBuf,
    /// Kind-specific contents.
    pub body: B,
    /// Input files read (case and track), for the manifest.
    pub inputs: Vec<PathBuf>,
}

/// Read a case file of kind `kind`, with body type `B` (the remaining top-level keys).
pub fn read_case<B: DeserializeOwned>(path: &Path, kind: &str) -> Result<CaseFile<B>> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| FeError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut table: toml::Table = toml::from_str(&text).map_err(|e| FeError::Toml {
        file: file.clone(),
        message: e.to_string(),
    })?;
    let header: CaseHeader = table
        .remove("case")
        .ok_or_else(|| FeError::config(&file, "case", "missing `[case]` table"))?
        .try_into()
        .map_err(|e: toml::de::Error| FeError::Toml {
            file: file.clone(),
            message: format!("in `case`: {e}"),
        })?;
    if header.kind != kind {
        return Err(FeError::config(
            &file,
            "case.kind",
            format!("expected `{kind}`, got `{}`", header.kind),
        ));
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let mut inputs = vec![path.to_path_buf()];
    let (track, track_file) = match table.remove("track") {
        Some(toml::Value::Table(mut t)) if t.contains_key("file") => {
            let rel = match t.remove("file") {
                Some(toml::Value::String(r)) => r,
                _ => {
                    return Err(FeError::config(
                        &file,
                        "track.file",
                        "expected a path (string)",
                    ))
                }
            };
            if let Some(k) = t.keys().next() {
                return Err(FeError::config(
                    &file,
                    format!("track.{k}"),
                    "a `[track]` table with `file` must not hold other keys",
                ));
            }
            let p = base.join(&rel);
            if !p.exists() {
                return Err(FeError::config(
                    &file,
                    "track.file",
                    format!("track file `{}` does not exist", p.display()),
                ));
            }
            inputs.push(p.clone());
            (read_track_file(&p)?, p)
        }
        Some(v @ toml::Value::Table(_)) => {
            let t: TrackConfig = v.try_into().map_err(|e: toml::de::Error| FeError::Toml {
                file: file.clone(),
                message: format!("in `track`: {e}"),
            })?;
            (t, path.to_path_buf())
        }
        Some(_) => {
            return Err(FeError::config(
                &file,
                "track",
                "expected a `[track]` table (inline track, or `file = \"path\"`)",
            ))
        }
        None => return Err(FeError::config(&file, "track", "missing `[track]` table")),
    };
    let body: B = toml::Value::Table(table)
        .try_into()
        .map_err(|e: toml::de::Error| FeError::Toml {
            file: file.clone(),
            message: e.to_string(),
        })?;
    Ok(CaseFile {
        header,
        track,
        track_file,
        body,
        inputs,
    })
}

/// The case name from the header, or the file stem.
pub fn case_name(path: &Path) -> String {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| toml::from_str::<toml::Table>(&t).ok())
        .and_then(|t| {
            t.get("case")
                .and_then(|c| c.get("name"))
                .and_then(|n| n.as_str())
                .map(str::to_owned)
        })
        .unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "case".into())
        })
}
