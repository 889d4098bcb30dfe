//! The process set-up every command runs: the products' path is chosen by
//! `RLSWEEP_KERNEL` or the CPU, and the rlsweep binary needs no libtorch.

use std::process::Command;

#[test]
fn the_rlsweep_binary_links_no_libtorch() {
    let out = Command::new("ldd").arg(env!("CARGO_BIN_EXE_rlsweep")).output().expect("ldd runs");
    let libraries = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && libraries.contains("libc.so"), "{libraries}");
    assert!(!libraries.contains("torch") && !libraries.contains("gomp") && !libraries.contains("mkl"), "{libraries}");
}

#[test]
fn rlsweep_kernel_names_a_path_or_is_refused_with_the_choices() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = tmp.path().join("spec.json");
    std::fs::write(
        &spec,
        r#"{"episodes": 1, "episode_max_len": 20, "random_episodes": 1, "test": {"every_n_episode": 1, "n_tests": 1}}"#,
    )
    .unwrap();
    let run = |kernel: &str| {
        Command::new(env!("CARGO_BIN_EXE_rlsweep"))
            .args(["run", spec.to_str().unwrap(), "--out", tmp.path().join(kernel).to_str().unwrap()])
            .env("RLSWEEP_KERNEL", kernel)
            .output()
            .unwrap()
    };
    let o = run("mkl");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("RLSWEEP_KERNEL=`mkl`") && err.contains("scalar, avx2, avx512"), "{err}");
    for kernel in rlsweep::agents::nn::gemm::Kernel::NAMES {
        let o = run(kernel);
        let err = String::from_utf8_lossy(&o.stderr);
        match rlsweep::agents::nn::gemm::Kernel::named(kernel) {
            Ok(_) => assert!(o.status.success(), "{kernel}: {err}"),
            Err(_) => assert!(o.status.code() == Some(2) && err.contains("lacks"), "{kernel}: {err}"),
        }
    }
}
