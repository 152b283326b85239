//! The `vk-posetrack` command line: parses arguments and hands the work to the library.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    match cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", cli::flags_in(&format!("{e:#}")));
            ExitCode::FAILURE
        }
    }
}
