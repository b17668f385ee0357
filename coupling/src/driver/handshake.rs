//! Stage 1 of a run: both sides announce themselves, the driver checks the announcements
//! against the case and each other, forwards the vehicle's t0 loads of a static start to the
//! track, and accepts both.

use super::config::{CouplingConfig, StartMode};
use crate::contract::{hex, ContactLoad, InitInfo, Role, MAX_CONTACT_POINTS};
use crate::error::CouplingError;
use crate::participant::{TrackSide, VehicleSide};

/// The announcements of both sides, as checked.
#[derive(Clone, Debug)]
pub struct Handshake {
    /// Track role and init data.
    pub track: (Role, InitInfo),
    /// Vehicle (or replayer) role and init data.
    pub vehicle: (Role, InitInfo),
    /// The vehicle's contact loads at t0 (`static_equilibrium` start; else empty).
    pub initial_loads: Vec<ContactLoad>,
}

/// Check both announcements against the case and each other (stage 1).
pub fn check_handshake(
    cfg: &CouplingConfig,
    track_name: &str,
    track: &(Role, InitInfo),
    vehicle_name: &str,
    vehicle: &(Role, InitInfo),
) -> Result<(), CouplingError> {
    for (name, (_, info)) in [(track_name, track), (vehicle_name, vehicle)] {
        if info.time_step.to_bits() != cfg.time_step.to_bits() {
            return Err(CouplingError::InitMismatch {
                peer: name.into(),
                field: "time_step",
                found: format!("{}", info.time_step),
                expected: format!("{}", cfg.time_step),
            });
        }
        if info.windows != cfg.windows {
            return Err(CouplingError::InitMismatch {
                peer: name.into(),
                field: "windows",
                found: info.windows.to_string(),
                expected: cfg.windows.to_string(),
            });
        }
        if info.initial_contacts != 0 && cfg.start != StartMode::StaticEquilibrium {
            return Err(CouplingError::ContactAtStart {
                peer: name.into(),
                count: info.initial_contacts,
            });
        }
    }
    if vehicle.1.max_points > track.1.max_points {
        return Err(CouplingError::InitMismatch {
            peer: vehicle_name.into(),
            field: "max_points",
            found: vehicle.1.max_points.to_string(),
            expected: format!("at most the track's {}", track.1.max_points),
        });
    }
    if vehicle.0 == Role::Replayer && vehicle.1.model_hash != track.1.model_hash {
        return Err(CouplingError::ModelHashMismatch {
            what: "FE track model of the recording".into(),
            left_name: track_name.into(),
            left: hex(&track.1.model_hash),
            right_name: format!("{vehicle_name} (recorded run)"),
            right: hex(&vehicle.1.model_hash),
        });
    }
    if track.1.track_hash != vehicle.1.track_hash {
        return Err(CouplingError::ModelHashMismatch {
            what: "rail geometry (track hash)".into(),
            left_name: track_name.into(),
            left: hex(&track.1.track_hash),
            right_name: vehicle_name.into(),
            right: hex(&vehicle.1.track_hash),
        });
    }
    Ok(())
}

/// The handshake of stage 1 (used by [`crate::run_coupled`]; public for tests).
pub fn handshake(
    cfg: &CouplingConfig,
    track: &mut dyn TrackSide,
    vehicle: &mut dyn VehicleSide,
) -> Result<Handshake, CouplingError> {
    let t = track.announce()?;
    let v = vehicle.announce()?;
    check_handshake(cfg, track.name(), &t, vehicle.name(), &v)?;
    let mut run = InitInfo {
        time_step: cfg.time_step,
        windows: cfg.windows,
        wheels: v.1.wheels,
        max_points: MAX_CONTACT_POINTS as u32,
        track_hash: t.1.track_hash,
        ..InitInfo::default()
    };
    run.initial_position = v.1.initial_position;
    let mut initial_loads = Vec::new();
    if cfg.start == StartMode::StaticEquilibrium {
        vehicle.initial_loads(&mut initial_loads)?;
        if initial_loads.len() > MAX_CONTACT_POINTS {
            return Err(CouplingError::OverCapacity {
                from: vehicle.name().into(),
                what: "Init",
                count: initial_loads.len(),
                capacity: MAX_CONTACT_POINTS,
            });
        }
        if let Some(i) = initial_loads.iter().position(|l| !l.is_finite()) {
            return Err(CouplingError::NonFinite {
                from: vehicle.name().into(),
                what: "Init",
                window: 0,
                iteration: 0,
                index: i,
                field: "initial load",
            });
        }
        track.initial_loads(&initial_loads)?;
    }
    track.accept(&run)?;
    vehicle.accept(&run)?;
    Ok(Handshake {
        track: t,
        vehicle: v,
        initial_loads,
    })
}
