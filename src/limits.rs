//! The ranges the numbers read from a flag or a file must lie in before any work, and the one
//! check of them: a value must be finite (a NaN fails every comparison, so it fails here), within
//! its physical range, and so finite in the f32 the shaders and the PSO compute in. The message
//! gives the value and the range; the caller names the flag or the file and the field.

/// Frame rates, frames per second: from a time-lapse's to a high-speed camera's.
pub const FPS: (f64, f64) = (0.1, 1000.0);
/// A focal length or principal point coordinate, pixels.
pub const PIXELS: (f64, f64) = (1e-3, 1e7);
/// A lens distortion coefficient: OpenCV's k and p of a real lens are within a few units.
pub const DISTORTION: (f64, f64) = (-100.0, 100.0);
/// A length of the body, metres.
pub const BODY_M: (f64, f64) = (1e-3, 2.0);

/// `value` where it is finite and within `lo..=hi`; else ``value: need lo to hi``.
pub fn check(value: f64, (lo, hi): (f64, f64)) -> Result<f64, String> {
    if value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(format!("{}: need {lo} to {hi}", shown(value)))
    }
}

/// `value` as a person reads it: 1e-300, not three hundred zeros.
pub fn shown(value: f64) -> String {
    if value == 0.0 || !value.is_finite() || (1e-4..1e9).contains(&value.abs()) {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}

/// A frame rate ([`FPS`]).
pub fn fps(value: f64) -> Result<f64, String> {
    check(value, FPS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_is_not_a_number_in_range_is_refused() {
        for bad in [f64::NAN, f64::INFINITY, -f64::INFINITY, 0.0, -25.0, 1e-320, 1e308] {
            assert!(fps(bad).is_err(), "{bad}");
        }
        assert_eq!(fps(25.0), Ok(25.0));
        assert_eq!(check(-1000.0, DISTORTION).unwrap_err(), "-1000: need -100 to 100");
    }
}
