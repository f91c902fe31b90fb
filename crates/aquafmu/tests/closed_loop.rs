//! The master and the `experiment` command on the real FMUs (`target/fmu/`, built by
//! `cargo xtask fmu`; `AQUAFMU_FMU_DIR` points elsewhere).

use std::path::{Path, PathBuf};
use std::process::Command;

use robot::damping::DampingTable;

mod common;

fn fmu_dir() -> PathBuf {
    let directory = std::env::var_os("AQUAFMU_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/fmu"));
    for name in ["aquafmu_plant.fmu", "aquafmu_controller.fmu"] {
        assert!(
            directory.join(name).is_file(),
            "{} not found: build the FMUs with `cargo xtask fmu`",
            directory.join(name).display()
        );
    }
    directory
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn aquafmu(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_aquafmu"))
        .args(args)
        .current_dir(workspace())
        .output()
        .unwrap()
}

/// Points an `[[fmu]]` table's `path` at the FMU of the same name in [`fmu_dir`].
fn use_built_fmu(component: &mut toml::Table) {
    let file = Path::new(component["path"].as_str().unwrap())
        .file_name()
        .unwrap()
        .to_owned();
    let path = fmu_dir().join(file).display().to_string();
    component.insert("path".into(), path.into());
}

/// `systems/closed_loop.toml` with another stop time, algorithm and seed, instantaneous
/// thrust, FMUs from [`fmu_dir`], written into `directory`.
fn closed_loop(directory: &Path, stop_time: f64, algorithm: &str, seed: i64) -> PathBuf {
    let text = std::fs::read_to_string(workspace().join("systems/closed_loop.toml")).unwrap();
    let mut system: toml::Table = toml::from_str(&text).unwrap();
    system.insert("stop_time".into(), stop_time.into());
    system.insert("algorithm".into(), algorithm.into());
    for component in system["fmu"].as_array_mut().unwrap() {
        let component = component.as_table_mut().unwrap();
        use_built_fmu(component);
        if component["name"].as_str() == Some("plant") {
            let parameters = component["parameters"].as_table_mut().unwrap();
            parameters.insert("seed".into(), seed.into());
            // Instantaneous thrust: the delivered force shows the step a command arrives.
            parameters.insert("thruster_time_constant".into(), 0.0.into());
        }
    }
    let path = directory.join(format!("closed_loop_{algorithm}_{seed}.toml"));
    std::fs::write(&path, toml::to_string(&system).unwrap()).unwrap();
    path
}

/// Runs `aquafmu` with `args`, which must succeed.
fn aquafmu_ok(args: &[&str]) -> std::process::Output {
    let output = aquafmu(args);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

/// Runs a system file; returns the CSV header and rows.
fn run(system: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let csv_path = system.with_extension("csv");
    aquafmu_ok(&[
        "run",
        system.to_str().unwrap(),
        "--out",
        csv_path.to_str().unwrap(),
    ]);
    common::read_csv(&csv_path)
}

fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let index = header.iter().position(|column| column == name).unwrap();
    rows.iter().map(|row| row[index]).collect()
}

#[test]
fn the_plant_alone_reaches_the_still_water_terminal_speed() {
    let directory = tempfile::tempdir().unwrap();
    let system = directory.path().join("open_loop.toml");
    let plant = fmu_dir().join("aquafmu_plant.fmu");
    std::fs::write(
        &system,
        format!(
            "stop_time = 20.0\nstep = 0.1\nrecord = [\"plant.u\", \"plant.v\", \"plant.r\"]\n\
             [[fmu]]\nname = \"plant\"\npath = \"{}\"\ninputs = {{ tau_x = 1.0 }}\n",
            plant.display()
        ),
    )
    .unwrap();
    let (header, rows) = run(&system);
    // Surge force 1 N against a·u + b·u|u| (the FMU's table, still water):
    // u∞ = (-a + √(a² + 4b)) / 2b. The time constant m / (a + 2b·u∞) is under 1 s, so after
    // 20 s u is at u∞.
    let table = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../plant-fmu/resources/damping_table.json"),
    )
    .unwrap();
    let (a, b) = DampingTable::from_json(&table).unwrap().surge_at(0.0);
    let terminal = (-a + (a * a + 4.0 * b).sqrt()) / (2.0 * b);
    let u = column(&header, &rows, "plant.u");
    assert!(
        (u[rows.len() - 1] - terminal).abs() < 1e-9,
        "{} vs {terminal}",
        u[rows.len() - 1]
    );
    assert_eq!(u[0], 0.0);
    for name in ["plant.v", "plant.r"] {
        assert!(
            column(&header, &rows, name)
                .iter()
                .all(|value| value.abs() < 1e-12),
            "{name}"
        );
    }
}

#[test]
fn gauss_seidel_applies_the_command_at_once_and_jacobi_one_step_later() {
    let directory = tempfile::tempdir().unwrap();
    let (header, gauss) = run(&closed_loop(directory.path(), 10.0, "gauss-seidel", 1));
    let (_, jacobi) = run(&closed_loop(directory.path(), 10.0, "jacobi", 1));
    assert_eq!(gauss.len(), 101);
    for (rows, delay) in [(&gauss, 0), (&jacobi, 1)] {
        let commanded = column(&header, rows, "controller.tau_x");
        let delivered = column(&header, rows, "plant.tau_applied_x");
        let limit = 1.8 * std::f64::consts::SQRT_2; // two ±1.8 N propellers at 45°
        let mut compared = 0;
        for k in 1 + delay..rows.len() {
            if commanded[k - delay].abs() < 0.9 * limit {
                assert!(
                    (delivered[k] - commanded[k - delay]).abs() < 1e-9,
                    "row {k}"
                );
                compared += 1;
            }
        }
        assert!(compared > 50, "{compared} unsaturated samples compared");
    }
}

#[test]
fn the_same_seed_gives_the_same_run_and_another_seed_another() {
    let directory = tempfile::tempdir().unwrap();
    let (_, first) = run(&closed_loop(directory.path(), 5.0, "gauss-seidel", 7));
    let second_dir = tempfile::tempdir().unwrap();
    let (_, second) = run(&closed_loop(second_dir.path(), 5.0, "gauss-seidel", 7));
    let (_, other) = run(&closed_loop(directory.path(), 5.0, "gauss-seidel", 8));
    assert_eq!(first, second);
    assert_ne!(first, other);
}

#[test]
fn experiment_json_has_the_interface_shape_and_repeats_exactly() {
    let directory = tempfile::tempdir().unwrap();
    let out = directory.path().to_str().unwrap();
    let run = || {
        let output = aquafmu(&[
            "experiment",
            "--scenario",
            "line02",
            "--runs",
            "1",
            "--json",
            "--out",
            out,
        ]);
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&output.stdout).unwrap()
    };
    let document = run();
    assert_eq!(document["scenario"], "line02");
    assert_eq!(document["fidelity"], "surrogate");
    assert_eq!(document["runs"], 1);
    for controller in ["mpc", "mpc_eso", "ampc", "ampc_eso"] {
        for key in ["mae_x", "mae_y"] {
            let value = document["controllers"][controller][key].as_f64().unwrap();
            assert!(value > 0.0 && value < 0.5, "{controller} {key} = {value}");
        }
    }
    assert_eq!(document["controllers"]["mpc"]["reduction_x_pct"], 0.0);
    assert_eq!(document["controllers"]["ampc_eso"]["paper_mae_y"], 0.056);
    assert_eq!(run(), document, "the same seeds give the same numbers");
    for file in [
        "line02/runs/ampc_eso_seed0.csv",
        "line02/trajectories.png",
        "summary_line02.json",
    ] {
        assert!(directory.path().join(file).is_file(), "{file}");
    }
}

#[test]
fn a_value_the_plant_refuses_stops_the_run_with_the_plants_reason() {
    let directory = tempfile::tempdir().unwrap();
    let system = closed_loop(directory.path(), 1.0, "gauss-seidel", 1);
    let out = directory.path().join("refused.csv");
    let output = aquafmu(&[
        "run",
        system.to_str().unwrap(),
        "--set",
        "plant.fidelity=2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    // The table declares fidelity in [0, 1]: the FMU refuses the set, naming the range.
    assert!(
        stderr.contains("plant: fmi2SetInteger of plant.fidelity returned fmi2Error")
            && stderr.contains("outside [0, 1]"),
        "{stderr}"
    );
}

/// `systems/rect_tidal.toml` (its current an input table) is the experiment's rect_tidal run
/// of MPC+ESO+adaptation with seed 0: the same table, every recorded variable the same to
/// 1e-9.
#[test]
fn the_shipped_tidal_system_reproduces_the_experiments_run() {
    let directory = tempfile::tempdir().unwrap();
    let out = directory.path().join("experiment");
    aquafmu_ok(&[
        "experiment",
        "--scenario",
        "rect_tidal",
        "--runs",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    let runs = out.join("rect_tidal/runs");
    assert_eq!(
        std::fs::read_to_string(workspace().join("systems/rect_tidal_current.csv")).unwrap(),
        std::fs::read_to_string(runs.join("current_seed0.csv")).unwrap(),
        "the committed table is the experiment's"
    );

    let text = std::fs::read_to_string(workspace().join("systems/rect_tidal.toml")).unwrap();
    let mut system: toml::Table = toml::from_str(&text).unwrap();
    for component in system["fmu"].as_array_mut().unwrap() {
        let component = component.as_table_mut().unwrap();
        use_built_fmu(component);
        if let Some(table) = component.get("input_table") {
            let table = workspace().join("systems").join(table.as_str().unwrap());
            component.insert("input_table".into(), table.display().to_string().into());
        }
    }
    let path = directory.path().join("rect_tidal.toml");
    std::fs::write(&path, toml::to_string(&system).unwrap()).unwrap();
    let (header, rows) = run(&path);
    let (experiment_header, experiment_rows) = common::read_csv(&runs.join("ampc_eso_seed0.csv"));
    assert_eq!(rows.len(), 2001);
    assert_eq!(rows.len(), experiment_rows.len());
    assert_eq!(header.len(), 32, "time and every recorded variable");
    for name in &header {
        let ours = column(&header, &rows, name);
        let theirs = column(&experiment_header, &experiment_rows, name);
        let worst = ours
            .iter()
            .zip(&theirs)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst <= 1e-9, "{name}: differs by {worst}");
    }
    let current_x = column(&header, &rows, "plant.current_x");
    assert!(current_x.iter().any(|&c| c < 0.0) && current_x.iter().any(|&c| c > 0.1));
}

/// `run` checks its output before simulating (a stop time of 1e12 s would otherwise run for
/// days), takes `--stop-time`, and `--set` gives an unconnected input a constant value.
#[test]
fn run_checks_the_output_first_and_sets_inputs() {
    let directory = tempfile::tempdir().unwrap();
    let system = closed_loop(directory.path(), 1.0, "gauss-seidel", 1);
    let system = system.to_str().unwrap();
    let refused = aquafmu(&[
        "run",
        system,
        "--stop-time",
        "1e12",
        "--out",
        "/nonexistent/x.csv",
    ]);
    assert!(!refused.status.success());
    let message = String::from_utf8_lossy(&refused.stderr);
    assert!(message.contains("/nonexistent/x.csv"), "{message}");

    let out = directory.path().join("set.csv");
    let out = out.to_str().unwrap();
    aquafmu_ok(&[
        "run",
        system,
        "--stop-time",
        "0.5",
        "--set",
        "plant.current_x=0.1",
        "--out",
        out,
    ]);
    let csv = std::fs::read_to_string(out).unwrap();
    assert_eq!(
        csv.lines().count(),
        1 + 6,
        "a header and the rows at 0, 0.1, ... 0.5 s"
    );
    let connected = aquafmu(&["run", system, "--set", "plant.tau_x=1", "--out", out]);
    let message = String::from_utf8_lossy(&connected.stderr);
    assert!(message.contains("is connected"), "{message}");
}

/// Resident memory of process `pid`, bytes (Linux: `VmRSS` in `/proc/<pid>/status`).
fn resident_bytes(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let line = status
        .lines()
        .find(|line| line.starts_with("VmRSS:"))
        .unwrap();
    let kb: u64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
    kb * 1024
}

/// Complete lines in a file that is being written.
fn lines_in(path: &Path) -> usize {
    std::fs::read(path).map_or(0, |bytes| bytes.iter().filter(|&&b| b == b'\n').count())
}

/// Kills the child process when dropped, also when an assertion fails.
struct Killed(std::process::Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `run` with a stop time of 1e12 s streams: its rows reach the file as it goes and its
/// memory stays flat over rows that would take more than a megabyte in memory.
#[test]
fn a_run_without_end_streams_its_rows_in_constant_memory() {
    let directory = tempfile::tempdir().unwrap();
    let system = closed_loop(directory.path(), 1.0, "gauss-seidel", 1);
    let out = directory.path().join("endless.csv");
    let child = Killed(
        Command::new(env!("CARGO_BIN_EXE_aquafmu"))
            .args(["run", system.to_str().unwrap(), "--stop-time", "1e12"])
            .arg("--out")
            .arg(&out)
            .current_dir(workspace())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap(),
    );
    let wait_for_lines = |count: usize| {
        let started = std::time::Instant::now();
        while lines_in(&out) < count {
            assert!(
                started.elapsed().as_secs() < 300,
                "{} lines after 300 s",
                lines_in(&out)
            );
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
    };
    // 28 recorded columns: kept in memory, 6000 rows would take at least 1.3 MB.
    wait_for_lines(1_000);
    let before = resident_bytes(child.0.id());
    let rows_before = lines_in(&out);
    wait_for_lines(rows_before + 6_000);
    let after = resident_bytes(child.0.id());
    let growth = after.saturating_sub(before);
    assert!(
        growth < 256 << 10,
        "resident memory grew {growth} bytes from {before} over 6000 rows"
    );
}

/// A rerun into the same folder skips the finished runs; `--replot` redraws the figures from
/// the figure data alone (no run CSVs).
#[test]
fn a_rerun_resumes_and_replot_needs_only_the_figure_data() {
    let directory = tempfile::tempdir().unwrap();
    let out = directory.path().to_str().unwrap();
    let experiment = [
        "experiment",
        "--scenario",
        "line_gust",
        "--runs",
        "1",
        "--out",
        out,
    ];
    aquafmu_ok(&experiment);
    let runs = directory.path().join("line_gust/runs");
    let record = runs.join("mpc_seed0.json");
    let first = std::fs::read_to_string(&record).unwrap();
    let again = aquafmu_ok(&experiment);
    assert!(
        String::from_utf8_lossy(&again.stderr).contains("4 of 4 runs already done"),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert_eq!(std::fs::read_to_string(&record).unwrap(), first);

    let figures = directory.path().join("line_gust");
    for entry in std::fs::read_dir(&runs).unwrap() {
        std::fs::remove_file(entry.unwrap().path()).unwrap();
    }
    for name in ["trajectories", "errors", "disturbance", "current"] {
        std::fs::remove_file(figures.join(format!("{name}.png"))).unwrap();
    }
    aquafmu_ok(&[
        "experiment",
        "--scenario",
        "line_gust",
        "--out",
        out,
        "--replot",
    ]);
    for name in ["trajectories", "errors", "disturbance", "current"] {
        let png = figures.join(format!("{name}.png"));
        assert!(
            std::fs::metadata(&png).unwrap().len() > 10_000,
            "{name}.png"
        );
    }
}
