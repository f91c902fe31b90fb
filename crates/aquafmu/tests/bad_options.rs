//! Bad command-line values are refused before any work: a non-zero exit and one message
//! naming the option, never a panic, an abort, a backtrace or a lattice allocated first (the
//! refusing process stays under 1 GB). How long a refusal takes is printed, not asserted (no
//! timed tests on a shared machine): `cargo test -p aquafmu --test bad_options -- --nocapture`.

use std::process::Command;
use std::time::Instant;

/// Runs `aquafmu` with `args` (with `RUST_BACKTRACE=1`, as a developer's shell may have it);
/// returns (exit code, stderr) and prints how long the refusal took.
fn aquafmu(args: &[&str]) -> (Option<i32>, String) {
    let started = Instant::now();
    let output = Command::new(env!("CARGO_BIN_EXE_aquafmu"))
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap();
    let seconds = started.elapsed().as_secs_f64();
    eprintln!("{seconds:.3} s: aquafmu {}", args.join(" "));
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

/// The largest resident memory of any child process this test binary has waited for, bytes.
fn peak_memory_of_children() -> u64 {
    let mut usage = std::mem::MaybeUninit::<libc::rusage>::zeroed();
    // SAFETY: getrusage writes only into the rusage struct it is given, which lives here.
    let status = unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, usage.as_mut_ptr()) };
    assert_eq!(status, 0);
    // SAFETY: zeroed is a valid rusage (plain integers), and getrusage succeeded.
    let usage = unsafe { usage.assume_init() };
    u64::try_from(usage.ru_maxrss).unwrap() * 1024
}

#[test]
fn each_bad_option_of_the_issue_gets_one_clear_refusal() {
    for (args, message) in [
        (
            &["cfd", "sphere", "--re", "100", "--marker-spacing", "0"][..],
            "--marker-spacing must be in [0.1, 2] (got 0)",
        ),
        (
            &["cfd", "sphere", "--re", "100", "--marker-spacing=-1"],
            "--marker-spacing must be in [0.1, 2] (got -1)",
        ),
        (
            &["cfd", "characterize", "--dx", "0"],
            "--dx must be > 0 (got 0)",
        ),
        (
            &["cfd", "thrust", "--force", "1", "--duration=-1"],
            "--duration must be > 0 (got -1)",
        ),
        (
            &["cfd", "cylinder", "--re", "100", "--time=-1"],
            "--time must be > 0 (got -1)",
        ),
        (
            &["cfd", "sphere", "--re", "-5"],
            "--re must be > 0 (got -5)",
        ),
        (
            &["cfd", "cylinder", "--re", "NaN"],
            "--re must be > 0 (got NaN)",
        ),
        (
            &[
                "cfd",
                "sphere",
                "--re",
                "100",
                "--d-cells",
                "40",
                "--width",
                "6",
                "--precision",
                "f64",
                "--max-memory",
                "1",
            ],
            "needs about 4.89 GB, more than --max-memory (1.00 GB)",
        ),
        (
            &[
                "cfd",
                "characterize",
                "--resolution",
                "0.001",
                "--max-memory",
                "2",
            ],
            "more than --max-memory (2.00 GB)",
        ),
        (
            &[
                "cfd",
                "thrust",
                "--force",
                "1",
                "--dx",
                "0.004",
                "--max-memory",
                "2",
            ],
            "more than --max-memory (2.00 GB)",
        ),
    ] {
        let (code, stderr) = aquafmu(args);
        assert_eq!(code, Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert_eq!(stderr.matches("Error:").count(), 1, "{args:?}: {stderr}");
        assert!(!stderr.contains("Stack backtrace"), "{args:?}: {stderr}");
    }
    // Children of the other test included: an upper bound.
    let peak = peak_memory_of_children();
    assert!(peak < 1 << 30, "a refusal took {peak} bytes");
}

#[test]
fn the_issues_abort_is_refused_before_allocating_with_its_figures() {
    // The issue's abort: 960 x 480 x 480 cells in f64, 39 GB (the sphere's box was 6 D wide
    // and f64 the default then).
    let (code, stderr) = aquafmu(&[
        "cfd",
        "sphere",
        "--re",
        "100",
        "--d-cells",
        "80",
        "--width",
        "6",
        "--precision",
        "f64",
        "--max-memory",
        "24",
    ]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("lattice 960 x 480 x 480") && stderr.contains("about 39.15 GB"),
        "{stderr}"
    );
    let peak = peak_memory_of_children();
    assert!(peak < 1 << 30, "a refusal took {peak} bytes");
}
