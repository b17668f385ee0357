//! `dummy-vehicle`: the physics-light MB stand-in as a protocol participant (tests,
//! benchmarks). Started by `railsim run` for cases with `[vehicle] solver = "dummy"`.

use orchestrator::{participant_main, DummyVehicle, Side, SideError, VehicleSpec};

fn main() {
    let code = participant_main("dummy-vehicle", |args, case| {
        let Some(VehicleSpec::Dummy(p)) = &case.case.vehicle else {
            return Err(SideError::WrongSolver {
                case: case.path.clone(),
                what: "[vehicle] solver is not `dummy`",
            });
        };
        let c = case.run_coupling()?;
        Ok(Side::Vehicle(Box::new(DummyVehicle::new(
            p.clone(),
            c.time_step,
            c.windows,
            Some(&args.out),
        ))))
    });
    std::process::exit(code);
}
