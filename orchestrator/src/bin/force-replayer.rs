//! `force-replayer`: plays a recorded contact-load stream in the vehicle's place (thesis
//! §3.5.2, Case 2). Started by `railsim replay`.

use orchestrator::{participant_main, Replayer, Side, SideError};

fn main() {
    let code = participant_main("force-replayer", |_args, case| {
        let rec = case.recording().ok_or_else(|| SideError::WrongSolver {
            case: case.path.clone(),
            what: "no [replay] recording",
        })?;
        let r = Replayer::open(&rec)?;
        Ok(Side::Vehicle(Box::new(r)))
    });
    std::process::exit(code);
}
