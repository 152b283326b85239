//! eval's pictures, as the paper's Fig. 3: the error per joint (mean bar, max tick) and the error
//! per frame, drawn by plotters into a pixel buffer and written as PNG. Text is DejaVu Sans,
//! embedded, so plots look the same on a machine without fonts.

use crate::body::skeleton::{JOINT_NAMES, TABLE3_JOINTS};
use crate::error::{Error, Result};
use crate::eval::Evaluation;
use image::RgbImage;
use plotters::coord::ranged1d::SegmentValue;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// The files [`write_plots`] writes.
pub const FILES: [&str; 2] = ["error_per_joint.png", "error_per_frame.png"];

const SIZE: (u32, u32) = (900, 560);
const FONT: &str = "sans-serif";
const MEAN: RGBColor = RGBColor(50, 100, 180);
const MAX: RGBColor = RGBColor(200, 60, 40);

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font shipped by the dejavu crate.
        if plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_err() {
            unreachable!("DejaVu Sans parses");
        }
    });
}

/// Draws with `f` on a white canvas of [`SIZE`].
fn draw(f: impl FnOnce(&DrawingArea<BitMapBackend, plotters::coord::Shift>) -> Result<(), String>) -> Result<RgbImage, String> {
    register_font();
    let (w, h) = SIZE;
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        f(&root)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(RgbImage::from_raw(w, h, buf).expect("buffer of the canvas's size"))
}

/// Horizontal bars, one per joint of the paper's Table 3, top to bottom: the mean error as a bar,
/// the largest as a tick.
pub fn error_per_joint(e: &Evaluation) -> Result<RgbImage, String> {
    let names: Vec<&str> = TABLE3_JOINTS.iter().rev().map(|&j| JOINT_NAMES[j]).collect();
    let xmax = names.iter().map(|n| e.joints[*n].max_cm).fold(1.0, f64::max) * 1.1;
    draw(|root| {
        let title = format!("Error per joint over {} frame(s) x {} run(s): mean {:.2} cm", e.frames.len(), e.runs, e.mean_cm);
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, 22))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(96)
            .build_cartesian_2d(0.0..xmax, (0..names.len()).into_segmented())
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .bold_line_style(BLACK.mix(0.15))
            .light_line_style(TRANSPARENT)
            .y_labels(names.len())
            .y_label_formatter(&|v| match v {
                SegmentValue::CenterOf(i) => names.get(*i).map_or(String::new(), |n| n.to_string()),
                _ => String::new(),
            })
            .x_desc("error (cm)")
            .label_style((FONT, 15))
            .draw()
            .map_err(|e| e.to_string())?;
        let band = |i: usize, a: f64, b: f64| [(a, SegmentValue::Exact(i)), (b, SegmentValue::Exact(i + 1))];
        chart
            .draw_series(names.iter().enumerate().map(|(i, n)| {
                let mut r = Rectangle::new(band(i, 0.0, e.joints[*n].mean_cm), MEAN.filled());
                r.set_margin(5, 5, 0, 0);
                r
            }))
            .map_err(|e| e.to_string())?
            .label("mean")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], MEAN.filled()));
        let tick = xmax / 300.0;
        chart
            .draw_series(names.iter().enumerate().map(|(i, n)| {
                let m = e.joints[*n].max_cm;
                let mut r = Rectangle::new(band(i, m - tick, m + tick), MAX.filled());
                r.set_margin(2, 2, 0, 0);
                r
            }))
            .map_err(|e| e.to_string())?
            .label("max")
            .legend(|(x, y)| Rectangle::new([(x + 6, y - 6), (x + 9, y + 6)], MAX.filled()));
        chart.configure_series_labels().label_font((FONT, 15)).border_style(BLACK).background_style(WHITE).draw().map_err(|e| e.to_string())
    })
}

/// The mean error of the 16 joints in each frame, with the overall mean as a flat line.
pub fn error_per_frame(e: &Evaluation) -> Result<RgbImage, String> {
    let n = e.frames.len();
    let ymax = e.frames.iter().copied().fold(1.0, f64::max) * 1.15;
    draw(|root| {
        let mut chart = ChartBuilder::on(root)
            .caption(format!("Error per frame (mean of the 16 joints), {} run(s)", e.runs), (FONT, 22))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..(n.max(2) - 1) as f64, 0.0..ymax)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .bold_line_style(BLACK.mix(0.15))
            .light_line_style(TRANSPARENT)
            .x_labels(n.clamp(2, 16))
            .x_label_formatter(&|x| if x.fract() == 0.0 { format!("{x:.0}") } else { String::new() })
            .x_desc("frame")
            .y_desc("error (cm)")
            .label_style((FONT, 15))
            .draw()
            .map_err(|e| e.to_string())?;
        let pts: Vec<(f64, f64)> = e.frames.iter().enumerate().map(|(i, &y)| (i as f64, y)).collect();
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), MEAN.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label("per frame")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], MEAN.stroke_width(2)));
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, MEAN.filled()))).map_err(|e| e.to_string())?;
        let mean = e.frames.iter().sum::<f64>() / n.max(1) as f64;
        chart
            .draw_series(LineSeries::new([(0.0, mean), ((n.max(2) - 1) as f64, mean)], MAX.stroke_width(1)))
            .map_err(|e| e.to_string())?
            .label(format!("mean {mean:.2} cm"))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], MAX.stroke_width(1)));
        chart.configure_series_labels().label_font((FONT, 15)).border_style(BLACK).background_style(WHITE).draw().map_err(|e| e.to_string())
    })
}

/// Writes [`FILES`] into `dir` (created if missing); existing ones are replaced only with `force`.
pub fn write_plots(e: &Evaluation, dir: &Path, force: bool) -> Result<Vec<PathBuf>> {
    if e.joints.is_empty() {
        return Err(Error::Usage("plots need the capture's ground truth".into()));
    }
    let paths: Vec<PathBuf> = FILES.iter().map(|f| dir.join(f)).collect();
    if let Some(p) = paths.iter().find(|p| p.exists() && !force) {
        return Err(Error::invalid(p, "already exists (pass `force` to replace it)"));
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    for (p, img) in paths.iter().zip([error_per_joint(e), error_per_frame(e)]) {
        let img = img.map_err(|m| Error::invalid(p, format!("drawing the plot failed: {m}")))?;
        crate::error::write_atomic(p, &crate::overlay::png_bytes(&img))?;
    }
    Ok(paths)
}
