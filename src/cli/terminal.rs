//! How a take talks to its user on stderr: a progress bar on a terminal; elsewhere (a batch, a
//! log file, a scheduler's job) plain progress lines, one every [`PLAIN_EVERY`] and at the last
//! frame, so that a long run says how far it is; with `--quiet` only warnings.

use std::time::{Duration, Instant};
use vk_posetrack::record::FrameResult;
use vk_posetrack::take::Events;

/// How often a plain progress line is printed where stderr is not a terminal.
pub const PLAIN_EVERY: Duration = Duration::from_secs(30);

/// The progress bar (or plain lines) and the messages of a take.
pub struct Terminal {
    bar: Option<indicatif::ProgressBar>,
    what: String,
    quiet: bool,
    /// When the last plain progress line was printed (`None`: none yet).
    last_line: Option<Instant>,
    started: Instant,
    /// Frames done before this run (a resumed one), so the rate counts this run's frames only.
    resumed: usize,
}

impl Terminal {
    pub fn new(what: &str) -> Terminal {
        Terminal::with(what, false)
    }

    /// With `quiet`, only the lines that are warnings are said, and no progress.
    pub fn with(what: &str, quiet: bool) -> Terminal {
        Terminal { bar: None, what: what.to_string(), quiet, last_line: None, started: Instant::now(), resumed: 0 }
    }

    fn plain(&self) -> bool {
        self.bar.as_ref().is_none_or(|b| b.is_hidden())
    }
}

impl Events for Terminal {
    fn message(&mut self, line: &str) {
        if self.quiet && !line.starts_with("warning") {
            return;
        }
        let line = &super::flags_in(line);
        match &self.bar {
            // Above the bar; a hidden bar (no terminal) prints nothing, so then plainly.
            Some(b) if !b.is_hidden() => b.println(line),
            _ => eprintln!("{line}"),
        }
    }

    fn start(&mut self, total: usize, resumed: usize) {
        (self.started, self.resumed) = (Instant::now(), resumed);
        if !self.quiet {
            let b = super::bar(total, &self.what);
            b.set_position(resumed as u64);
            self.bar = Some(b);
        }
        if resumed > 0 {
            self.message(&format!("resuming after frame {resumed} of {total}"));
        }
    }

    fn frame(&mut self, done: usize, total: usize, r: &FrameResult) {
        if self.quiet {
            return;
        }
        if let Some(b) = &self.bar {
            b.set_position(done as u64);
            b.set_message(format!("fitness {:.3}, {} it, {:.2} s", r.fitness, r.iterations, r.seconds));
        }
        let due = self.last_line.is_none_or(|t| t.elapsed() >= PLAIN_EVERY) || done == total;
        if self.plain() && due {
            self.last_line = Some(Instant::now());
            let per = self.started.elapsed().as_secs_f64() / (done - self.resumed).max(1) as f64;
            let left = per * (total - done) as f64;
            eprintln!(
                "{}: frame {done} of {total} ({:.0} %), fitness {:.3}, {} iterations; {per:.1} s/frame, about {} left",
                self.what,
                100.0 * done as f64 / total.max(1) as f64,
                r.fitness,
                r.iterations,
                humantime::format_duration(Duration::from_secs(left.round() as u64))
            );
        }
    }
}

impl Drop for Terminal {
    fn drop(&mut self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
