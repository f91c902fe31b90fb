//! Tests of `cargo xtask peer`'s parsing and comparison.

use super::*;

#[test]
fn reads_the_peer_kernel_and_check_lines() {
    let stdout = "lbmpy D3Q19 SRT n=32^3 float64 threads=2 vec=False kernel       median   \
        121.5 MLUPS (min  121.0 max  124.0) = 36.93 GB/s named @304 B/cell  build 5s  \
        cpu/wall 1.91\n\
        lbmpy D3Q19 SRT n=32^3 float64 threads=2 vec=False check: shear-wave nu measured \
        1.899081e-02 theory 1.851852e-02 rel.err 2.55e-02\n";
    assert_eq!(
        parse_timing(stdout).unwrap(),
        Timing {
            median: 121.5,
            min: 121.0,
            max: 124.0,
            cpu_per_wall: 1.91
        }
    );
    assert_eq!(parse_check(stdout).unwrap(), 2.55e-2);
}

#[test]
fn picks_our_bgk_cases_at_the_comparison_size() {
    let case = |cells, precision, threads, operator, mlups| {
        serde_json::json!({"cells": cells, "precision": precision, "threads": threads,
            "operator": operator, "mlups": mlups, "roofline_mlups": 167.1,
            "bare_copy_mlups": 62.4})
    };
    let bench = serde_json::json!({"stream_triad_gbs": 25.4, "cases": [
        case(64, "f32", 2, "bgk", 40.0),
        case(128, "f32", 2, "bgk", 38.6),
        case(128, "f32", 2, "les", 30.0),
        case(128, "f64", 1, "bgk", 14.2),
    ]});
    let ours = our_cases(&bench, 128).unwrap();
    let figures: Vec<_> = ours
        .iter()
        .map(|o| (o.precision.as_str(), o.threads, o.mlups))
        .collect();
    assert_eq!(figures, [("f32", 2, 38.6), ("f64", 1, 14.2)]);
}

#[test]
fn compares_with_the_peers_best_run() {
    let run = |pass: &str, variant: &str, median_mlups| PeerRun {
        pass: pass.into(),
        precision: "f32".into(),
        threads: 2,
        variant: variant.into(),
        median_mlups,
        min_mlups: median_mlups,
        max_mlups: median_mlups,
        cpu_per_wall: 2.0,
    };
    let peer = [
        run("A", "plain", 50.0),
        run("B", "plain", 40.0),
        run("A", "vectorize", 70.0),
        run("B", "vectorize", 80.0),
    ];
    let ours = [OurCase {
        precision: "f32".into(),
        threads: 2,
        mlups: 120.0,
        roofline_mlups: 160.0,
        bare_copy_mlups: 100.0,
        lattice_huge_page_share: Some(1.0),
        nt_copy_ceiling_mlups: Some(100.0),
        blocked_mlups: Some(160.0),
    }];
    let c = &compare(&peer, &ours).unwrap()[0];
    assert_eq!(
        (c.best_pass.as_str(), c.best_variant.as_str()),
        ("B", "vectorize")
    );
    assert_eq!(c.ratio_to_best, 1.5);
    assert_eq!((c.plain_pass.as_str(), c.plain_mlups), ("A", 50.0));
    assert_eq!(c.ratio_to_plain, 2.4);
    assert_eq!(c.blocked_of_nt_ceiling, Some(1.6));
    assert_eq!(c.blocked_ratio_to_best, Some(2.0));
}

#[test]
fn reads_the_command_line() {
    let args = |list: &[&str]| list.iter().map(|a| a.to_string()).collect::<Vec<_>>();
    assert!(matches!(
        parse_args(&args(&["--render"])).unwrap(),
        Invocation::Render
    ));
    let Invocation::Run {
        script,
        stream_source,
        cells,
    } = parse_args(&args(&[
        "--script",
        "p.py",
        "--cells",
        "256",
        "--stream-c",
        "s.c",
    ]))
    .unwrap()
    else {
        panic!("not a run");
    };
    assert_eq!(
        (script, stream_source, cells),
        ("p.py".into(), Some("s.c".into()), 256)
    );
    assert!(matches!(
        parse_args(&args(&["--script", "p.py"])).unwrap(),
        Invocation::Run {
            cells: 128,
            stream_source: None,
            ..
        }
    ));
    assert!(parse_args(&args(&["--cells", "256"])).is_err());
    assert!(parse_args(&args(&["--script"])).is_err());
    assert!(parse_args(&args(&["--script", "p.py", "--nt", "1"])).is_err());
}

#[test]
fn keeps_the_peers_blocks_near_the_128_cube_work() {
    assert_eq!(peer_steps(128), 50);
    assert_eq!(peer_steps(192), 14);
    assert_eq!(peer_steps(256), 6);
    assert_eq!(peer_steps(1024), 5);
}
