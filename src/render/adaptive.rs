//! Whitted's adaptive supersampling: trace the corners of every pixel; where they differ by
//! more than a threshold, split the pixel in four and recurse, up to `MAX_LEVEL` levels.
//! Corner colours depend only on their image position, so results are deterministic. A
//! sample is a colour and its coverage (`w`), both refined alike.

use glam::Vec4;

/// Subdivision depth limit: a pixel is split into at most 4^MAX_LEVEL sub-squares.
pub const MAX_LEVEL: u32 = 4;

/// Colours at the pixel corners of a tile, `(x1 − x0 + 1) × (y1 − y0 + 1)` of them.
pub struct CornerGrid {
    x0: u32,
    y0: u32,
    stride: u32,
    colors: Vec<Vec4>,
}

impl CornerGrid {
    pub fn trace(x0: u32, y0: u32, x1: u32, y1: u32, mut sample: impl FnMut(f32, f32) -> Vec4) -> Self {
        let stride = x1 - x0 + 1;
        let mut colors = Vec::with_capacity((stride * (y1 - y0 + 1)) as usize);
        for y in y0..=y1 {
            for x in x0..=x1 {
                colors.push(sample(x as f32, y as f32));
            }
        }
        CornerGrid { x0, y0, stride, colors }
    }

    fn at(&self, x: u32, y: u32) -> Vec4 {
        self.colors[((y - self.y0) * self.stride + (x - self.x0)) as usize]
    }
}

fn spread(c: &[Vec4; 4]) -> f32 {
    let lo = c[0].min(c[1]).min(c[2]).min(c[3]);
    let hi = c[0].max(c[1]).max(c[2]).max(c[3]);
    (hi - lo).max_element()
}

/// The colour of pixel `(x, y)`.
pub fn pixel(grid: &CornerGrid, x: u32, y: u32, threshold: f32, sample: &mut impl FnMut(f32, f32) -> Vec4) -> Vec4 {
    let c = [
        grid.at(x, y),
        grid.at(x + 1, y),
        grid.at(x, y + 1),
        grid.at(x + 1, y + 1),
    ];
    square(x as f32, y as f32, 1.0, c, 0, threshold, sample)
}

/// A square at `(x, y)` of side `size` with corner colours `c` (top-left, top-right,
/// bottom-left, bottom-right).
fn square(
    x: f32,
    y: f32,
    size: f32,
    c: [Vec4; 4],
    level: u32,
    threshold: f32,
    sample: &mut impl FnMut(f32, f32) -> Vec4,
) -> Vec4 {
    if level >= MAX_LEVEL || spread(&c) <= threshold {
        return 0.25 * (c[0] + c[1] + c[2] + c[3]);
    }
    let h = 0.5 * size;
    let top = sample(x + h, y);
    let left = sample(x, y + h);
    let mid = sample(x + h, y + h);
    let right = sample(x + size, y + h);
    let bottom = sample(x + h, y + size);
    let l = level + 1;
    0.25 * (square(x, y, h, [c[0], top, left, mid], l, threshold, sample)
        + square(x + h, y, h, [top, c[1], mid, right], l, threshold, sample)
        + square(x, y + h, h, [left, mid, c[2], bottom], l, threshold, sample)
        + square(x + h, y + h, h, [mid, right, bottom, c[3]], l, threshold, sample))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_regions_take_only_the_corners() {
        let mut calls = 0;
        let grid = CornerGrid::trace(0, 0, 2, 2, |_, _| Vec4::ONE);
        let c = pixel(&grid, 1, 1, 0.01, &mut |_, _| {
            calls += 1;
            Vec4::ONE
        });
        assert_eq!((c, calls), (Vec4::ONE, 0));
    }

    #[test]
    fn an_edge_is_refined_towards_its_true_coverage() {
        // A vertical edge at x = 0.3 inside pixel (0, 0): the true coverage of "white" is 0.7.
        let f = |x: f32, _y: f32| if x >= 0.3 { Vec4::ONE } else { Vec4::ZERO };
        let grid = CornerGrid::trace(0, 0, 1, 1, f);
        let c = pixel(&grid, 0, 0, 0.1, &mut |x, y| f(x, y));
        assert!((c.x - 0.7).abs() < 0.07, "{c:?}");
    }
}
