//! Running the experiment's closed loops: one job per scenario, controller and seed, each
//! written as soon as it finishes (its CSV, then a JSON record that marks it done), skipped on
//! a rerun when its record matches (same scenario, controller, seed, fidelity and FMUs), spread
//! over the cores, with a progress bar.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::Vector3;
use robot::surrogate::surrogate_hydro_force;
use serde::{Deserialize, Serialize};

use master::{InputTable, LogPolicy, Recording, System, Value};

use super::scenarios::{Scenario, CONTROLLERS, SCENARIOS};
use super::Fidelity;

/// A scenario's closed loop and its communication points (start, step, number of steps), as
/// the master steps them.
#[derive(Clone)]
pub struct ClosedLoop {
    pub system: System,
    pub start: f64,
    pub step: f64,
    pub steps: u64,
}

/// One closed-loop run to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Job {
    /// Index into [`SCENARIOS`].
    pub scenario: usize,
    /// Index into [`CONTROLLERS`].
    pub controller: usize,
    /// The plant's noise seed (and the turbulent current's).
    pub seed: u32,
}

/// What a finished run leaves beside its CSV: the key it was run with and its errors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    pub scenario: String,
    pub controller: String,
    pub seed: u32,
    pub fidelity: String,
    /// CRC-32 and size of each FMU the system loads ([`fingerprint`]).
    pub fmus: String,
    /// Mean absolute error of the true position against the reference, m.
    pub mae_x: f64,
    pub mae_y: f64,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Wall time of the run, s.
    pub wall_s: f64,
}

impl Job {
    fn scenario(&self) -> &'static Scenario {
        &SCENARIOS[self.scenario]
    }

    /// `<out>/<scenario>/runs/<controller>_seed<k>` without extension.
    pub fn stem(&self, out: &Path) -> PathBuf {
        out.join(self.scenario().name).join("runs").join(format!(
            "{}_seed{}",
            CONTROLLERS[self.controller].name, self.seed
        ))
    }

    /// The record of this job if it was done with the same fidelity and FMUs.
    fn done(&self, out: &Path, fidelity: Fidelity, fmus: &str) -> Option<RunRecord> {
        let text = std::fs::read_to_string(self.stem(out).with_extension("json")).ok()?;
        let record: RunRecord = serde_json::from_str(&text).ok()?;
        let same = record.scenario == self.scenario().name
            && record.controller == CONTROLLERS[self.controller].name
            && record.seed == self.seed
            && record.fidelity == fidelity.name()
            && record.fmus == fmus;
        same.then_some(record)
    }
}

/// CRC-32 and size of each FMU file of the system, so that a rerun with rebuilt FMUs does
/// not reuse runs of the old ones.
pub fn fingerprint(paths: &[PathBuf]) -> anyhow::Result<String> {
    let mut parts = Vec::with_capacity(paths.len());
    for path in paths {
        let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        parts.push(format!("{:08x}:{}", crc32fast::hash(&bytes), bytes.len()));
    }
    Ok(parts.join(","))
}

/// How the runs go: where to, which fidelity, which FMUs, how many at a time.
pub struct Runner<'a> {
    pub out: &'a Path,
    pub fidelity: Fidelity,
    pub fmus: String,
    pub concurrent: usize,
}

impl Runner<'_> {
    /// Does every job that has no matching record (`loops[i]` is scenario `i`'s closed loop),
    /// `concurrent` at a time and started in job order (so that a campaign cut short has its
    /// first jobs), and returns every job's record in job order and how many of them it ran.
    /// The first failure stops the rest from starting and is returned after the runs in
    /// flight finish.
    pub fn run_all(
        &self,
        jobs: &[Job],
        loops: &[Option<ClosedLoop>],
    ) -> anyhow::Result<(Vec<RunRecord>, usize)> {
        let done: Vec<Option<RunRecord>> = jobs
            .iter()
            .map(|job| job.done(self.out, self.fidelity, &self.fmus))
            .collect();
        let to_do = done.iter().filter(|record| record.is_none()).count();
        if to_do < jobs.len() {
            eprintln!(
                "{} of {} runs already done in {} (same fidelity and FMUs): skipped",
                jobs.len() - to_do,
                jobs.len(),
                self.out.display()
            );
        }
        let progress = Progress::new(to_do);
        let failure = Mutex::new(None::<anyhow::Error>);
        let records = Mutex::new(done);
        let next = AtomicUsize::new(0);
        let worker = || loop {
            let index = next.fetch_add(1, Ordering::Relaxed);
            let Some(job) = jobs.get(index) else {
                return;
            };
            let pending = records.lock().expect("no panics while holding it")[index].is_none();
            let failed = failure
                .lock()
                .expect("no panics while holding it")
                .is_some();
            if !pending || failed {
                continue;
            }
            let closed_loop = loops[job.scenario].as_ref().expect("a loop per scenario");
            match self.run_one(closed_loop, job) {
                Ok(record) => {
                    progress.finished(job, &record);
                    records.lock().expect("no panics while holding it")[index] = Some(record);
                }
                Err(error) => {
                    let scenario = job.scenario().name;
                    let controller = CONTROLLERS[job.controller].name;
                    let seed = job.seed;
                    failure
                        .lock()
                        .expect("no panics while holding it")
                        .get_or_insert(
                            error.context(format!("{scenario} / {controller} / seed {seed}")),
                        );
                }
            }
        };
        std::thread::scope(|scope| {
            for _ in 0..self.concurrent {
                scope.spawn(worker);
            }
        });
        progress.finish();
        if let Some(error) = failure.into_inner().expect("no panics while holding it") {
            return Err(error);
        }
        let records = records
            .into_inner()
            .expect("no panics while holding it")
            .into_iter()
            .map(|record| record.expect("every job done when none failed"))
            .collect();
        Ok((records, to_do))
    }

    /// Runs one job; writes its CSV, then its record.
    fn run_one(&self, closed_loop: &ClosedLoop, job: &Job) -> anyhow::Result<RunRecord> {
        let started = Instant::now();
        let scenario = job.scenario();
        let mut system = closed_loop.system.clone();
        system.set_parameter(
            "controller",
            "mode",
            Value::Integer(CONTROLLERS[job.controller].mode),
        )?;
        system.set_parameter("plant", "seed", Value::Integer(i64::from(job.seed)))?;
        let stem = job.stem(self.out);
        let directory = stem.parent().expect("a runs directory");
        std::fs::create_dir_all(directory)
            .with_context(|| format!("cannot create {}", directory.display()))?;
        if !scenario.current.model(job.seed).is_steady() {
            let table = current_table(scenario, job.seed, closed_loop)?;
            // The table other masters can replay (every controller of a seed writes the same).
            let path = directory.join(format!("current_seed{}.csv", job.seed));
            let partial = path.with_extension(format!("csv.partial{}", job.controller));
            table.write_csv(&partial)?;
            std::fs::rename(&partial, &path)?;
            system.set_input_table("plant", table)?;
        }
        let mut recording = system.run(LogPolicy::WarningsOnly)?;
        let (mae_x, mae_y) = add_errors(&mut recording, scenario)?;

        let partial = stem.with_extension("csv.partial");
        recording.write_csv(&partial)?;
        std::fs::rename(&partial, stem.with_extension("csv"))?;
        let time = recording.column("time").unwrap_or_default();
        let record = RunRecord {
            scenario: scenario.name.to_owned(),
            controller: CONTROLLERS[job.controller].name.to_owned(),
            seed: job.seed,
            fidelity: self.fidelity.name().to_owned(),
            fmus: self.fmus.clone(),
            mae_x,
            mae_y,
            simulated_s: time.last().copied().unwrap_or(0.0) - time.first().copied().unwrap_or(0.0),
            wall_s: started.elapsed().as_secs_f64(),
        };
        let partial = stem.with_extension("json.partial");
        std::fs::write(&partial, serde_json::to_string_pretty(&record)? + "\n")?;
        std::fs::rename(&partial, stem.with_extension("json"))?;
        Ok(record)
    }
}

/// The current of `scenario` for noise seed `seed` at the communication points of
/// `closed_loop` (the times exactly as the master computes them), as the plant's `current_x` /
/// `current_y` input table.
pub fn current_table(
    scenario: &Scenario,
    seed: u32,
    closed_loop: &ClosedLoop,
) -> anyhow::Result<InputTable> {
    let samples = usize::try_from(closed_loop.steps)? + 1;
    let series = scenario
        .current
        .model(seed)
        .series(closed_loop.step, samples)?;
    let times = (0..samples)
        .map(|k| closed_loop.start + k as f64 * closed_loop.step)
        .collect();
    let table = InputTable::new(
        times,
        vec![
            ("current_x".to_owned(), series.iter().map(|c| c.x).collect()),
            ("current_y".to_owned(), series.iter().map(|c| c.y).collect()),
        ],
    )
    .map_err(anyhow::Error::msg)?;
    Ok(table)
}

/// Adds the reference, the tracking error and the true disturbance to `recording`; returns the
/// mean absolute errors (X, Y).
///
/// The true disturbance is the plant's hydrodynamic force minus the still-water force at the
/// same body velocity (the force the current adds, body frame, the sign of the controller's
/// `dist_*` outputs).
fn add_errors(recording: &mut Recording, scenario: &Scenario) -> anyhow::Result<(f64, f64)> {
    let column = |name: &str| {
        recording
            .column(name)
            .with_context(|| format!("the system file does not record {name}"))
    };
    let time = column("time")?;
    let (x, y) = (column("plant.x")?, column("plant.y")?);
    let (u, v, r) = (column("plant.u")?, column("plant.v")?, column("plant.r")?);
    let (hydro_x, hydro_y) = (column("plant.f_hydro_x")?, column("plant.f_hydro_y")?);
    let references: Vec<_> = time
        .iter()
        .map(|&t| scenario.trajectory.sample(t).eta)
        .collect();
    let error_x: Vec<f64> = x
        .iter()
        .zip(&references)
        .map(|(x, reference)| x - reference.x)
        .collect();
    let error_y: Vec<f64> = y
        .iter()
        .zip(&references)
        .map(|(y, reference)| y - reference.y)
        .collect();
    // the plant FMU's own table (its resources are this file)
    let damping = crate::characterize::characterised_table();
    let still_water: Vec<Vector3<f64>> = (0..time.len())
        .map(|k| surrogate_hydro_force(&damping, &Vector3::new(u[k], v[k], r[k])))
        .collect();
    let true_x = hydro_x
        .iter()
        .zip(&still_water)
        .map(|(f, still)| f - still.x)
        .collect();
    let true_y = hydro_y
        .iter()
        .zip(&still_water)
        .map(|(f, still)| f - still.y)
        .collect();
    recording.add_column(
        "reference.x",
        references.iter().map(|reference| reference.x).collect(),
    );
    recording.add_column(
        "reference.y",
        references.iter().map(|reference| reference.y).collect(),
    );
    let mean_abs =
        |values: &[f64]| values.iter().map(|e| e.abs()).sum::<f64>() / values.len() as f64;
    let maes = (mean_abs(&error_x), mean_abs(&error_y));
    recording.add_column("error.x", error_x);
    recording.add_column("error.y", error_y);
    recording.add_column("true_dist.x", true_x);
    recording.add_column("true_dist.y", true_y);
    Ok(maes)
}

/// The progress bar on a terminal; one line per finished run otherwise (logs).
struct Progress {
    bar: ProgressBar,
    started: Instant,
    simulated: Mutex<f64>,
}

impl Progress {
    fn new(runs: usize) -> Self {
        let bar = ProgressBar::new(runs as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] run {pos}/{len} {msg} (eta {eta})",
            )
            .expect("a valid progress template")
            .progress_chars("=> "),
        );
        Self {
            bar,
            started: Instant::now(),
            simulated: Mutex::new(0.0),
        }
    }

    fn finished(&self, job: &Job, record: &RunRecord) {
        let total = {
            let mut simulated = self.simulated.lock().expect("no panics while holding it");
            *simulated += record.simulated_s;
            *simulated
        };
        let elapsed = self.started.elapsed().as_secs_f64();
        self.bar.inc(1);
        self.bar.set_message(format!(
            "{total:.0} s simulated, real-time factor {:.1}",
            total / elapsed.max(1e-9)
        ));
        if self.bar.is_hidden() {
            eprintln!(
                "run {}/{}: {} {} seed {}: MAE {:.4} / {:.4} m, {:.0} s simulated in {:.1} s \
                 (real-time factor {:.2}); {:.0} s elapsed",
                self.bar.position(),
                self.bar.length().unwrap_or(0),
                job.scenario().name,
                CONTROLLERS[job.controller].name,
                job.seed,
                record.mae_x,
                record.mae_y,
                record.simulated_s,
                record.wall_s,
                record.simulated_s / record.wall_s.max(1e-9),
                elapsed
            );
        }
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
