//! The `vk-posetrack` command line: parses arguments and hands the work to the library.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    match cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", cli::flags_in(&format!("{e:#}")));
            // Documented in `guide commands`: 1 an error, 2 bad flags (clap), 3 under --min-iou.
            match e.downcast_ref::<cli::BelowMinIou>() {
                Some(_) => ExitCode::from(cli::EXIT_BELOW_MIN_IOU),
                None => ExitCode::FAILURE,
            }
        }
    }
}
