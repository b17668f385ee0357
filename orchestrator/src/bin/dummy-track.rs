//! `dummy-track`: the physics-light FE stand-in as a protocol participant (tests, benchmarks).
//! Started by `railsim run` for cases with `[track] solver = "dummy"`.

use orchestrator::{participant_main, DummyTrack, Side, SideError, TrackSpec};

fn main() {
    let code = participant_main("dummy-track", |args, case| {
        let TrackSpec::Dummy(p) = &case.case.track else {
            return Err(SideError::WrongSolver {
                case: case.path.clone(),
                what: "[track] solver is not `dummy`",
            });
        };
        let c = case.run_coupling()?;
        Ok(Side::Track(Box::new(DummyTrack::new(
            p.clone(),
            c.time_step,
            c.windows,
            Some(&args.out),
        ))))
    });
    std::process::exit(code);
}
