//! The process set-up every command runs: libtorch is linked and usable from a
//! test binary with nothing exported, and runs single-threaded.

#[test]
fn libtorch_runs_single_threaded_after_init() {
    rlsweep::runtime::init();
    rlsweep::runtime::init(); // idempotent
    assert_eq!(tch::get_num_threads(), 1);
    let a = tch::Tensor::from_slice(&[1.0f32, 2.0, 3.0, 4.0]).reshape([2, 2]);
    let b = a.matmul(&a);
    // [[1,2],[3,4]]² = [[7,10],[15,22]]
    assert_eq!(Vec::<f32>::try_from(b.reshape([4])).unwrap(), [7.0, 10.0, 15.0, 22.0]);
}
