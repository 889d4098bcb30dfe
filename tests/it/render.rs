//! The renderer against gymnasium 1.4.0's own `rgb_array` frames
//! (`tests/data/frames/`, made by `tests/data/frames.py`: gymnasium's full
//! 500 × 500 / 600 × 400 pictures area-downsampled to the observation size).

use rlsweep::envs::render::Frame;
use rlsweep::envs::{Env, MountainCarContinuous, Pendulum, PendulumVersion};

/// Mean absolute difference allowed per channel, in 0–255 levels.
const MAX_MEAN_ABS_DIFF: f64 = 6.0;
const MIN_IOU: f64 = 0.9;

#[derive(Clone)]
struct Fixture {
    file: String,
    env: String,
    width: usize,
    height: usize,
    state: f64,
    last_u: Option<f32>,
}

fn data(path: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/frames").join(path)
}

fn fixtures() -> Vec<Fixture> {
    let text = std::fs::read_to_string(data("index.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|line| {
            let c: Vec<&str> = line.split(',').collect();
            Fixture {
                file: c[0].to_owned(),
                env: c[1].to_owned(),
                width: c[2].parse().unwrap(),
                height: c[3].parse().unwrap(),
                state: c[4].parse().unwrap(),
                last_u: if c[5].is_empty() { None } else { Some(c[5].parse().unwrap()) },
            }
        })
        .collect()
}

/// A binary PPM's pixels.
fn read_ppm(path: &std::path::Path) -> (usize, usize, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap();
    let mut fields = Vec::new();
    let mut at = 0;
    while fields.len() < 4 {
        let end = at + bytes[at..].iter().position(|b| b.is_ascii_whitespace()).unwrap();
        fields.push(std::str::from_utf8(&bytes[at..end]).unwrap().to_owned());
        at = end + 1;
    }
    assert_eq!(fields[0], "P6");
    let (w, h): (usize, usize) = (fields[1].parse().unwrap(), fields[2].parse().unwrap());
    (w, h, bytes[at..].to_vec())
}

fn ours(f: &Fixture) -> Vec<u8> {
    let mut frame = Frame::new(f.width, f.height);
    let env: Box<dyn Env> = match f.env.as_str() {
        "Pendulum-v1" => {
            let mut p = Pendulum::new(PendulumVersion::V1, 200);
            p.reset_to(f.state, 0.0);
            p.set_last_u(f.last_u);
            Box::new(p)
        }
        "MountainCarContinuous-v0" => {
            let mut m = MountainCarContinuous::new(999);
            m.reset_to(f.state, 0.0);
            Box::new(m)
        }
        other => panic!("no such fixture environment {other}"),
    };
    frame.render(env.as_ref()).to_vec()
}

/// The object's pixels. Pendulum: the rod, the one coloured shape (204, 77, 77),
/// where red exceeds green by half the rod's 127. MountainCar: the car, body and
/// grey wheels, whose pixels are darker than 96 of 255 below white (the track, a
/// 1-px line, stays under 60 at these sizes; the half-covered wheel at 64).
fn mask(env: &str, rgb: &[u8]) -> Vec<bool> {
    rgb.chunks(3)
        .map(|p| match env {
            "Pendulum-v1" => i32::from(p[0]) - i32::from(p[1]) >= 64,
            _ => p.iter().map(|&v| 255 - u32::from(v)).sum::<u32>() >= 3 * 96,
        })
        .collect()
}

/// The mean absolute difference per channel and the object mask's IoU of
/// `ours` against the fixture's frame.
fn compare(f: &Fixture, ours: &[u8]) -> (Vec<f64>, f64) {
    let (w, h, theirs) = read_ppm(&data(&f.file));
    assert_eq!((w, h), (f.width, f.height), "{}", f.file);
    let n = (w * h) as f64;
    let mad: Vec<f64> = (0..3)
        .map(|c| (0..w * h).map(|k| (f64::from(ours[3 * k + c]) - f64::from(theirs[3 * k + c])).abs()).sum::<f64>() / n)
        .collect();
    let (a, b) = (mask(&f.env, ours), mask(&f.env, &theirs));
    let inter = a.iter().zip(&b).filter(|(x, y)| **x && **y).count();
    let union = a.iter().zip(&b).filter(|(x, y)| **x || **y).count();
    let iou = inter as f64 / union as f64;
    (mad, iou)
}

#[test]
fn a_frame_of_another_state_fails_the_comparison() {
    // The bounds are tight enough to see a mirrored rod, a car one step of 0.1
    // along the track, or the torque arrow drawn the other way round.
    let all = fixtures();
    let find = |name: &str| all.iter().find(|f| f.file == name).unwrap();
    for (name, state, last_u) in
        [("pendulum_04_64x64.ppm", -1.3, Some(2.0)), ("mountaincarcontinuous_03_64x64.ppm", -0.2, None)]
    {
        let f = find(name);
        let wrong = Fixture { state, last_u, ..f.clone() };
        let (_, iou) = compare(f, &ours(&wrong));
        assert!(iou < MIN_IOU, "{name} at state {state}: IoU {iou:.3} passes");
    }
    let f = find("pendulum_04_64x64.ppm");
    let (mad, _) = compare(f, &ours(&Fixture { last_u: Some(-2.0), ..f.clone() }));
    let (right, _) = compare(f, &ours(f));
    assert!(mad[0] > 2.0 * right[0], "the arrow's direction moves the difference: {mad:?} vs {right:?}");
}

#[test]
fn frames_match_gymnasiums_at_every_fixture_state() {
    let all = fixtures();
    assert!(all.len() >= 20, "the fixture lists {} frames", all.len());
    let mut failures = Vec::new();
    for f in &all {
        let (mad, iou) = compare(f, &ours(f));
        eprintln!("{}: mean |diff| per channel {:.2} {:.2} {:.2}, mask IoU {iou:.3}", f.file, mad[0], mad[1], mad[2]);
        if mad.iter().any(|&m| m > MAX_MEAN_ABS_DIFF) || iou < MIN_IOU {
            failures
                .push(format!("{}: mean |diff| {mad:.2?} (≤ {MAX_MEAN_ABS_DIFF}), IoU {iou:.3} (≥ {MIN_IOU})", f.file));
        }
    }
    assert!(failures.is_empty(), "frames unlike gymnasium's:\n{}", failures.join("\n"));
}

/// A PNG's frames as (width, height, RGB bytes), and how many frames its
/// animation control chunk announces (`None` for a still image).
fn read_png(path: &std::path::Path) -> (u32, u32, Vec<Vec<u8>>, Option<u32>) {
    read_png_of(path, png::ColorType::Rgb)
}

fn read_png_of(path: &std::path::Path, color: png::ColorType) -> (u32, u32, Vec<Vec<u8>>, Option<u32>) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let (w, h) = (reader.info().width, reader.info().height);
    let announced = reader.info().animation_control().map(|a| a.num_frames);
    let mut frames = Vec::new();
    let mut buf = vec![0; reader.output_buffer_size()];
    while let Ok(info) = reader.next_frame(&mut buf) {
        assert_eq!(info.color_type, color);
        frames.push(buf[..info.buffer_size()].to_vec());
    }
    (w, h, frames, announced)
}

#[test]
fn rlsweep_frames_writes_a_test_episode_as_pngs_and_an_animation() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("pendulum.yaml");
    std::fs::write(&spec, "env: Pendulum-v1\nalgorithm: ddpg\nseed: 4\nepisode_max_len: 50\n").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rlsweep"))
        .args(["frames", spec.to_str().unwrap(), "--size", "48x40", "--steps", "12"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let folder = dir.path().join("frames");
    let stills: Vec<_> = (0..13).map(|i| read_png(&folder.join(format!("frame_{i:04}.png")))).collect();
    assert!(!folder.join("frame_0013.png").exists(), "the reset's picture and one per step, --steps of them");
    let (w, h, animated, announced) = read_png(&folder.join("episode.png"));
    assert_eq!((w, h, announced), (48, 40, Some(13)));
    assert_eq!(animated.len(), 13);
    for (i, (sw, sh, frames, none)) in stills.iter().enumerate() {
        assert_eq!((*sw, *sh, frames.len(), *none), (48, 40, 1, None));
        assert_eq!(frames[0], animated[i], "frame {i}: the still is the animation's frame");
    }
    // The first picture is the run's first test episode's start, as the renderer draws it.
    let mut env = Pendulum::new(PendulumVersion::V1, 50);
    env.reset(&mut rlsweep::rng::stream(4, rlsweep::rng::Stream::Test));
    assert_eq!(animated[0], Frame::new(48, 40).render(&env));
    assert_ne!(animated[0], animated[12], "the pendulum moves");
}

#[test]
fn a_pixel_runs_frames_are_what_its_agent_sees() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("pixels.yaml");
    let yaml = "env: MountainCarContinuous-v0\nalgorithm: sac\nseed: 2\nepisode_max_len: 9\nobservation: pixels\n\
                pixels: {size: 24, grayscale: true, action_repeat: 4}\n";
    std::fs::write(&spec, yaml).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rlsweep"))
        .args(["frames", spec.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("at 24x24"), "{}", String::from_utf8_lossy(&out.stdout));
    let (w, h, animated, announced) = read_png_of(&dir.path().join("frames/episode.png"), png::ColorType::Grayscale);
    // Nine environment steps in agent steps of four: 4, 4, 1, after the reset's picture.
    assert_eq!((w, h, announced, animated.len()), (24, 24, Some(4), 4));
    let mut env = rlsweep::envs::MountainCarContinuous::new(9);
    env.reset(&mut rlsweep::rng::stream(2, rlsweep::rng::Stream::Test));
    let mut grey = vec![0; 24 * 24];
    rlsweep::envs::pixels::grey(Frame::new(24, 24).render(&env), &mut grey);
    assert_eq!(animated[0], grey, "the reset's picture, in grey");
}
