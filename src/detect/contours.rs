//! Stage 2a: border following (Suzuki & Abe 1985) on a binary image, through
//! `imageproc::contours::find_contours`.
//!
//! Checked against the paper's algorithm: imageproc 0.27 starts an *outer* border only at a
//! foreground pixel whose left neighbour is background *inside* the image (`x > 0`), and a
//! hole border only where `x + 1 < width`; Suzuki & Abe treat the frame outside the image as
//! background. A region touching the left image edge would therefore lose its outer border
//! (or be reported through a wrong start pixel). This wrapper pads the image with a
//! one-pixel background frame before following and shifts the points back, which restores
//! the algorithm as published. The test `region_at_left_edge_keeps_its_border` checks it.

use super::saliency::ByteImage;
use image::GrayImage;

/// One border of an 8-connected foreground region, in pixel coordinates of the binary image.
#[derive(Clone, Debug, PartialEq)]
pub struct Contour {
    /// Border pixels `[u, v]` in following order.
    pub points: Vec<[i32; 2]>,
    /// True for an outer border (foreground region against the enclosing background).
    pub outer: bool,
    /// Index of the parent border in the returned list.
    pub parent: Option<usize>,
}

impl Contour {
    /// Area enclosed by the border polygon (shoelace formula, px^2, non-negative).
    pub fn area(&self) -> f64 {
        let n = self.points.len();
        if n < 3 {
            return 0.0;
        }
        let mut s = 0i64;
        for i in 0..n {
            let [x0, y0] = self.points[i];
            let [x1, y1] = self.points[(i + 1) % n];
            s += i64::from(x0) * i64::from(y1) - i64::from(x1) * i64::from(y0);
        }
        (s as f64).abs() * 0.5
    }

    /// True when a border pixel lies on the edge of a `width x height` image.
    pub fn touches_border(&self, width: usize, height: usize) -> bool {
        self.points
            .iter()
            .any(|&[u, v]| u <= 0 || v <= 0 || u as usize + 1 >= width || v as usize + 1 >= height)
    }

    /// Points as f64 pairs.
    pub fn points_f64(&self) -> Vec<[f64; 2]> {
        self.points
            .iter()
            .map(|&[u, v]| [f64::from(u), f64::from(v)])
            .collect()
    }
}

/// All borders of the foreground (non-zero) regions of a binary image.
//= spec/detector.md#contours
//# Contours MUST be found by Suzuki-Abe border following on the binary image surrounded by
//# background, so that regions touching the image edge keep their borders.
pub fn find_contours(binary: &ByteImage) -> Vec<Contour> {
    let (w, h) = (binary.width, binary.height);
    let pw = w + 2;
    let mut buf = vec![0u8; pw * (h + 2)];
    for (out, row) in buf
        .chunks_exact_mut(pw)
        .skip(1)
        .zip(binary.data.chunks_exact(w))
    {
        for (o, &x) in out[1..=w].iter_mut().zip(row) {
            *o = if x != 0 { 255 } else { 0 };
        }
    }
    let padded = GrayImage::from_raw(pw as u32, h as u32 + 2, buf)
        .expect("buffer of (w + 2) x (h + 2) bytes");
    imageproc::contours::find_contours::<i32>(&padded)
        .into_iter()
        .map(|c| Contour {
            points: c.points.iter().map(|p| [p.x - 1, p.y - 1]).collect(),
            outer: c.border_type == imageproc::contours::BorderType::Outer,
            parent: c.parent,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(rows: &[&str]) -> ByteImage {
        let h = rows.len();
        let w = rows[0].len();
        let data = rows
            .iter()
            .flat_map(|r| r.bytes().map(|b| if b == b'#' { 255 } else { 0 }))
            .collect();
        ByteImage {
            width: w,
            height: h,
            data,
        }
    }

    #[test]
    fn hand_checked_ring() {
        // A 5x5 ring with a one-pixel hole: one outer border of 16 pixels, one hole border.
        let b = img(&[
            ".......", //
            ".#####.", //
            ".#####.", //
            ".##.##.", //
            ".#####.", //
            ".#####.", //
            ".......",
        ]);
        let c = find_contours(&b);
        assert_eq!(c.len(), 2);
        assert!(c[0].outer && !c[1].outer);
        assert_eq!(c[1].parent, Some(0));
        assert_eq!(c[0].points.len(), 16);
        assert_eq!(c[0].points[0], [1, 1]);
        // Hole border (Suzuki & Abe: the 4-connected background hole is bounded by the
        // foreground pixels 4-adjacent to it, followed in 8-connectivity): the four
        // pixels at city-block distance 1 from (3, 3).
        let mut hole = c[1].points.clone();
        hole.sort();
        assert_eq!(hole, vec![[2, 3], [3, 2], [3, 4], [4, 3]]);
        assert_eq!(c[0].area(), 16.0);
    }

    #[test]
    fn region_at_left_edge_keeps_its_border() {
        let b = img(&["##..", "##..", "...."]);
        let c = find_contours(&b);
        assert_eq!(c.len(), 1);
        assert!(c[0].outer);
        let mut p = c[0].points.clone();
        p.sort();
        assert_eq!(p, vec![[0, 0], [0, 1], [1, 0], [1, 1]]);
        assert!(c[0].touches_border(4, 3));
    }
}
