//! `rlsweep frames`: what a pixel agent would see — one test episode of a run
//! spec drawn at the observation size, as a PNG per step and one animated PNG.
//!
//! A pixel run's pictures are its observations: `pixels.size`, grey when the
//! run's are, one per agent step (every `pixels.action_repeat` environment steps).
//!
//! The episode is the run's first test episode (its initial state from the
//! run's test generator) acted in by the run's agent as initialised, before
//! any training: the pictures, not the policy, are the point.

use crate::agents::{self, ActionBounds};
use crate::envs;
use crate::envs::render::Frame;
use crate::error::Error;
use crate::rng::{self, Stream};
use crate::spec::RunSpec;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Milliseconds a frame of the animation shows: gymnasium's 30 frames per second.
const FRAME_DELAY_MS: u16 = 33;

/// What [`write_test_episode`] wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// One PNG per picture: the reset's, then one after every step.
    pub frames: Vec<PathBuf>,
    /// The animated PNG of all of them.
    pub animation: PathBuf,
}

/// Draws the first test episode of `spec` (at most `max_steps` steps) at
/// `width` × `height` pixels into `out` (`frame_NNNN.png`, `episode.png`).
pub fn write_test_episode(
    spec: &RunSpec,
    out: &Path,
    width: usize,
    height: usize,
    max_steps: usize,
) -> Result<Written, Error> {
    let io = |path: &Path| {
        let path = path.to_owned();
        move |e: std::io::Error| Error::Io { path, source: e }
    };
    std::fs::create_dir_all(out).map_err(io(out))?;
    let mut env = envs::observed(spec);
    let bounds = ActionBounds { low: env.action_low().to_vec(), high: env.action_high().to_vec() };
    let agent = agents::make(spec, env.observation_dim(), bounds, &mut rng::stream(spec.seed, Stream::Init));
    let mut obs = env.reset(&mut rng::stream(spec.seed, Stream::Test));
    // A pixel run's pictures are its observations' (their size, grey or not, one per agent step).
    let pixels = spec.pixel_settings();
    let (width, height) = pixels.map_or((width, height), |p| (p.size, p.size));
    let color = if pixels.is_some_and(|p| p.grayscale) { png::ColorType::Grayscale } else { png::ColorType::Rgb };
    let mut frame = Frame::new(width, height);
    let mut picture = |env: &dyn envs::Env| match env.picture() {
        Some(seen) => seen.to_vec(),
        None => frame.render(env).to_vec(),
    };
    let mut pictures = vec![picture(env.as_ref())];
    for _ in 0..max_steps {
        let step = env.step(&agent.act(&obs));
        pictures.push(picture(env.as_ref()));
        obs = step.observation;
        if step.terminated || step.truncated {
            break;
        }
    }
    let mut frames = Vec::with_capacity(pictures.len());
    for (i, rgb) in pictures.iter().enumerate() {
        let path = out.join(format!("frame_{i:04}.png"));
        write_png(&path, (width, height, color), std::slice::from_ref(rgb)).map_err(io(&path))?;
        frames.push(path);
    }
    let animation = out.join("episode.png");
    write_png(&animation, (width, height, color), &pictures).map_err(io(&animation))?;
    Ok(Written { frames, animation })
}

/// A PNG of one picture (RGB or grey), or an animated PNG (APNG) of several, looping.
fn write_png(
    path: &Path,
    (width, height, color): (usize, usize, png::ColorType),
    pictures: &[Vec<u8>],
) -> std::io::Result<()> {
    let file = BufWriter::new(File::create(path)?);
    let mut encoder = png::Encoder::new(file, width as u32, height as u32);
    encoder.set_color(color);
    encoder.set_depth(png::BitDepth::Eight);
    if pictures.len() > 1 {
        encoder.set_animated(pictures.len() as u32, 0).map_err(std::io::Error::other)?;
        encoder.set_frame_delay(FRAME_DELAY_MS, 1000).map_err(std::io::Error::other)?;
    }
    let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
    for rgb in pictures {
        writer.write_image_data(rgb).map_err(std::io::Error::other)?;
    }
    writer.finish().map_err(std::io::Error::other)
}
