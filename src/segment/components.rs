//! Connected components (8-neighbour) of a mask, and the filter that keeps the large ones: the
//! subject, and a limb that segmentation cut off from it, but not blobs of noise.

use crate::silhouette::Bitmask;

/// Component label per pixel (0 = background, labels from 1) and each label's area.
pub fn label(m: &Bitmask) -> (Vec<u32>, Vec<u64>) {
    let (w, h) = (m.width as usize, m.height as usize);
    let mut labels = vec![0u32; w * h];
    let mut areas = vec![0u64]; // label 0
    let mut stack = Vec::new();
    for start in 0..w * h {
        if labels[start] != 0 || !m.get((start % w) as u32, (start / w) as u32) {
            continue;
        }
        let l = areas.len() as u32;
        let mut area = 0;
        labels[start] = l;
        stack.push(start);
        while let Some(i) = stack.pop() {
            area += 1;
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            for (dx, dy) in [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)] {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                    continue;
                }
                let j = ny as usize * w + nx as usize;
                if labels[j] == 0 && m.get(nx as u32, ny as u32) {
                    labels[j] = l;
                    stack.push(j);
                }
            }
        }
        areas.push(area);
    }
    (labels, areas)
}

/// The components whose area is at least `share` of the largest one's.
pub fn keep_large(m: &Bitmask, share: f32) -> Bitmask {
    let (labels, areas) = label(m);
    keep_labels(m, &labels, &areas, share, &vec![true; areas.len()])
}

/// As [`keep_large`], among the components that reach into `person` (where a detector saw him):
/// a lit patch of floor or a screen away from him is not him, however large. Where no
/// component reaches into it (a missed detection), as [`keep_large`].
pub fn keep_large_near(m: &Bitmask, share: f32, person: &Bitmask) -> Bitmask {
    let (labels, areas) = label(m);
    let mut near = vec![false; areas.len()];
    for (i, &l) in labels.iter().enumerate() {
        if l > 0 && !near[l as usize] && person.get(i as u32 % m.width, i as u32 / m.width) {
            near[l as usize] = true;
        }
    }
    if !near.iter().any(|&n| n) {
        near.iter_mut().for_each(|n| *n = true);
    }
    keep_labels(m, &labels, &areas, share, &near)
}

/// The components among `candidate` whose area is at least `share` of the largest candidate's.
fn keep_labels(m: &Bitmask, labels: &[u32], areas: &[u64], share: f32, candidate: &[bool]) -> Bitmask {
    let largest = areas.iter().zip(candidate).filter(|(_, &c)| c).map(|(&a, _)| a).max().unwrap_or(0);
    let keep: Vec<bool> =
        areas.iter().enumerate().map(|(l, &a)| l > 0 && candidate[l] && a as f64 >= share as f64 * largest as f64).collect();
    let mut out = Bitmask::new(m.width, m.height);
    for (i, &l) in labels.iter().enumerate() {
        if keep[l as usize] {
            out.set(i as u32 % m.width, i as u32 / m.width);
        }
    }
    out
}

/// `m` with its holes filled where they lie in `within`: the pixels of `within` that belong to a
/// background component of `m` not touching the picture's border. Only the box around `within`
/// (one pixel wider) is searched, as a hole's pixels to fill lie in it: a hole that reaches out of
/// that box counts as open, the safe side. The box is a small part of the picture, where the
/// whole picture's background would cost more than the rest of the segmentation.
pub fn fill_holes(m: &Bitmask, within: &Bitmask) -> Bitmask {
    let mut out = m.clone();
    let Some((bx0, by0, bx1, by1)) = within.bounding_box() else { return out };
    let (x0, y0) = (bx0.saturating_sub(1), by0.saturating_sub(1));
    let (x1, y1) = ((bx1 + 1).min(m.width - 1), (by1 + 1).min(m.height - 1));
    let (w, h) = (x1 - x0 + 1, y1 - y0 + 1);
    let mut back = Bitmask::new(w, h);
    for y in 0..h {
        for x in 0..w {
            if !m.get(x0 + x, y0 + y) {
                back.set(x, y);
            }
        }
    }
    let (labels, areas) = label(&back);
    // A component on the box's edge reaches the picture's border or leaves the box.
    let mut open = vec![false; areas.len()];
    for (i, &l) in labels.iter().enumerate() {
        let (x, y) = (i as u32 % w, i as u32 / w);
        if x == 0 || y == 0 || x + 1 == w || y + 1 == h {
            open[l as usize] = true;
        }
    }
    for (i, &l) in labels.iter().enumerate() {
        let (x, y) = (x0 + i as u32 % w, y0 + i as u32 / w);
        if l > 0 && !open[l as usize] && within.get(x, y) {
            out.set(x, y);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diagonal_pixels_join_and_small_blobs_go() {
        let mut m = Bitmask::new(20, 10);
        for y in 0..5 {
            m.set_span(y, 0, 5); // 25 px
        }
        m.set(5, 5); // touches the block's corner: same component
        m.set_span(8, 10, 13); // 3 px: a separate blob
        m.set_span(9, 17, 20); // 3 px
        let (_, areas) = label(&m);
        assert_eq!(areas[1..], [26, 3, 3]);
        let kept = keep_large(&m, 0.2);
        assert_eq!(kept.count(), 26);
        assert!(kept.get(5, 5) && !kept.get(10, 8));
        assert_eq!(keep_large(&m, 0.0), m);
    }

    #[test]
    fn a_blob_away_from_the_person_goes_however_large() {
        // The person (20 px) inside his area, and a patch of floor twice his size away from it.
        let mut m = Bitmask::new(40, 10);
        for y in 0..4 {
            m.set_span(y, 0, 5);
        }
        m.set_span(5, 2, 5); // a hand cut off from him, in his area: 3 px, 15 % of him
        for y in 0..4 {
            m.set_span(y, 20, 30);
        }
        let mut person = Bitmask::new(40, 10);
        for y in 0..7 {
            person.set_span(y, 0, 6);
        }
        let kept = keep_large_near(&m, 0.1, &person);
        assert_eq!(kept.count(), 23);
        assert!(kept.get(0, 0) && kept.get(4, 5) && !kept.get(25, 2));
        // Without the area the patch is the largest, and the person goes instead.
        assert!(keep_large(&m, 0.6).get(25, 2) && !keep_large(&m, 0.6).get(0, 0));
        // An area that no component reaches leaves the plain filter.
        let mut elsewhere = Bitmask::new(40, 10);
        elsewhere.set(39, 9);
        assert_eq!(keep_large_near(&m, 0.1, &elsewhere), keep_large(&m, 0.1));
    }

    #[test]
    fn holes_fill_inside_the_area_only_and_open_gaps_stay() {
        // A ring of 10x10 with a 6x6 hole, and a U open to the border at the bottom.
        let mut m = Bitmask::new(30, 12);
        for y in 0..10 {
            m.set_span(y, 0, 10);
            m.set_span(y, 20, 30);
        }
        let mut hole = 0;
        for y in 2..8 {
            for x in 2..8 {
                m.words[(y * m.stride) as usize] &= !(1 << x);
                hole += 1;
            }
            m.words[(y * m.stride) as usize] &= !((0b111111) << 22);
        }
        for y in 8..12 {
            m.words[(y * m.stride) as usize] &= !((0b111111) << 22);
        }
        // The area covers all of the ring's hole but one column, and the U's gap.
        let mut within = Bitmask::new(30, 12);
        for y in 0..12 {
            within.set_span(y, 0, 7);
            within.set_span(y, 20, 30);
        }
        let f = fill_holes(&m, &within);
        assert_eq!(f.count(), m.count() + hole - 6, "the hole but its column outside the area");
        assert!(f.get(4, 4) && !f.get(7, 4) && !f.get(24, 4), "the U's gap reaches the border: not a hole");
        assert_eq!(fill_holes(&m, &Bitmask::new(30, 12)), m);
    }
}
