//! The smoothing of the exports (`vk_posetrack::filter`), for track, batch and export.

use vk_posetrack::filter::{Filter, FilterKind};

#[derive(clap::Args, Clone, Default)]
#[command(next_help_heading = "Filter")]
pub struct FilterArgs {
    /// Smooth the exported motion: butterworth (zero-lag, the default for track: Pose2Sim's,
    /// order 4 at 6 Hz), gaussian, median or none. poses.json keeps the tracked poses beside the
    /// filtered ones [export: the filter poses.json records; any filter flag given, a filter of
    /// those settings, the others the defaults]
    #[arg(long)]
    pub filter: Option<FilterKind>,
    /// The filter's cut-off frequency in Hz (butterworth, gaussian), below half the frame rate
    /// [default: 6]
    #[arg(long, value_name = "HZ")]
    pub cutoff: Option<f64>,
    /// The Butterworth filter's order, 2 or 4 (half of it forward, half backward) [default: 4]
    #[arg(long)]
    pub filter_order: Option<u32>,
    /// The median filter's window in frames, odd [default: 5]
    #[arg(long, value_name = "FRAMES")]
    pub filter_window: Option<usize>,
}

impl FilterArgs {
    /// The filter these flags make of `base` (what a take or a run's poses.json would use).
    pub fn filter(&self, base: Filter) -> Filter {
        Filter {
            kind: self.filter.unwrap_or(base.kind),
            cutoff_hz: self.cutoff.unwrap_or(base.cutoff_hz),
            order: self.filter_order.unwrap_or(base.order),
            window: self.filter_window.unwrap_or(base.window),
        }
    }

    /// Whether any flag was given.
    pub fn any(&self) -> bool {
        self.filter.is_some() || self.cutoff.is_some() || self.filter_order.is_some() || self.filter_window.is_some()
    }
}
