//! gymnasium's Pendulum picture: a 500 × 500 surface showing the world
//! [−2.2, 2.2]², the rod of length 1 and width 0.2 in (204, 77, 77) with round
//! ends, the last action's torque arrow, and the black axle.
//!
//! gymnasium truncates polygon vertices and circle centres to whole pixels and
//! fills a pixel whose centre is covered; its anti-aliased outline adds about
//! half a pixel. So a polygon here has its truncated vertices at pixel centres,
//! grown by ½ pixel, and a circle of gymnasium radius r is a disc of r + ½.

use super::raster::{Canvas, Rgb, Shape};
use crate::math;
use std::f64::consts::FRAC_PI_2;

const SCREEN: f64 = 500.0;
const BOUND: f64 = 2.2;
const ROD: Rgb = [204, 77, 77];
const AXLE: Rgb = [0, 0, 0];
const ARROW: Rgb = [0, 0, 0];

/// Paints the pendulum at angle `theta` (rad, 0 upright, counter-clockwise
/// positive) with the arrow of the last torque `last_u` (none after a reset).
pub fn pendulum(canvas: &mut Canvas, theta: f64, last_u: Option<f32>) {
    canvas.begin(SCREEN, SCREEN, [255; 3]);
    let scale = SCREEN / (BOUND * 2.0);
    let offset = (SCREEN as i64 / 2) as f64;
    let (rod_length, rod_width) = (scale, 0.2 * scale);
    let (sin, cos) = (math::sin(theta + FRAC_PI_2), math::cos(theta + FRAC_PI_2));
    // Surface coordinates (y up before gymnasium's final flip) → picture coordinates.
    let at = |x: f64, y: f64| (x.trunc() + 0.5, SCREEN - (y.trunc() + 0.5));
    let corners = [
        (0.0, -rod_width / 2.0),
        (0.0, rod_width / 2.0),
        (rod_length, rod_width / 2.0),
        (rod_length, -rod_width / 2.0),
    ];
    let vertices = corners.iter().map(|&(x, y)| at(x * cos - y * sin + offset, x * sin + y * cos + offset)).collect();
    canvas.paint(Shape::Polygon { vertices, grow: 0.5 }, ROD);
    let end_radius = (rod_width / 2.0).trunc() + 0.5;
    let (cx, cy) = at(offset, offset);
    canvas.paint(Shape::Disc { cx, cy, r: end_radius }, ROD);
    let (ex, ey) = at(rod_length * cos + offset, rod_length * sin + offset);
    canvas.paint(Shape::Disc { cx: ex, cy: ey, r: end_radius }, ROD);
    if let Some(u) = last_u {
        // smoothscale to a square of int(scale·|u|/2), blitted centred on the axle.
        let side = (scale * f64::from(u.abs()) / 2.0).trunc();
        if side > 0.0 {
            let half = (side as i64 / 2) as f64;
            let (x0, y0) = (offset - half, SCREEN - offset + half - side);
            canvas.paint(Shape::TorqueArrow { x0, y0, side, mirrored: u > 0.0 }, ARROW);
        }
    }
    let axle_radius = (0.05 * scale).trunc() + 0.5;
    canvas.paint(Shape::Disc { cx, cy, r: axle_radius }, AXLE);
}
