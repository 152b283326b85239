//! Smoothing a tracked motion before it is exported: zero-lag low-pass filters on the DOF
//! trajectories (the angles unwrapped first), so that the joints recomputed from the filtered
//! poses keep the bones' lengths. A per-frame search puts its jitter into every frame; the field
//! filters before inverse kinematics as a rule.
//!
//! The default is Pose2Sim's (its `Config.toml`, `[filtering]`: `type = 'butterworth'`, order 4,
//! `cut_off_frequency = 6` Hz), the cut-off Winter recommends for gait ("Biomechanics and Motor
//! Control of Human Movement", 4th ed., 2009, section 3.4): a second-order Butterworth section
//! run forward and backward (fourth order, no phase lag), as `scipy.signal.filtfilt` does, over
//! the trajectories padded by odd reflection at both ends.

use crate::body::skeleton::{Param, Pose, DOFS, NUM_DOFS};
use serde::{Deserialize, Serialize};

/// Which filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FilterKind {
    None,
    /// Zero-lag Butterworth low-pass of `order` (2 or 4) at `cutoff_hz`.
    #[default]
    Butterworth,
    /// A Gaussian kernel whose response is 1/sqrt(2) at `cutoff_hz`.
    Gaussian,
    /// The median of `window` frames: removes outliers (a frame's wrong fit), keeps steps.
    Median,
}

crate::choices::named_choices!(FilterKind, "filter", { None => "none", Butterworth => "butterworth", Gaussian => "gaussian", Median => "median" });

/// A filter and its settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Filter {
    pub kind: FilterKind,
    pub cutoff_hz: f64,
    pub order: u32,
    pub window: usize,
}

impl Default for Filter {
    fn default() -> Self {
        Filter { kind: FilterKind::default(), cutoff_hz: 6.0, order: 4, window: 5 }
    }
}

impl Filter {
    /// Checks the settings against the motion's frame rate: a cut-off below its Nyquist rate, an
    /// order of 2 or 4, an odd window of 3 to 99 frames.
    pub fn check(&self, fps: f64) -> Result<(), String> {
        let nyquist = fps / 2.0;
        match self.kind {
            FilterKind::None => Ok(()),
            FilterKind::Butterworth | FilterKind::Gaussian
                if !(self.cutoff_hz.is_finite() && self.cutoff_hz > 0.0 && self.cutoff_hz < nyquist) =>
            {
                Err(format!("cut-off {} Hz: must lie between 0 and half the frame rate ({nyquist} Hz)", self.cutoff_hz))
            }
            FilterKind::Butterworth if !matches!(self.order, 2 | 4) => {
                Err(format!("filter order {}: 2 or 4 (forward and backward, each pass half of it)", self.order))
            }
            FilterKind::Median if !(self.window % 2 == 1 && (3..=99).contains(&self.window)) => {
                Err(format!("median window {}: an odd number of frames, 3 to 99", self.window))
            }
            _ => Ok(()),
        }
    }

    /// The fewest frames it is applied to: one period of the cut-off (a window for the median);
    /// a shorter take is exported as tracked.
    pub fn min_frames(&self, fps: f64) -> usize {
        match self.kind {
            FilterKind::None => 0,
            FilterKind::Median => self.window,
            _ => (fps / self.cutoff_hz).ceil() as usize + 1,
        }
    }

    /// What it is, for a line and a file.
    pub fn describe(&self) -> String {
        match self.kind {
            FilterKind::None => "none".into(),
            FilterKind::Butterworth => format!("butterworth, order {}, zero-lag, cut-off {} Hz", self.order, self.cutoff_hz),
            FilterKind::Gaussian => format!("gaussian, zero-lag, cut-off {} Hz", self.cutoff_hz),
            FilterKind::Median => format!("median of {} frames", self.window),
        }
    }

    /// `poses` filtered at `fps`; `None` where the filter is `none` or the take too short
    /// ([`Filter::min_frames`]). The settings must have passed [`Filter::check`].
    pub fn apply(&self, poses: &[Pose], fps: f64) -> Option<Vec<Pose>> {
        if self.kind == FilterKind::None || poses.len() < self.min_frames(fps).max(2) {
            return None;
        }
        let mut out = poses.to_vec();
        for d in 0..NUM_DOFS {
            let mut x: Vec<f64> = poses.iter().map(|p| p[d] as f64).collect();
            if !matches!(DOFS[d].param, Param::Translate(_)) {
                unwrap(&mut x);
            }
            let y = match self.kind {
                FilterKind::Butterworth => butterworth(&x, self.cutoff_hz / fps, self.order / 2),
                FilterKind::Gaussian => gaussian(&x, self.cutoff_hz / fps),
                FilterKind::Median => median(&x, self.window),
                FilterKind::None => unreachable!("returned above"),
            };
            for (p, v) in out.iter_mut().zip(y) {
                p[d] = v as f32;
            }
        }
        Some(out)
    }
}

/// Removes the jumps of a full turn between frames.
pub fn unwrap(x: &mut [f64]) {
    use std::f64::consts::{PI, TAU};
    for i in 1..x.len() {
        let d = x[i] - x[i - 1];
        x[i] -= TAU * (d / TAU).round() * f64::from(d.abs() > PI);
    }
}

/// `x` extended by `pad` samples at each end, reflected about its end points (odd reflection:
/// a trend goes on, as `filtfilt` pads).
fn padded(x: &[f64], pad: usize) -> Vec<f64> {
    let (n, pad) = (x.len(), pad.min(x.len() - 1));
    let head = (1..=pad).rev().map(|i| 2.0 * x[0] - x[i]);
    let tail = (1..=pad).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]);
    head.chain(x.iter().copied()).chain(tail).collect()
}

/// One pass of a Butterworth low-pass of order `n` (1 or 2) at `fc` cycles per frame, its state
/// at rest on the first sample.
fn butter_pass(x: &[f64], fc: f64, n: u32) -> Vec<f64> {
    // Bilinear transform with the cut-off prewarped.
    let k = (std::f64::consts::PI * fc).tan();
    let (b, a): ([f64; 3], [f64; 3]) = if n == 1 {
        let g = k / (1.0 + k);
        ([g, g, 0.0], [1.0, (k - 1.0) / (k + 1.0), 0.0])
    } else {
        let s2 = std::f64::consts::SQRT_2;
        let norm = 1.0 / (1.0 + s2 * k + k * k);
        let b0 = k * k * norm;
        ([b0, 2.0 * b0, b0], [1.0, 2.0 * (k * k - 1.0) * norm, (1.0 - s2 * k + k * k) * norm])
    };
    let (mut x1, mut x2, mut y1, mut y2) = (x[0], x[0], x[0], x[0]);
    x.iter()
        .map(|&v| {
            let y = b[0] * v + b[1] * x1 + b[2] * x2 - a[1] * y1 - a[2] * y2;
            (x2, x1, y2, y1) = (x1, v, y1, y);
            y
        })
        .collect()
}

/// Zero-lag Butterworth: a pass of order `n` forward, then backward, over `x` padded at both ends.
pub fn butterworth(x: &[f64], fc: f64, n: u32) -> Vec<f64> {
    let pad = 3 * (2 * n as usize + 1);
    let p = padded(x, pad);
    let mut y = butter_pass(&p, fc, n);
    y.reverse();
    let mut y = butter_pass(&y, fc, n);
    y.reverse();
    let cut = (p.len() - x.len()) / 2;
    y[cut..cut + x.len()].to_vec()
}

/// A Gaussian kernel whose frequency response exp(-(2 pi f sigma)^2 / 2) is 1/sqrt(2) at `fc`
/// cycles per frame, truncated at 4 sigma, over `x` padded at both ends.
pub fn gaussian(x: &[f64], fc: f64) -> Vec<f64> {
    let sigma = std::f64::consts::LN_2.sqrt() / (2.0 * std::f64::consts::PI * fc);
    let half = (4.0 * sigma).ceil() as usize;
    let w: Vec<f64> = (0..=2 * half).map(|i| (-((i as f64 - half as f64) / sigma).powi(2) / 2.0).exp()).collect();
    let total: f64 = w.iter().sum();
    let p = padded(x, half);
    let cut = (p.len() - x.len()) / 2;
    (0..x.len())
        .map(|i| {
            let c = i + cut;
            // Where the padding is shorter than the kernel (a short take), the kernel is cut and
            // renormalised.
            let (lo, hi) = (c.saturating_sub(half), (c + half).min(p.len() - 1));
            let (s, t) = (lo..=hi).fold((0.0, 0.0), |(s, t), j| {
                let wj = w[j + half - c];
                (s + wj * p[j], t + wj)
            });
            if t > 0.0 {
                s / t
            } else {
                s / total
            }
        })
        .collect()
}

/// The median of `window` frames around each, the window shrunk at the ends.
pub fn median(x: &[f64], window: usize) -> Vec<f64> {
    let half = window / 2;
    (0..x.len())
        .map(|i| {
            let r = half.min(i).min(x.len() - 1 - i);
            let mut v = x[i - r..=i + r].to_vec();
            v.sort_by(f64::total_cmp);
            v[r]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic noise in [-1, 1].
    fn noise(i: usize) -> f64 {
        ((i as f64 * 12.9898).sin() * 43758.5453).rem_euclid(1.0) * 2.0 - 1.0
    }

    #[test]
    fn a_slow_sinusoid_comes_back_through_noise() {
        // 1 Hz at 60 fps with noise of 0.2 of its amplitude (uniform): each filter at 6 Hz gives
        // the sinusoid back within 0.15 (median of 5: 0.25) and removes half the noise's rms or
        // more (measured: 0.42, 0.48 and, for the median, 0.65 of it).
        let fps = 60.0;
        let truth: Vec<f64> = (0..240).map(|i| (2.0 * std::f64::consts::PI * i as f64 / fps).sin()).collect();
        let noisy: Vec<f64> = truth.iter().enumerate().map(|(i, t)| t + 0.2 * noise(i)).collect();
        let rms = |y: &[f64]| (y.iter().zip(&truth).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / y.len() as f64).sqrt();
        let before = rms(&noisy);
        for (name, y, bound, share) in [
            ("butterworth", butterworth(&noisy, 6.0 / fps, 2), 0.15, 0.5),
            ("gaussian", gaussian(&noisy, 6.0 / fps), 0.15, 0.55),
            ("median", median(&noisy, 5), 0.25, 0.7),
        ] {
            // Away from the ends: there odd reflection pivots on the last sample, noise and all
            // (as `filtfilt`'s padding does).
            let worst = y.iter().zip(&truth).skip(10).take(220).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            eprintln!("{name}: worst {worst:.3}, rms {:.3} of the noise's {before:.3}", rms(&y));
            assert!(worst < bound, "{name}: {worst} from the sinusoid");
            assert!(rms(&y) < share * before, "{name}: rms {} of the noise's {before}", rms(&y));
        }
    }

    #[test]
    fn a_step_rings_no_more_than_the_filters_theory_and_has_no_lag() {
        // A second-order Butterworth section overshoots a step by exp(-pi) = 4.3 % (its damping
        // 1/sqrt(2)); run forward and backward, each side of the step sees at most that. The
        // zero-lag step is centred: half-way at the step itself.
        let x: Vec<f64> = (0..200).map(|i| if i < 100 { 0.0 } else { 1.0 }).collect();
        let y = butterworth(&x, 6.0 / 60.0, 2);
        let (hi, lo) = (y.iter().copied().fold(f64::MIN, f64::max), y.iter().copied().fold(f64::MAX, f64::min));
        let theory = (-std::f64::consts::PI).exp();
        assert!(hi - 1.0 <= theory && -lo <= theory, "overshoot {} and {}", hi - 1.0, -lo);
        assert!(hi - 1.0 > 0.001, "a Butterworth rings a little: {}", hi - 1.0);
        assert!((y[99] + y[100] - 1.0).abs() < 0.05, "centred: {} {}", y[99], y[100]);
        // The median keeps a step whole; the Gaussian does not overshoot at all.
        assert_eq!(median(&x, 5), x);
        let g = gaussian(&x, 6.0 / 60.0);
        assert!(g.iter().all(|v| (-1e-12..=1.0 + 1e-12).contains(v)));
    }

    #[test]
    fn a_turn_is_unwrapped_and_settings_are_checked() {
        let mut x = vec![3.0, 3.1, -3.1, -3.0];
        unwrap(&mut x);
        assert!((x[2] - (2.0 * std::f64::consts::PI - 3.1)).abs() < 1e-12 && x[3] > x[2]);
        let f = Filter::default();
        assert!(f.check(25.0).is_ok());
        assert!(Filter { cutoff_hz: 13.0, ..f }.check(25.0).is_err());
        assert!(Filter { cutoff_hz: f64::NAN, ..f }.check(25.0).is_err());
        assert!(Filter { order: 3, ..f }.check(25.0).is_err());
        assert!(Filter { kind: FilterKind::Median, window: 4, ..f }.check(25.0).is_err());
        // Shorter than one period of the cut-off: left as tracked.
        assert!(f.apply(&[[0.0; NUM_DOFS]; 4], 25.0).is_none());
        assert!(f.apply(&[[0.0; NUM_DOFS]; 6], 25.0).is_some());
    }
}
