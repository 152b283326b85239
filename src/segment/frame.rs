//! A frame's camera pictures handed to a backend that segments them where it tracks (the Vulkan
//! backend, on its device: `vulkan::segment`), so that the silhouettes never leave it; and what
//! the backend says back of each silhouette, all the tracker asks of one it does not hold.

use super::person::PersonArea;
use super::{BackgroundModel, SegmentConfig};
use image::RgbImage;
use std::sync::Arc;

/// Where a tracked take's pictures are segmented.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SegmentOn {
    /// On the CPU, one view per thread, in the thread that reads frames ahead of the search: the
    /// default, as it is hidden behind the search there, where the device's stages, fast as they
    /// are, run between the search's submissions (BENCHMARKS.md, "Segmentation on the device":
    /// the demo's 100 frames on an H100 took 12.2 s on the device against 10.8 s so).
    #[default]
    Cpu,
    /// On the Vulkan backend's device, the silhouettes never leaving it.
    Device,
}

crate::choices::named_choices!(SegmentOn, "segmentation place", { Cpu => "cpu", Device => "device" });

/// One camera's picture of the frame, with the person's area where keypoints saw him; or its
/// silhouette already, where that is the person's mask and not the picture's ([`super::from_mask`],
/// made where the frame is read, ahead of the search).
pub enum Picture {
    /// `gain`: the lighting's against the background ([`super::lighting_gain`]), found ahead too.
    Image {
        img: Arc<RgbImage>,
        person: Option<PersonArea>,
        gain: f32,
    },
    Silhouette(crate::silhouette::Bitmask),
}

/// A frame's pictures, one per camera in calibration order, with each camera's background and
/// the settings to segment them with ([`super::segment`]'s).
pub struct PictureFrame {
    pub pictures: Vec<Picture>,
    pub backgrounds: Vec<Arc<BackgroundModel>>,
    pub cfg: SegmentConfig,
}

/// What a silhouette left on the device is to the host: its size, count and box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MaskSummary {
    pub width: u32,
    pub height: u32,
    pub count: u64,
    /// The box `(x0, y0, x1, y1)` of its pixels, inclusive; `None` where it is empty.
    pub bbox: Option<(u32, u32, u32, u32)>,
}

impl MaskSummary {
    /// The summary of a mask on the host.
    pub fn of(m: &crate::silhouette::Bitmask) -> MaskSummary {
        MaskSummary { width: m.width, height: m.height, count: m.count(), bbox: m.bounding_box() }
    }

    /// Whether the silhouette reaches the picture's border ([`crate::silhouette::Bitmask::touches_border`]):
    /// its box does.
    pub fn touches_border(&self) -> bool {
        self.bbox.is_some_and(|(x0, y0, x1, y1)| x0 == 0 || y0 == 0 || x1 + 1 == self.width || y1 + 1 == self.height)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::silhouette::Bitmask;

    #[test]
    fn the_summary_touches_the_border_as_the_mask_does() {
        let mut rng = rand_mt::Mt19937GenRand32::new(3);
        for _ in 0..200 {
            let (w, h) = (1 + rng.next_u32() % 40, 1 + rng.next_u32() % 30);
            let mut m = Bitmask::new(w, h);
            for _ in 0..rng.next_u32() % 4 {
                m.set(rng.next_u32() % w, rng.next_u32() % h);
            }
            assert_eq!(MaskSummary::of(&m).touches_border(), m.touches_border(), "{w}x{h}");
        }
    }
}
