//! gymnasium's MountainCarContinuous picture: a 600 × 400 surface showing
//! positions [−1.2, 0.6] and heights sin(3x)·0.45 + 0.55, the track as an
//! anti-aliased polyline through 100 points, the car (40 × 20, tilted by
//! cos(3x) rad, 10 px above the track), two grey wheels and the goal's flag.
//!
//! Pixel conventions as in the pendulum's scene: truncated vertices at pixel
//! centres grown by ½, a circle of radius r as a disc of r + ½, and the 1-px
//! anti-aliased line (Xiaolin Wu's, one pixel of ink per step along its major
//! axis) as a segment of half-width ½·max(|dx|, |dy|)/length.

use super::raster::{Canvas, Rgb, Shape};
use crate::math;

const WIDTH: f64 = 600.0;
const HEIGHT: f64 = 400.0;
const MIN_POSITION: f64 = -1.2;
const MAX_POSITION: f64 = 0.6;
const GOAL_POSITION: f64 = 0.45;
const TRACK_POINTS: usize = 100;
const BLACK: Rgb = [0, 0, 0];
const WHEEL: Rgb = [128, 128, 128];
const FLAG: Rgb = [204, 204, 0];

fn height(x: f64) -> f64 {
    math::sin(3.0 * x) * 0.45 + 0.55
}

/// Paints the car at `position`.
pub fn mountain_car(canvas: &mut Canvas, position: f64) {
    canvas.begin(WIDTH, HEIGHT, [255; 3]);
    let scale = WIDTH / (MAX_POSITION - MIN_POSITION);
    let flip = |x: f64, y: f64| (x + 0.5, HEIGHT - (y + 0.5));
    let at = |x: f64, y: f64| flip(x.trunc(), y.trunc());

    // numpy's linspace: start + i·step, the last point exactly the stop.
    let step = (MAX_POSITION - MIN_POSITION) / (TRACK_POINTS - 1) as f64;
    let point = |i: usize| {
        let x = if i == TRACK_POINTS - 1 { MAX_POSITION } else { i as f64 * step + MIN_POSITION };
        flip((x - MIN_POSITION) * scale, height(x) * scale)
    };
    for i in 0..TRACK_POINTS - 1 {
        let (a, b) = (point(i), point(i + 1));
        let (dx, dy) = ((b.0 - a.0).abs(), (b.1 - a.1).abs());
        let half_width = 0.5 * dx.max(dy) / (dx * dx + dy * dy).sqrt();
        canvas.paint(Shape::Segment { a, b, half_width }, BLACK);
    }

    let clearance = 10.0;
    let angle = math::cos(3.0 * position);
    let (sin, cos) = (math::sin(angle), math::cos(angle));
    let base = ((position - MIN_POSITION) * scale, clearance + height(position) * scale);
    let rotate = |x: f64, y: f64| (x * cos - y * sin + base.0, x * sin + y * cos + base.1);
    let (car_w, car_h) = (40.0, 20.0);
    let (l, r, t, b) = (-car_w / 2.0, car_w / 2.0, car_h, 0.0);
    let vertices = [(l, b), (l, t), (r, t), (r, b)]
        .iter()
        .map(|&(x, y)| {
            let (x, y) = rotate(x, y);
            at(x, y)
        })
        .collect();
    canvas.paint(Shape::Polygon { vertices, grow: 0.5 }, BLACK);
    let wheel_radius = (car_h / 2.5).trunc() + 0.5;
    for x in [car_w / 4.0, -car_w / 4.0] {
        let (cx, cy) = rotate(x, 0.0);
        let (cx, cy) = at(cx, cy);
        canvas.paint(Shape::Disc { cx, cy, r: wheel_radius }, WHEEL);
    }

    let flag_x = ((GOAL_POSITION - MIN_POSITION) * scale).trunc();
    let flag_y1 = (height(GOAL_POSITION) * scale).trunc();
    let flag_y2 = flag_y1 + 50.0;
    // gymnasium's vline fills the column's pixels from y1 to y2 inclusive.
    canvas.paint(Shape::Rect { x0: flag_x, y0: HEIGHT - flag_y2 - 1.0, x1: flag_x + 1.0, y1: HEIGHT - flag_y1 }, BLACK);
    let flag = [(flag_x, flag_y2), (flag_x, flag_y2 - 10.0), (flag_x + 25.0, flag_y2 - 5.0)];
    canvas.paint(Shape::Polygon { vertices: flag.iter().map(|&(x, y)| at(x, y)).collect(), grow: 0.5 }, FLAG);
}
