//! Binary morphology with a square structuring element, separable into a pass along rows and one
//! along columns, each a sliding count over a window. Pixels outside the image are ignored (not
//! counted as background), so a subject cut by the image border is not eaten from the border.

use crate::silhouette::Bitmask;

/// One separable pass: a pixel is set when the count of set pixels in its window (clipped to the
/// image) is at least 1 (`all = false`, dilation) or equals the window's size (`all`, erosion).
fn pass(src: &[u8], w: usize, h: usize, r: usize, horizontal: bool, all: bool) -> Vec<u8> {
    let mut out = vec![0u8; src.len()];
    let (len, lines) = if horizontal { (w, h) } else { (h, w) };
    let at = |line: usize, i: usize| if horizontal { line * w + i } else { i * w + line };
    for line in 0..lines {
        let mut count = 0usize;
        // Window [i - r, i + r]: add the entering pixel, drop the leaving one.
        for i in 0..r.min(len) {
            count += src[at(line, i)] as usize;
        }
        for i in 0..len {
            if i + r < len {
                count += src[at(line, i + r)] as usize;
            }
            if i > r {
                count -= src[at(line, i - r - 1)] as usize;
            }
            let size = (i + r).min(len - 1) + 1 - i.saturating_sub(r);
            out[at(line, i)] = if all { (count == size) as u8 } else { (count > 0) as u8 };
        }
    }
    out
}

fn apply(m: &Bitmask, r: u32, all: bool) -> Bitmask {
    if r == 0 {
        return m.clone();
    }
    let (w, h) = (m.width as usize, m.height as usize);
    let px: Vec<u8> = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).map(|(x, y)| m.get(x as u32, y as u32) as u8).collect();
    let rows = pass(&px, w, h, r as usize, true, all);
    let both = pass(&rows, w, h, r as usize, false, all);
    let mut out = Bitmask::new(m.width, m.height);
    for (i, &v) in both.iter().enumerate() {
        if v != 0 {
            out.set((i % w) as u32, (i / w) as u32);
        }
    }
    out
}

pub fn erode(m: &Bitmask, r: u32) -> Bitmask {
    apply(m, r, true)
}

pub fn dilate(m: &Bitmask, r: u32) -> Bitmask {
    apply(m, r, false)
}

/// Erosion then dilation: removes anything narrower than 2r + 1 pixels.
pub fn open(m: &Bitmask, r: u32) -> Bitmask {
    dilate(&erode(m, r), r)
}

/// Dilation then erosion: fills gaps narrower than 2r + 1 pixels.
pub fn close(m: &Bitmask, r: u32) -> Bitmask {
    erode(&dilate(m, r), r)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The definition, pixel by pixel.
    fn naive(m: &Bitmask, r: i64, all: bool) -> Bitmask {
        let mut out = Bitmask::new(m.width, m.height);
        let (w, h) = (m.width as i64, m.height as i64);
        for y in 0..h {
            for x in 0..w {
                let win = (-r..=r)
                    .flat_map(|dy| (-r..=r).map(move |dx| (x + dx, y + dy)))
                    .filter(|&(a, b)| a >= 0 && b >= 0 && a < w && b < h)
                    .map(|(a, b)| m.get(a as u32, b as u32));
                let v = if all { win.into_iter().all(|b| b) } else { win.into_iter().any(|b| b) };
                if v {
                    out.set(x as u32, y as u32);
                }
            }
        }
        out
    }

    #[test]
    fn matches_the_definition() {
        let mut rng = rand_mt::Mt19937GenRand32::new(7);
        let mut m = Bitmask::new(37, 23);
        for y in 0..23 {
            for x in 0..37 {
                if rng.next_u32() % 3 != 0 {
                    m.set(x, y);
                }
            }
        }
        for r in [1, 2, 4] {
            assert_eq!(erode(&m, r), naive(&m, r as i64, true), "erode {r}");
            assert_eq!(dilate(&m, r), naive(&m, r as i64, false), "dilate {r}");
        }
    }

    #[test]
    fn open_removes_specks_and_close_fills_holes() {
        let mut m = Bitmask::new(30, 30);
        for y in 5..25 {
            m.set_span(y, 5, 25);
        }
        let mut holed = m.clone();
        holed.words[(15 * holed.stride) as usize] &= !(1 << 15);
        holed.set(1, 1);
        assert_eq!(close(&open(&holed, 1), 1), m);
    }
}
