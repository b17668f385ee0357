//! `mb-vehicle`: the multibody vehicle solver as a co-simulation participant. Started by
//! `railsim run` for cases with `[vehicle] solver = "mb-vehicle"`; built next to `railsim`
//! so that the launcher finds it.

use orchestrator::{participant_main, Side};

fn main() {
    let code = participant_main("mb-vehicle", |args, case| {
        let v = case.mb_vehicle_side(Some(&args.out))?;
        Ok(Side::Vehicle(Box::new(v)))
    });
    std::process::exit(code);
}
