//! The environments' pictures, as gymnasium's `render_mode="rgb_array"`
//! draws them, rasterised directly at the observation size.
//!
//! [`raster`] is the rasteriser (supersampled, CPU-independent bytes); the
//! scene files place gymnasium's shapes. [`Frame`] renders any [`Env`].

mod mountain_car;
mod pendulum;
pub mod raster;

pub use mountain_car::mountain_car;
pub use pendulum::pendulum;
pub use raster::{Canvas, Rgb, Shape};

use super::Env;

/// Renders an environment's picture at a fixed size, reusing its buffers.
#[derive(Debug, Clone)]
pub struct Frame {
    width: usize,
    height: usize,
    canvas: Canvas,
    rgb: Vec<u8>,
}

impl Frame {
    /// A renderer of `width` × `height` RGB frames.
    pub fn new(width: usize, height: usize) -> Self {
        Frame { width, height, canvas: Canvas::new(), rgb: vec![0; 3 * width * height] }
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Draws `env`'s current picture; returns it as row-major RGB bytes.
    pub fn render(&mut self, env: &dyn Env) -> &[u8] {
        env.draw(&mut self.canvas);
        self.canvas.rasterise(self.width, self.height, &mut self.rgb);
        &self.rgb
    }
}
