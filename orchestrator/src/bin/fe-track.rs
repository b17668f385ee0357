//! `fe-track`: the FE track solver (Newmark) as a co-simulation participant. Started by
//! `railsim run` / `railsim replay` for cases with `[track] solver = "fe-track"`; built next
//! to `railsim` so that the launcher finds it.

use orchestrator::{participant_main, Side};

fn main() {
    let code = participant_main("fe-track", |args, case| {
        let t = case.fe_track_side(Some(&args.out))?;
        Ok(Side::Track(Box::new(t)))
    });
    std::process::exit(code);
}
