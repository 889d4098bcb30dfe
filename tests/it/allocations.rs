//! The training hot path allocates nothing: after a few warm-up updates (the
//! agents' buffers grow to the batch size once), sampling a batch, one
//! gradient update and the priority update make no heap allocation, for every
//! algorithm and both replay buffers. Counted by a global allocator that
//! counts only on the thread that asks it to.

use rand::Rng as _;
use rlsweep::agents::{self, ActionBounds, Agent, Update};
use rlsweep::replay::{self, Batch, ReplayBuffer, Transition};
use rlsweep::rng;
use rlsweep::spec::{Algorithm, ReplayKind, RunSpec};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    /// Allocations on this thread since counting began; None: not counting.
    static ALLOCATIONS: Cell<Option<usize>> = const { Cell::new(None) };
}

fn count_one() {
    let _ = ALLOCATIONS.try_with(|c| {
        if let Some(n) = c.get() {
            c.set(Some(n + 1));
        }
    });
}

// SAFETY: every call is passed on to the system allocator unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_one();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

/// Heap allocations `work` makes on this thread.
fn allocations(work: impl FnOnce()) -> usize {
    ALLOCATIONS.with(|c| c.set(Some(0)));
    work();
    ALLOCATIONS.with(|c| c.replace(None)).expect("counting")
}

/// Heap allocations of `updates` steps of sampling, updating and writing
/// priorities back, after a warm-up in which every buffer reaches its size
/// (TD3's actor step comes every 2nd update).
fn update_allocations(
    agent: &mut dyn Agent,
    buffer: &mut dyn ReplayBuffer,
    batch_size: usize,
    updates: usize,
) -> usize {
    let (mut batch, mut update) = (Batch::default(), Update::default());
    let (mut replay_rng, mut update_rng) = (rng::seeded(2), rng::seeded(3));
    let mut step = || {
        buffer.sample(batch_size, &mut replay_rng, &mut batch);
        agent.update(&batch, &mut update_rng, &mut update);
        buffer.update_priorities(&batch.indices, &update.td_errors);
    };
    (0..4).for_each(|_| step());
    allocations(|| (0..updates).for_each(|_| step()))
}

#[test]
fn an_update_allocates_nothing() {
    assert_eq!(allocations(|| drop(std::hint::black_box(vec![0u8; 16]))), 1, "the counter sees an allocation");
    for algorithm in [Algorithm::Ddpg, Algorithm::Td3, Algorithm::Sac, Algorithm::SacAutotune, Algorithm::D4pg] {
        for replay_kind in [ReplayKind::Uniform, ReplayKind::Prioritized] {
            let spec = RunSpec {
                algorithm,
                replay: replay_kind,
                hidden: vec![64, 64],
                batch_size: 64,
                replay_max_size: 10_000,
                ..RunSpec::default()
            };
            let bounds = ActionBounds { low: vec![-2.0], high: vec![2.0] };
            let mut agent = agents::make(&spec, 3, bounds, &mut rng::seeded(0));
            let mut buffer = replay::make(&spec, 3, 1);
            let mut data = rng::seeded(1);
            for _ in 0..1_000 {
                let obs: [f32; 3] = std::array::from_fn(|_| data.random_range(-1.0..1.0));
                let next_obs: [f32; 3] = std::array::from_fn(|_| data.random_range(-1.0..1.0));
                let action = [data.random_range(-2.0f32..2.0)];
                let done = data.random_bool(0.05);
                let discount = 0.99f32.powi(data.random_range(1..=5));
                buffer.push(Transition {
                    obs: &obs,
                    action: &action,
                    reward: -1.0,
                    next_obs: &next_obs,
                    done,
                    discount,
                });
            }
            let n = update_allocations(agent.as_mut(), buffer.as_mut(), spec.batch_size, 20);
            assert_eq!(n, 0, "{algorithm}, {replay_kind:?} replay: {n} allocations in 20 updates");
        }
    }
}

/// A pixel run's hot path too: the stacks assembled from the replay's store,
/// the random shift, three encoder passes, the algorithm's update on the
/// features and the encoder's backward pass and steps.
#[test]
fn a_pixel_update_allocates_nothing() {
    use rlsweep::replay::FrameStore;
    for (algorithm, replay_kind) in
        [(Algorithm::SacAutotune, ReplayKind::Prioritized), (Algorithm::Td3, ReplayKind::Uniform)]
    {
        let pixels = rlsweep::spec::PixelSpec { size: 24, ..Default::default() };
        let spec = RunSpec {
            algorithm,
            replay: replay_kind,
            hidden: vec![32],
            batch_size: 16,
            observation: rlsweep::spec::Observation::Pixels,
            pixels: pixels.clone(),
            ..RunSpec::default()
        };
        let bounds = ActionBounds { low: vec![-2.0], high: vec![2.0] };
        let len = pixels.settings().frame_len();
        let mut agent = agents::make(&spec, len * 3, bounds, &mut rng::seeded(0));
        let mut buffer = replay::make(&spec, len * 3, 1);
        let mut data = rng::seeded(1);
        let mut picture = || -> Vec<u8> { (0..len).map(|_| data.random::<u8>()).collect() };
        let first = picture();
        let mut previous = FrameStore::reference(buffer.frames_mut().unwrap().begin_episode(&first));
        for _ in 0..200 {
            let seen = picture();
            let next = FrameStore::reference(buffer.frames_mut().unwrap().push(&seen));
            let t = Transition {
                obs: &previous,
                action: &[0.5],
                reward: -1.0,
                next_obs: &next,
                done: false,
                discount: 0.99,
            };
            buffer.push(t);
            previous = next;
        }
        let n = update_allocations(agent.as_mut(), buffer.as_mut(), spec.batch_size, 10);
        assert_eq!(n, 0, "{algorithm} on pixels, {replay_kind:?} replay: {n} allocations in 10 updates");
    }
}
