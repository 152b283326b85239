//! Subcommands of the binary. Each one is a thin layer over the library.

mod batch;
mod bench;
mod capture_args;
mod demo;
mod eval;
mod eval_suite;
mod export;
mod filter_args;
mod fit_body;
mod guide;
mod pso_args;
mod segment;
mod synth;
mod terminal;
mod track;
mod view;

use clap::{CommandFactory, Parser, Subcommand};

#[derive(Parser)]
#[command(name = "vk-posetrack", version = concat!(env!("CARGO_PKG_VERSION"), " (", env!("VK_POSETRACK_COMMIT"), ")"), about = "Markerless multi-view human-body tracking by hierarchical PSO", long_about = None)]
#[command(
    after_help = "Examples:\n  vk-posetrack demo\n  vk-posetrack synth --motion builtin --out cap --images\n  vk-posetrack segment cap --out cap-masks\n  vk-posetrack track cap --out run-img --silhouettes images\n  vk-posetrack track cap --out run\n  vk-posetrack batch takes.toml --out runs --workers 2\n  vk-posetrack track cap --out run-cpu --backend cpu\n  vk-posetrack track cap --out run2 --cameras cam_01,cam_03,cam_05 --overlays\n  vk-posetrack eval run --capture cap\n  vk-posetrack view run --capture cap --out run/view.html\n  vk-posetrack export run --fps 30 --force\n  vk-posetrack fit-body cap --out cap/body.toml\n  vk-posetrack eval-suite ../shared/data/motions --form quick\n  vk-posetrack bench cap --particles 100\n  vk-posetrack devices"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Make a synthetic capture from a motion (built in, or a BVH file)
    Synth(synth::Args),
    /// Track a capture and write poses.json
    Track(track::Args),
    /// Track the takes of a manifest, one folder each: several workers, shards for a scheduler;
    /// finished takes are skipped, interrupted ones resumed
    Batch(batch::Args),
    /// Error per joint and per frame of one or more runs against a capture's ground truth
    Eval(eval::Args),
    /// The accuracy suite: film every clip of a folder, track it, one table of errors per clip
    EvalSuite(eval_suite::Args),
    /// Synthesise a capture (camera images and plates), segment and track it, evaluate it, draw it
    Demo(demo::Args),
    /// Time per stage, per iteration and per frame on a capture, CPU and Vulkan in one run
    Bench(bench::Args),
    /// Segment a capture's images or videos against a background (its plates, or one from the
    /// recording) and write the masks
    Segment(segment::Args),
    /// Fit the subject's height to the first frames' silhouettes and write a body file
    FitBody(fit_body::Args),
    /// Write a run's motion as BVH, CSV and TRC (track does this too)
    Export(export::Args),
    /// Write a run's viewer: one HTML file that plays the skeleton among the cameras, with the
    /// camera pictures, the model's outline and each frame's fit (and the truth of a synthetic
    /// capture)
    View(view::Args),
    /// List the Vulkan devices (the index or a part of the name goes to --device)
    Devices,
    /// The long explanations, by topic (setup, commands, batch, library, capture, method, engine,
    /// numbers): what each setting does and why
    Guide(guide::Args),
    /// Print a shell's completion script (bash, zsh, fish, elvish, powershell) to stdout, e.g.
    /// `vk-posetrack completions bash > ~/.local/share/bash-completion/completions/vk-posetrack`
    Completions {
        /// The shell
        shell: clap_complete::Shell,
    },
    /// Print the manual page (roff) to stdout, or write one page per command into a folder, e.g.
    /// `vk-posetrack man | man -l -`
    Man {
        /// Write vk-posetrack.1 and vk-posetrack-<command>.1 into this folder (made if absent;
        /// existing pages are refused unless --force)
        #[arg(long)]
        out: Option<std::path::PathBuf>,
        /// Replace pages that exist in --out
        #[arg(long)]
        force: bool,
    },
}

pub fn run() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Synth(a) => synth::run(a),
        Command::Track(a) => track::run(a),
        Command::Batch(a) => batch::run(a),
        Command::Eval(a) => eval::run(a),
        Command::EvalSuite(a) => eval_suite::run(a),
        Command::Demo(a) => demo::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Export(a) => export::run(a),
        Command::FitBody(a) => fit_body::run(a),
        Command::Segment(a) => segment::run(a),
        Command::View(a) => view::run(a),
        Command::Guide(a) => guide::run(a),
        Command::Completions { shell } => {
            // Into memory first: clap_complete panics where its writer fails (a closed pipe).
            let mut script = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "vk-posetrack", &mut script);
            to_stdout(&script)
        }
        Command::Man { out, force } => man(out.as_deref(), force),
        Command::Devices => {
            for d in vk_posetrack::vulkan::list_devices()? {
                println!("{d}");
            }
            Ok(())
        }
    }
}

/// Writes `bytes` to stdout; a reader that stopped early (`| head`) is not an error.
fn to_stdout(bytes: &[u8]) -> anyhow::Result<()> {
    use std::io::Write;
    match std::io::stdout().lock().write_all(bytes) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

/// `man`: the page of the program to stdout, or every command's page into `out`.
fn man(out: Option<&std::path::Path>, force: bool) -> anyhow::Result<()> {
    let cmd = Cli::command();
    let Some(dir) = out else {
        let mut page = Vec::new();
        clap_mangen::Man::new(cmd).render(&mut page)?;
        return to_stdout(&page);
    };
    let mut commands = vec![("vk-posetrack.1".to_string(), cmd.clone())];
    for sub in cmd.get_subcommands().filter(|s| s.get_name() != "help") {
        let name = sub.get_name();
        commands.push((
            format!("vk-posetrack-{name}.1"),
            sub.clone().display_name(format!("vk-posetrack-{name}")).bin_name(format!("vk-posetrack {name}")),
        ));
    }
    let mut pages = Vec::new();
    for (name, page) in commands {
        let mut bytes = Vec::new();
        clap_mangen::Man::new(page).render(&mut bytes)?;
        pages.push((name, bytes));
    }
    vk_posetrack::error::write_files(dir, &pages, force)?;
    println!("manual pages -> {}", dir.display());
    Ok(())
}

/// The library's settings that its messages name in backticks (`refine_cameras`), each set by
/// the flag of the same name (`--refine-cameras`): the one place where settings meet flags.
const SETTINGS: &[&str] = &[
    "backend",
    "c1",
    "c2",
    "cameras",
    "device",
    "devices",
    "force",
    "fps",
    "images",
    "keypoints",
    "levels",
    "limb_steps",
    "noise",
    "offsets",
    "out",
    "refine_cameras",
    "resume",
    "seg_threshold",
    "segment_on",
    "shards",
    "truth",
    "units",
    "w_scale",
    "w_stop",
    "workers",
    "x_first",
    "x_later",
];

/// `message` (the library's) with each setting of [`SETTINGS`] it names in backticks written as
/// its flag, for a user of the command line.
pub fn flags_in(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(start) = rest.find('`') {
        let Some(len) = rest[start + 1..].find('`') else { break };
        let name = &rest[start + 1..start + 1 + len];
        out.push_str(&rest[..start]);
        if SETTINGS.contains(&name) {
            out.push_str("--");
            out.push_str(&name.replace('_', "-"));
        } else {
            out.push_str(&rest[start..start + len + 2]);
        }
        rest = &rest[start + len + 2..];
    }
    out.push_str(rest);
    out
}

/// Parses a frame range `A..B` (end exclusive).
pub fn parse_range(s: &str) -> Result<std::ops::Range<usize>, String> {
    vk_posetrack::capture::parse_range(s)
}

/// A progress bar on stderr (hidden when stderr is not a terminal).
pub fn bar(len: usize, what: &str) -> indicatif::ProgressBar {
    let b = indicatif::ProgressBar::new(len as u64);
    b.set_style(
        indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {msg} ({elapsed}, eta {eta})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    b.set_prefix(what.to_string());
    b
}

#[cfg(test)]
mod help_tests {
    use super::*;

    /// Every flag of every command says what it does, and the long commands' flags sit under
    /// headings (engine, search, capture, segmentation, keypoints, output, ...).
    #[test]
    fn every_flag_is_described_and_track_and_batch_have_headings() {
        let mut missing = Vec::new();
        let mut unheaded = Vec::new();
        for sub in Cli::command().get_subcommands() {
            for arg in sub.get_arguments().filter(|a| !matches!(a.get_id().as_str(), "help" | "version")) {
                if arg.get_help().is_none_or(|h| h.to_string().trim().is_empty()) {
                    missing.push(format!("{} {}", sub.get_name(), arg.get_id()));
                }
                if ["track", "batch"].contains(&sub.get_name()) && !arg.is_positional() && arg.get_help_heading().is_none() {
                    unheaded.push(format!("{} --{}", sub.get_name(), arg.get_id()));
                }
            }
        }
        assert!(missing.is_empty(), "flags without a help text: {missing:?}");
        assert!(unheaded.is_empty(), "flags without a heading: {unheaded:?}");
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn settings_named_by_the_library_are_written_as_flags() {
        assert_eq!(super::flags_in("`refine_cameras` needs `keypoints` DIR"), "--refine-cameras needs --keypoints DIR");
        // Other names in backticks (cameras, commands) and a lone backtick stay as they are.
        assert_eq!(super::flags_in("camera `cam01`: see `segment`, and ` alone"), "camera `cam01`: see `segment`, and ` alone");
        assert_eq!(super::flags_in("(pass `force` to replace it)"), "(pass --force to replace it)");
    }
}

/// The exit status of a run whose model fits the silhouettes worse than `--min-iou`.
pub const EXIT_BELOW_MIN_IOU: u8 = 3;

/// The error of a finished run under `--min-iou`: its outputs are written, its status is
/// [`EXIT_BELOW_MIN_IOU`].
#[derive(Debug)]
pub struct BelowMinIou(pub String);

impl std::fmt::Display for BelowMinIou {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BelowMinIou {}

/// `Err(BelowMinIou)` where `r`'s model IoU (the mean over the cameras) is under `min`.
pub fn check_min_iou(r: &vk_posetrack::record::TrackResult, min: Option<f64>) -> anyhow::Result<()> {
    let Some(min) = min else { return Ok(()) };
    let (verdict, mean) = vk_posetrack::record::Verdict::of(r.view_fit.as_deref().unwrap_or_default());
    if mean < min {
        return Err(BelowMinIou(format!(
            "model IoU {mean:.2} (the mean over the cameras, verdict {}) is under --min-iou {min}",
            verdict.name()
        ))
        .into());
    }
    Ok(())
}

/// A number from 0 to 1.
pub fn unit_interval(s: &str) -> Result<f64, String> {
    let x: f64 = s.trim().parse().map_err(|_| format!("`{s}`: not a number"))?;
    if x.is_finite() && (0.0..=1.0).contains(&x) {
        Ok(x)
    } else {
        Err(format!("`{s}`: must lie between 0 and 1"))
    }
}
