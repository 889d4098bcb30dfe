//! A supersampling rasteriser for the few shapes gymnasium's classic-control
//! scenes are made of, drawn straight at the observation size.
//!
//! Coordinates are the scene's screen pixels (gymnasium's 500 × 500 or
//! 600 × 400 surface) as a continuous plane, x right and y *down* (the picture
//! as gymnasium returns it, after its vertical flip); pixel (i, j) covers
//! [i, i + 1) × [j, j + 1). Each output pixel takes `SAMPLES × SAMPLES` samples
//! on a fixed grid inside the source area it covers; a sample takes the colour
//! of the topmost shape containing it, the pixel the rounded mean. Only
//! addition, subtraction, multiplication, division and square roots in f64
//! (IEEE-exact everywhere) and integer sums are used, so a frame's bytes are
//! the same on every CPU.

/// Samples along each axis of an output pixel.
pub const SAMPLES: usize = 8;

/// An RGB colour.
pub type Rgb = [u8; 3];

/// A shape of a scene, in screen pixels.
#[derive(Debug, Clone)]
pub enum Shape {
    /// A convex polygon (vertices in either winding), grown by `grow` pixels
    /// along every edge's normal.
    Polygon { vertices: Vec<(f64, f64)>, grow: f64 },
    /// The disc of radius `r` around (`cx`, `cy`).
    Disc { cx: f64, cy: f64, r: f64 },
    /// The points within `half_width` of the segment from `a` to `b`.
    Segment { a: (f64, f64), b: (f64, f64), half_width: f64 },
    /// The axis-aligned rectangle [x0, x1) × [y0, y1).
    Rect { x0: f64, y0: f64, x1: f64, y1: f64 },
    /// gymnasium's `clockwise.png` torque arrow (an open ring with an
    /// arrowhead, 329 × 312 px in the file) stretched onto the square of side
    /// `side` whose top-left corner is (`x0`, `y0`), mirrored left–right when
    /// `mirrored` (the counter-clockwise arrow).
    TorqueArrow { x0: f64, y0: f64, side: f64, mirrored: bool },
}

// The arrow as measured on gymnasium's clockwise.png (file pixels, y down): a ring
// about (173.2, 156.05) between radii 146 and 156.5, open in the upper left
// (x < 170.5 and y < 170), and a triangular head pointing up on its left end.
const ARROW_FILE_W: f64 = 329.0;
const ARROW_FILE_H: f64 = 312.0;
const ARROW_CENTRE: (f64, f64) = (173.2, 156.05);
const ARROW_R_IN: f64 = 146.0;
const ARROW_R_OUT: f64 = 156.5;
const ARROW_OPEN_X: f64 = 170.5;
const ARROW_OPEN_Y: f64 = 170.0;
const ARROW_HEAD: [(f64, f64); 3] = [(21.5, 110.0), (0.0, 170.0), (45.0, 170.0)];

impl Shape {
    /// The shape's bounding box (x0, y0, x1, y1).
    fn bounds(&self) -> Bounds {
        match self {
            Shape::Polygon { vertices, grow } => {
                let mut b = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
                for &(x, y) in vertices {
                    b = (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y));
                }
                // A grown corner lies within grow·√2 of its vertex for the right angles
                // used here; 2·grow covers any corner of 60° or more.
                let g = 2.0 * grow;
                (b.0 - g, b.1 - g, b.2 + g, b.3 + g)
            }
            Shape::Disc { cx, cy, r } => (cx - r, cy - r, cx + r, cy + r),
            Shape::Segment { a, b, half_width: h } => {
                (a.0.min(b.0) - h, a.1.min(b.1) - h, a.0.max(b.0) + h, a.1.max(b.1) + h)
            }
            Shape::Rect { x0, y0, x1, y1 } => (*x0, *y0, *x1, *y1),
            Shape::TorqueArrow { x0, y0, side, .. } => (*x0, *y0, x0 + side, y0 + side),
        }
    }

    /// Whether the point (x, y) lies in the shape.
    fn contains(&self, x: f64, y: f64) -> bool {
        match self {
            Shape::Polygon { vertices, grow } => in_convex(vertices, *grow, x, y),
            Shape::Disc { cx, cy, r } => {
                let (dx, dy) = (x - cx, y - cy);
                dx * dx + dy * dy <= r * r
            }
            Shape::Segment { a, b, half_width } => {
                let (ex, ey) = (b.0 - a.0, b.1 - a.1);
                let (px, py) = (x - a.0, y - a.1);
                let len2 = ex * ex + ey * ey;
                let t = if len2 > 0.0 { ((px * ex + py * ey) / len2).clamp(0.0, 1.0) } else { 0.0 };
                let (dx, dy) = (px - t * ex, py - t * ey);
                dx * dx + dy * dy <= half_width * half_width
            }
            Shape::Rect { x0, y0, x1, y1 } => x >= *x0 && x < *x1 && y >= *y0 && y < *y1,
            Shape::TorqueArrow { x0, y0, side, mirrored } => {
                let mut u = (x - x0) / side * ARROW_FILE_W;
                if *mirrored {
                    u = ARROW_FILE_W - u;
                }
                let v = (y - y0) / side * ARROW_FILE_H;
                in_arrow(u, v)
            }
        }
    }
}

/// The point in the arrow, in the file's pixels.
fn in_arrow(u: f64, v: f64) -> bool {
    let (du, dv) = (u - ARROW_CENTRE.0, v - ARROW_CENTRE.1);
    let d2 = du * du + dv * dv;
    let in_ring =
        (ARROW_R_IN * ARROW_R_IN..=ARROW_R_OUT * ARROW_R_OUT).contains(&d2) && !(u < ARROW_OPEN_X && v < ARROW_OPEN_Y);
    in_ring || in_convex(&ARROW_HEAD, 0.0, u, v)
}

/// The point within `grow` of the inside of every edge of a convex polygon.
fn in_convex(vertices: &[(f64, f64)], grow: f64, x: f64, y: f64) -> bool {
    let n = vertices.len();
    // The winding's sign: positive area means the inside is left of each edge in
    // these y-down coordinates' cross product.
    let mut area = 0.0;
    for i in 0..n {
        let (a, b) = (vertices[i], vertices[(i + 1) % n]);
        area += a.0 * b.1 - b.0 * a.1;
    }
    let sign = if area >= 0.0 { 1.0 } else { -1.0 };
    (0..n).all(|i| {
        let (a, b) = (vertices[i], vertices[(i + 1) % n]);
        let (ex, ey) = (b.0 - a.0, b.1 - a.1);
        let cross = sign * (ex * (y - a.1) - ey * (x - a.0));
        cross >= -grow * (ex * ex + ey * ey).sqrt()
    })
}

/// A bounding box (x0, y0, x1, y1).
type Bounds = (f64, f64, f64, f64);

/// A scene to draw: a background and shapes in painting order. Reused from
/// frame to frame, so drawing allocates nothing once warm.
#[derive(Debug, Clone)]
pub struct Canvas {
    width: f64,
    height: f64,
    background: Rgb,
    shapes: Vec<(Shape, Rgb, Bounds)>,
    live: Vec<usize>,
}

impl Canvas {
    /// An empty canvas; [`Canvas::begin`] sets its size.
    pub fn new() -> Self {
        Canvas { width: 1.0, height: 1.0, background: [255; 3], shapes: Vec::new(), live: Vec::new() }
    }

    /// Starts a scene of `width` × `height` screen pixels filled with `background`.
    pub fn begin(&mut self, width: f64, height: f64, background: Rgb) {
        self.width = width;
        self.height = height;
        self.background = background;
        self.shapes.clear();
    }

    /// Paints `shape` in `colour` over what is there.
    pub fn paint(&mut self, shape: Shape, colour: Rgb) {
        let bounds = shape.bounds();
        self.shapes.push((shape, colour, bounds));
    }

    /// Draws the scene at `w` × `h` pixels into `out` (row-major RGB, `3·w·h` bytes).
    pub fn rasterise(&mut self, w: usize, h: usize, out: &mut [u8]) {
        assert_eq!(out.len(), 3 * w * h, "a {w} × {h} RGB frame has {} bytes", 3 * w * h);
        let (px, py) = (self.width / w as f64, self.height / h as f64);
        let n = (SAMPLES * SAMPLES) as u32;
        for row in 0..h {
            let (y0, y1) = (row as f64 * py, (row + 1) as f64 * py);
            for col in 0..w {
                let (x0, x1) = (col as f64 * px, (col + 1) as f64 * px);
                self.live.clear();
                for (k, (_, _, b)) in self.shapes.iter().enumerate() {
                    if b.0 < x1 && b.2 >= x0 && b.1 < y1 && b.3 >= y0 {
                        self.live.push(k);
                    }
                }
                let pixel = &mut out[3 * (row * w + col)..3 * (row * w + col) + 3];
                if self.live.is_empty() {
                    pixel.copy_from_slice(&self.background);
                    continue;
                }
                let mut sum = [0u32; 3];
                for i in 0..SAMPLES {
                    let y = (row as f64 + (i as f64 + 0.5) / SAMPLES as f64) * py;
                    for j in 0..SAMPLES {
                        let x = (col as f64 + (j as f64 + 0.5) / SAMPLES as f64) * px;
                        let colour = self
                            .live
                            .iter()
                            .rev()
                            .map(|&k| &self.shapes[k])
                            .find(|(shape, _, _)| shape.contains(x, y))
                            .map_or(self.background, |(_, c, _)| *c);
                        for (s, c) in sum.iter_mut().zip(colour) {
                            *s += u32::from(c);
                        }
                    }
                }
                for (p, s) in pixel.iter_mut().zip(sum) {
                    *p = ((s + n / 2) / n) as u8;
                }
            }
        }
    }
}

impl Default for Canvas {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn coverage(shape: Shape, w: usize, h: usize) -> Vec<u8> {
        let mut canvas = Canvas::new();
        canvas.begin(w as f64, h as f64, [255; 3]);
        canvas.paint(shape, [0; 3]);
        let mut out = vec![0; 3 * w * h];
        canvas.rasterise(w, h, &mut out);
        out.chunks(3).map(|p| 255 - p[0]).collect()
    }

    #[test]
    fn a_pixel_inside_a_shape_is_its_colour_and_one_outside_the_background() {
        let c = coverage(Shape::Rect { x0: 2.0, y0: 1.0, x1: 5.0, y1: 3.0 }, 8, 4);
        for (k, &v) in c.iter().enumerate() {
            let (x, y) = (k % 8, k / 8);
            let inside = (2..5).contains(&x) && (1..3).contains(&y);
            assert_eq!(v, if inside { 255 } else { 0 }, "pixel ({x}, {y})");
        }
    }

    #[test]
    fn a_half_covered_pixel_is_half_grey() {
        // Half the samples black, half white: 127.5 rounds to 128, 127 below white.
        let c = coverage(Shape::Rect { x0: 0.0, y0: 0.0, x1: 1.5, y1: 1.0 }, 2, 1);
        assert_eq!(c, vec![255, 127]);
    }

    #[test]
    fn a_disc_covers_its_area_and_a_polygon_of_either_winding_its_own() {
        let disc: u32 =
            coverage(Shape::Disc { cx: 16.0, cy: 16.0, r: 10.0 }, 32, 32).iter().map(|&v| u32::from(v)).sum();
        let area = f64::from(disc) / 255.0;
        assert!((area - std::f64::consts::PI * 100.0).abs() < 3.0, "disc area {area}");
        let square = [(4.0, 4.0), (12.0, 4.0), (12.0, 12.0), (4.0, 12.0)];
        let reversed: Vec<_> = square.iter().rev().copied().collect();
        let a = coverage(Shape::Polygon { vertices: square.to_vec(), grow: 0.0 }, 16, 16);
        let b = coverage(Shape::Polygon { vertices: reversed, grow: 0.0 }, 16, 16);
        assert_eq!(a, b);
        assert_eq!(a.iter().filter(|&&v| v == 255).count(), 64);
        let grown = coverage(Shape::Polygon { vertices: square.to_vec(), grow: 1.0 }, 16, 16);
        assert_eq!(grown.iter().filter(|&&v| v == 255).count(), 100);
    }

    #[test]
    fn the_topmost_shape_wins() {
        let mut canvas = Canvas::new();
        canvas.begin(2.0, 1.0, [255; 3]);
        canvas.paint(Shape::Rect { x0: 0.0, y0: 0.0, x1: 2.0, y1: 1.0 }, [10, 20, 30]);
        canvas.paint(Shape::Rect { x0: 1.0, y0: 0.0, x1: 2.0, y1: 1.0 }, [40, 50, 60]);
        let mut out = vec![0; 6];
        canvas.rasterise(2, 1, &mut out);
        assert_eq!(out, vec![10, 20, 30, 40, 50, 60]);
    }
}
