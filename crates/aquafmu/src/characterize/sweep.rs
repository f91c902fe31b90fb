//! The characterisation sweep: towed runs, fits, damping table, resolution study.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use robot::damping::{DampingFit, DampingTable, LatticeFit, YawDamping};
use robot_lbm::geometry::{RobotDimensions, Surface};
use robot_lbm::numerical_body::BodyShape;
use robot_lbm::tunnel::{heading_for, surge_damping, Tunnel};
use serde::{Deserialize, Serialize};

use crate::cfd::gci::{self, GridStudy};
use crate::validate;

/// Options of `aquafmu cfd characterize`.
#[derive(clap::Args, Clone)]
#[command(allow_negative_numbers = true)]
pub struct CharacterizeArgs {
    /// Lattice spacing of the main sweep, m.
    #[arg(long, default_value_t = 0.03)]
    pub dx: f64,
    /// Surge speeds, m/s.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.05,0.1,0.15,0.2,0.3,0.4"
    )]
    pub speeds: Vec<f64>,
    /// Deflection angles in still water, degrees.
    #[arg(long, value_delimiter = ',', default_value = "0,15,30,45")]
    pub angles: Vec<f64>,
    /// Sway disturbance speeds, m/s (run at 0° and 45°).
    #[arg(long, value_delimiter = ',', default_value = "0.1,0.2,0.3")]
    pub disturbances: Vec<f64>,
    /// Lattice spacings of the resolution study (still water, 0° and 45°, speeds 0.1, 0.2,
    /// 0.3 m/s).
    #[arg(long, value_delimiter = ',', default_value = "0.05,0.03,0.02")]
    pub resolution: Vec<f64>,
    /// Lattice spacings the IB-LBM plant may run on: the resolution study's runs towed on the
    /// plant's own lattice time step (its `EXPERIMENT_FLOW_SPEED`); their 0°/45° mean fits are
    /// the table's grid study, from which the plant gives back its lattice's excess drag.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.1,0.07,0.05,0.035,0.025"
    )]
    pub plant_lattices: Vec<f64>,
    /// Lattice spacing of the confinement check: still water, 0°, on the plant's time step, in
    /// the tunnel and in one twice its length, width and depth; the ratio of their `b` scales
    /// every coefficient of the table and its grid study to open water.
    #[arg(long, default_value_t = 0.05)]
    pub confinement_dx: f64,
    /// Distance the stream travels per run, m.
    #[arg(long, default_value_t = 8.0)]
    pub travel: f64,
    /// Output directory.
    #[arg(long, default_value = "results/characterize")]
    pub out: PathBuf,
}

/// One towed point.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub(super) struct Point {
    dx: f64,
    angle_deg: f64,
    surge: f64,
    sway: f64,
    /// Surge damping force (opposing the motion), N.
    damping: f64,
    /// Std of the tunnel-frame drag over the averaging window, N.
    fx_std: f64,
    /// Body-frame sway force on the body, N.
    sway_force: f64,
    /// Yaw moment, N·m.
    yaw_moment: f64,
    cells: usize,
    steps: u64,
    wall_s: f64,
    /// The flow speed the lattice time step was sized for, m/s ([`OWN_STREAM`]: the stream's).
    #[serde(default)]
    time_step_speed: f64,
    /// Towed in the tunnel twice the standard one's length, width and depth.
    #[serde(default)]
    doubled_tunnel: bool,
}

/// [`Point::time_step_speed`] of a run on the stream's own time step (the tunnel's default).
pub(super) const OWN_STREAM: f64 = 0.0;

/// One towed run of a sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Case {
    dx: f64,
    angle: f64,
    surge: f64,
    sway: f64,
    time_step_speed: f64,
    doubled_tunnel: bool,
}

type Key = (i64, i64, i64, i64, i64, bool);

impl Case {
    fn key(&self) -> Key {
        let r = |v: f64| (v * 1e6).round() as i64;
        (
            r(self.dx),
            r(self.angle),
            r(self.surge),
            r(self.sway),
            r(self.time_step_speed),
            self.doubled_tunnel,
        )
    }
}

impl Point {
    fn case(&self) -> Case {
        Case {
            dx: self.dx,
            angle: self.angle_deg,
            surge: self.surge,
            sway: self.sway,
            time_step_speed: self.time_step_speed,
            doubled_tunnel: self.doubled_tunnel,
        }
    }
}

/// A least-squares fit `F = a u + b u²`.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Fit {
    /// Linear coefficient, N·s/m.
    pub a: f64,
    /// Quadratic coefficient, N·s²/m².
    pub b: f64,
    /// Coefficient of determination.
    pub r2: f64,
}

/// Fits `F = a u + b u²` (no intercept) to the points.
pub fn fit(points: &[(f64, f64)]) -> Fit {
    let (mut s2, mut s3, mut s4, mut sf1, mut sf2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(u, f) in points {
        s2 += u * u;
        s3 += u * u * u;
        s4 += u * u * u * u;
        sf1 += f * u;
        sf2 += f * u * u;
    }
    let det = s2 * s4 - s3 * s3;
    let a = (sf1 * s4 - sf2 * s3) / det;
    let b = (s2 * sf2 - s3 * sf1) / det;
    let mean = points.iter().map(|p| p.1).sum::<f64>() / points.len() as f64;
    let ss_tot: f64 = points.iter().map(|p| (p.1 - mean).powi(2)).sum();
    let ss_res: f64 = points
        .iter()
        .map(|&(u, f)| (f - a * u - b * u * u).powi(2))
        .sum();
    Fit {
        a,
        b,
        r2: 1.0 - ss_res / ss_tot,
    }
}

/// The robot's numerical body on a grid of spacing `dx` (the free plant's markers),
/// turned by the deflection angle.
fn robot_surface(dx: f64, angle_deg: f64) -> Surface {
    BodyShape::Robot(RobotDimensions::default())
        .markers(dx)
        .rotated(angle_deg.to_radians())
}

fn read_points(path: &Path) -> anyhow::Result<Vec<Point>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let mut reader = csv::Reader::from_path(path)?;
    let mut out = Vec::new();
    for row in reader.deserialize() {
        out.push(row?);
    }
    Ok(out)
}

/// Rewrites `path` with every point (through a temporary file, so an interrupted write
/// loses nothing; a file of an older layout gains the new columns).
fn write_points(path: &Path, points: &[Point]) -> anyhow::Result<()> {
    let partial = path.with_extension("csv.partial");
    let mut writer = csv::Writer::from_path(&partial)?;
    for point in points {
        writer.serialize(point)?;
    }
    writer.flush()?;
    fs::rename(&partial, path)?;
    Ok(())
}

/// Towing speeds of the resolution study, m/s.
const RESOLUTION_SPEEDS: [f64; 3] = [0.1, 0.2, 0.3];

/// The runs a full sweep needs.
fn plan(args: &CharacterizeArgs) -> Vec<Case> {
    let case = |dx, angle, surge, sway, time_step_speed| Case {
        dx,
        angle,
        surge,
        sway,
        time_step_speed,
        doubled_tunnel: false,
    };
    let mut plan = Vec::new();
    for &angle in &args.angles {
        for &u in &args.speeds {
            plan.push(case(args.dx, angle, u, 0.0, OWN_STREAM));
        }
    }
    for &v in &args.disturbances {
        for angle in [0.0, 45.0] {
            for &u in &args.speeds {
                plan.push(case(args.dx, angle, u, v, OWN_STREAM));
            }
        }
    }
    let plant = robot_lbm::plant::EXPERIMENT_FLOW_SPEED;
    for (grids, time_step_speed) in [
        (&args.resolution, OWN_STREAM),
        (&args.plant_lattices, plant),
    ] {
        for angle in [0.0, 45.0] {
            for &dx in grids {
                for u in RESOLUTION_SPEEDS {
                    let p = case(dx, angle, u, 0.0, time_step_speed);
                    if !plan.iter().any(|q| q.key() == p.key()) {
                        plan.push(p);
                    }
                }
            }
        }
    }
    for doubled_tunnel in [false, true] {
        for u in RESOLUTION_SPEEDS {
            let p = Case {
                doubled_tunnel,
                ..case(args.confinement_dx, 0.0, u, 0.0, plant)
            };
            if !plan.iter().any(|q| q.key() == p.key()) {
                plan.push(p);
            }
        }
    }
    plan
}

/// The fits and the table written after a sweep.
#[derive(Serialize)]
struct Summary {
    command: String,
    dx: f64,
    travel_m: f64,
    collision: &'static str,
    /// Still water, per deflection angle (degrees).
    still_water: BTreeMap<String, Fit>,
    /// Mean of 0° and 45°, per sway disturbance (m/s).
    disturbance: BTreeMap<String, Fit>,
    /// Resolution study: still water, 0°, per dx (m).
    resolution: BTreeMap<String, Fit>,
    /// Resolution study: still water, mean of 0° and 45°, per dx (m).
    resolution_mean: BTreeMap<String, Fit>,
    /// The plant's lattices: still water, mean of 0° and 45°, towed on the plant's time step,
    /// per dx (m): the table's grid study.
    plant_lattices: BTreeMap<String, Fit>,
    /// The three-grid procedure on the mean's `b`.
    resolution_mean_b: Option<GridStudy>,
    /// The tunnel's confinement, if both tunnels have three speeds.
    confinement: Option<Confinement>,
    /// The three-grid procedure on the resolution study's `b` (its three finest grids; `h` is
    /// Δx), if it has three grids.
    resolution_b: Option<GridStudy>,
    paper_eq37: (f64, f64),
    paper_eq38: (f64, f64),
    points_done: usize,
    points_planned: usize,
}

/// The confinement check: the standard tunnel against one twice its size.
#[derive(Serialize)]
struct Confinement {
    dx: f64,
    standard: Fit,
    doubled: Fit,
    /// `doubled.b / standard.b`: the factor on every coefficient of the table.
    factor: f64,
}

/// Every option in its range, then the largest lattice's memory and the sweep's time.
fn check(args: &CharacterizeArgs, max_memory: Option<f64>) -> anyhow::Result<()> {
    validate::positive("--dx", args.dx)?;
    for &dx in &args.resolution {
        validate::positive("--resolution", dx)?;
    }
    for &dx in &args.plant_lattices {
        validate::positive("--plant-lattices", dx)?;
    }
    for &u in &args.speeds {
        validate::positive("--speeds", u)?;
    }
    for &angle in &args.angles {
        validate::finite("--angles", angle)?;
    }
    for &v in &args.disturbances {
        validate::non_negative("--disturbances", v)?;
    }
    validate::positive("--travel", args.travel)?;
    validate::positive("--confinement-dx", args.confinement_dx)?;
    let plan = plan(args);
    let cells = |dx: f64| {
        Tunnel::robot(dx, 0.1, 0.0)
            .cells()
            .iter()
            .product::<usize>() as f64
    };
    let largest = plan.iter().map(|p| p.dx).fold(f64::INFINITY, f64::min);
    // Each run: travel / (lattice speed · dx) steps, more on a time step sized for a faster flow.
    let updates: f64 = plan
        .iter()
        .map(|p| {
            let slower = (p.time_step_speed / p.surge.hypot(p.sway)).max(1.0);
            let size = if p.doubled_tunnel { 8.0 } else { 1.0 };
            size * cells(p.dx) * args.travel * slower
                / (robot_lbm::numerical_body::LATTICE_SPEED * p.dx)
        })
        .sum();
    validate::check_lattice(
        &format!(
            "characterize ({} towed runs, finest dx {largest} m)",
            plan.len()
        ),
        cells(largest),
        4,
        updates,
        max_memory,
    )
}

/// One towed run.
fn tow(case: &Case, travel: f64) -> anyhow::Result<Point> {
    let Case {
        dx,
        angle,
        surge: u,
        sway: v,
        time_step_speed,
        doubled_tunnel,
    } = *case;
    let speed = u.hypot(v);
    let heading = heading_for(u, v);
    let mut tunnel = Tunnel::robot(dx, speed, heading);
    tunnel.travel = travel;
    tunnel.time_step_speed = (time_step_speed != OWN_STREAM).then_some(time_step_speed);
    if doubled_tunnel {
        // the body stays as far behind the inlet
        tunnel.size = tunnel.size.map(|side| 2.0 * side);
    }
    let start = Instant::now();
    let result = tunnel
        .run(&robot_surface(dx, angle), |_| {})
        .with_context(|| format!("towed run dx {dx} angle {angle} u {u} v {v}"))?;
    let (s, c) = heading.sin_cos();
    let [fx, fy, n] = result.mean_load;
    Ok(Point {
        dx,
        angle_deg: angle,
        surge: u,
        sway: v,
        damping: surge_damping(heading, result.mean_load),
        fx_std: result.fx_std,
        sway_force: -s * fx + c * fy,
        yaw_moment: n,
        cells: result.cells,
        steps: result.steps,
        wall_s: start.elapsed().as_secs_f64(),
        time_step_speed,
        doubled_tunnel,
    })
}

/// Runs `aquafmu cfd characterize`.
pub fn characterize(
    args: &CharacterizeArgs,
    json: bool,
    max_memory: Option<f64>,
) -> anyhow::Result<()> {
    check(args, max_memory)?;
    fs::create_dir_all(&args.out)?;
    let csv_path = args.out.join("runs.csv");
    let mut points = read_points(&csv_path)?;
    let plan = plan(args);
    let command = format!(
        "aquafmu cfd characterize --dx {} --speeds {} --angles {} --disturbances {} --resolution {} --plant-lattices {} --confinement-dx {} --travel {}",
        args.dx,
        join(&args.speeds),
        join(&args.angles),
        join(&args.disturbances),
        join(&args.resolution),
        join(&args.plant_lattices),
        args.confinement_dx,
        args.travel
    );
    for (i, case) in plan.iter().enumerate() {
        if points.iter().any(|p| p.case().key() == case.key()) {
            continue;
        }
        let point = tow(case, args.travel)?;
        let on = match (case.time_step_speed == OWN_STREAM, case.doubled_tunnel) {
            (true, _) => String::new(),
            (false, false) => format!(" (time step for {} m/s)", case.time_step_speed),
            (false, true) => format!(
                " (time step for {} m/s, doubled tunnel)",
                case.time_step_speed
            ),
        };
        eprintln!(
            "[{}/{}] dx {} angle {} u {} v {}{on}: damping {:.4} N (std {:.4}), {} cells x {} steps in {:.1} s",
            i + 1,
            plan.len(),
            case.dx,
            case.angle,
            case.surge,
            case.sway,
            point.damping,
            point.fx_std,
            point.cells,
            point.steps,
            point.wall_s
        );
        points.push(point);
        write_points(&csv_path, &points)?;
    }
    let summary = summarise(args, &points, command, plan.len());
    write_table(args, &summary, &points)?;
    super::plots::all(&args.out, args, &points)?;
    if json {
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        print_summary(&summary);
    }
    Ok(())
}

fn join(v: &[f64]) -> String {
    v.iter().map(f64::to_string).collect::<Vec<_>>().join(",")
}

/// The `(surge, damping)` points of one grid, angle and sway speed on the stream's own time
/// step, by surge speed.
pub(super) fn select(points: &[Point], dx: f64, angle: f64, sway: f64) -> Vec<(f64, f64)> {
    select_like(points, standard(dx, angle, sway, OWN_STREAM))
}

/// The `(surge, damping)` points of the runs like `wanted` but for their surge speed, by
/// surge speed.
fn select_like(points: &[Point], wanted: Case) -> Vec<(f64, f64)> {
    let key = Case {
        surge: 0.0,
        ..wanted
    }
    .key();
    let mut v: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| {
            Case {
                surge: 0.0,
                ..p.case()
            }
            .key()
                == key
        })
        .map(|p| (p.surge, p.damping))
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
}

/// A still-water or disturbed run in the standard tunnel (surge speed left open).
fn standard(dx: f64, angle: f64, sway: f64, time_step_speed: f64) -> Case {
    Case {
        dx,
        angle,
        surge: 0.0,
        sway,
        time_step_speed,
        doubled_tunnel: false,
    }
}

/// `(Δx, b)` of the resolution study's grids with at least three speeds, finest first.
pub(super) fn resolution_b_by_dx(args: &CharacterizeArgs, points: &[Point]) -> Vec<(f64, f64)> {
    let mut b_by_dx: Vec<(f64, f64)> = args
        .resolution
        .iter()
        .filter_map(|&dx| {
            let s = select(points, dx, 0.0, 0.0);
            (s.len() >= 3).then(|| (dx, fit(&s).b))
        })
        .collect();
    b_by_dx.sort_by(|a, b| a.0.total_cmp(&b.0));
    b_by_dx
}

/// Mean of the 0° and 45° forces at the speeds both have (stream's own time step).
pub(super) fn mean_0_45(points: &[Point], dx: f64, sway: f64) -> Vec<(f64, f64)> {
    mean_0_45_on(points, dx, sway, OWN_STREAM)
}

/// [`mean_0_45`] on the time step sized for `time_step_speed`.
fn mean_0_45_on(points: &[Point], dx: f64, sway: f64, time_step_speed: f64) -> Vec<(f64, f64)> {
    let a = select_like(points, standard(dx, 0.0, sway, time_step_speed));
    let b = select_like(points, standard(dx, 45.0, sway, time_step_speed));
    a.iter()
        .filter_map(|&(u, f)| {
            b.iter()
                .find(|q| (q.0 - u).abs() < 1e-9)
                .map(|q| (u, 0.5 * (f + q.1)))
        })
        .collect()
}

fn summarise(
    args: &CharacterizeArgs,
    points: &[Point],
    command: String,
    planned: usize,
) -> Summary {
    let mut still_water = BTreeMap::new();
    for &angle in &args.angles {
        let s = select(points, args.dx, angle, 0.0);
        if s.len() >= 3 {
            still_water.insert(format!("{angle}"), fit(&s));
        }
    }
    let mut disturbance = BTreeMap::new();
    for v in std::iter::once(0.0).chain(args.disturbances.iter().copied()) {
        let s = mean_0_45(points, args.dx, v);
        if s.len() >= 3 {
            disturbance.insert(format!("{v}"), fit(&s));
        }
    }
    let mut resolution = BTreeMap::new();
    let mut resolution_mean = BTreeMap::new();
    for &dx in &args.resolution {
        let s = select(points, dx, 0.0, 0.0);
        if s.len() >= 3 {
            resolution.insert(format!("{dx}"), fit(&s));
        }
        let s = mean_0_45(points, dx, 0.0);
        if s.len() >= 3 {
            resolution_mean.insert(format!("{dx}"), fit(&s));
        }
    }
    let plant = robot_lbm::plant::EXPERIMENT_FLOW_SPEED;
    let mut plant_lattices = BTreeMap::new();
    for &dx in &args.plant_lattices {
        let s = mean_0_45_on(points, dx, 0.0, plant);
        if s.len() >= 3 {
            plant_lattices.insert(format!("{dx}"), fit(&s));
        }
    }
    let mut mean_b_by_dx: Vec<(f64, f64)> = resolution_mean
        .iter()
        .map(|(dx, f)| (dx.parse().unwrap_or(f64::NAN), f.b))
        .collect();
    mean_b_by_dx.sort_by(|a, b| a.0.total_cmp(&b.0));
    let in_tunnel = |doubled_tunnel| {
        let s = select_like(
            points,
            Case {
                doubled_tunnel,
                ..standard(args.confinement_dx, 0.0, 0.0, plant)
            },
        );
        (s.len() >= 3).then(|| fit(&s))
    };
    let confinement = in_tunnel(false)
        .zip(in_tunnel(true))
        .map(|(standard, doubled)| Confinement {
            dx: args.confinement_dx,
            standard,
            doubled,
            factor: doubled.b / standard.b,
        });
    Summary {
        confinement,
        resolution_mean_b: gci::three_grid(&mean_b_by_dx),
        resolution_mean,
        plant_lattices,
        resolution_b: gci::three_grid(&resolution_b_by_dx(args, points)),
        command,
        dx: args.dx,
        travel_m: args.travel,
        collision: robot_lbm::numerical_body::default_collision().name(),
        still_water,
        disturbance,
        resolution,
        paper_eq37: (-0.0307, 28.2862),
        paper_eq38: (7.1857, 15.4976),
        points_done: points.len(),
        points_planned: planned,
    }
}

fn write_table(args: &CharacterizeArgs, summary: &Summary, points: &[Point]) -> anyhow::Result<()> {
    // towed in a confined tunnel; the table is for open water
    let open_water = summary.confinement.as_ref().map_or(1.0, |c| c.factor);
    let mut surge: Vec<DampingFit> = summary
        .disturbance
        .iter()
        .map(|(v, f)| DampingFit {
            cross_speed: v.parse().unwrap_or(0.0),
            a: open_water * f.a,
            b: open_water * f.b,
            r2: Some(f.r2),
        })
        .collect();
    surge.sort_by(|a, b| a.cross_speed.total_cmp(&b.cross_speed));
    fs::write(
        args.out.join("fits.json"),
        serde_json::to_string_pretty(summary)?,
    )?;
    if surge.is_empty() {
        return Ok(());
    }
    let mut grid_study: Vec<LatticeFit> = summary
        .plant_lattices
        .iter()
        .map(|(dx, f)| LatticeFit {
            dx: dx.parse().unwrap_or(f64::NAN),
            a: open_water * f.a,
            b: open_water * f.b,
        })
        .collect();
    grid_study.sort_by(|a, b| a.dx.total_cmp(&b.dx));
    let table = DampingTable {
        source: format!(
            "IB-LBM characterisation ({}; dx {} m, {} points, mean of 0 and 45 deg, open water: the tunnel's coefficients times {:.4}, the confinement check at dx {} m); sway = surge by the X layout's 90-degree symmetry; yaw: our choice (not identified)",
            summary.command,
            args.dx,
            points.len(),
            open_water,
            args.confinement_dx
        ),
        sway: surge.clone(),
        surge,
        yaw: YawDamping { a: 0.02, b: 0.01 },
        grid_study,
    };
    table.validate()?;
    fs::write(args.out.join("damping_table.json"), table.to_json())?;
    Ok(())
}

fn print_grid_study(study: &Option<GridStudy>) {
    if let Some(g) = study {
        println!(
            "  b: observed order {:.2}, extrapolated {:.2}, fine-grid GCI {:.1} %{}",
            g.observed_order,
            g.extrapolated,
            100.0 * g.gci_fine,
            if g.oscillatory { " (oscillatory)" } else { "" }
        );
    }
}

fn print_summary(s: &Summary) {
    println!("{}", s.command);
    println!("points: {} of {}", s.points_done, s.points_planned);
    println!("still water (dx {} m), F = a u + b u^2:", s.dx);
    for (angle, f) in &s.still_water {
        println!(
            "  {angle:>4} deg: a = {:8.4}  b = {:8.4}  R2 = {:.4}",
            f.a, f.b, f.r2
        );
    }
    println!("mean of 0 and 45 deg, per sway disturbance:");
    for (v, f) in &s.disturbance {
        println!(
            "  v = {v:>4} m/s: a = {:8.4}  b = {:8.4}  R2 = {:.4}",
            f.a, f.b, f.r2
        );
    }
    println!("resolution study (still water, 0 deg):");
    for (dx, f) in &s.resolution {
        println!(
            "  dx = {dx:>5} m: a = {:8.4}  b = {:8.4}  R2 = {:.4}",
            f.a, f.b, f.r2
        );
    }
    print_grid_study(&s.resolution_b);
    println!("resolution study (still water, mean of 0 and 45 deg):");
    for (dx, f) in &s.resolution_mean {
        println!(
            "  dx = {dx:>5} m: a = {:8.4}  b = {:8.4}  R2 = {:.4}",
            f.a, f.b, f.r2
        );
    }
    print_grid_study(&s.resolution_mean_b);
    if let Some(c) = &s.confinement {
        println!(
            "confinement (dx {} m, 0 deg, plant's time step): b {:.4} in the tunnel, {:.4} in one twice its size: table x {:.4}",
            c.dx, c.standard.b, c.doubled.b, c.factor
        );
    }
    println!("the plant's lattices (still water, mean of 0 and 45 deg, the plant's time step: the table's grid study):");
    for (dx, f) in &s.plant_lattices {
        println!(
            "  dx = {dx:>5} m: a = {:8.4}  b = {:8.4}  R2 = {:.4}",
            f.a, f.b, f.r2
        );
    }
    println!("paper: Eq. 37 a = -0.0307 b = 28.2862; Eq. 38 (0.3 m/s) a = 7.1857 b = 15.4976");
}

#[cfg(test)]
mod tests {
    use super::{fit, robot_surface};
    use crate::cfd::gci;
    use robot_lbm::tunnel::{heading_for, surge_damping, Tunnel};

    /// A coarse version of the committed grid study (`results/characterize/lines/`, same
    /// tunnel, forcing, line elements, travel and speeds) on Δx = 0.1, 0.07, 0.05 m: b falls
    /// with the grid, the 0.05 m grid reproduces the study's 32.64, and the apparent order is
    /// that of grids outside the asymptotic range (measured: b 66.63, 45.03, 32.64, p 1.43; the
    /// dome is 3 cells across at 0.1 m; with the legs and housings as markers 160.4, 90.3,
    /// 60.05, p 2.25).
    #[test]
    fn coarse_robot_grid_study_converges_from_above() {
        let b_by_dx: Vec<(f64, f64)> = [0.1, 0.07, 0.05]
            .iter()
            .map(|&dx| {
                let pts = [0.1, 0.2, 0.3].map(|u| {
                    let mut tunnel = Tunnel::robot(dx, u, heading_for(u, 0.0));
                    tunnel.travel = 6.0;
                    let run = tunnel.run(&robot_surface(dx, 0.0), |_| {}).unwrap();
                    (u, surge_damping(tunnel.heading, run.mean_load))
                });
                (dx, fit(&pts).b)
            })
            .collect();
        let b: Vec<f64> = b_by_dx.iter().map(|p| p.1).collect();
        assert!(b[0] > b[1] && b[1] > b[2], "b per grid {b:?}");
        assert!((b[2] / 32.64 - 1.0).abs() < 0.01, "b at 0.05 m {}", b[2]);
        let study = gci::three_grid(&b_by_dx).unwrap();
        assert!(
            (1.2..1.7).contains(&study.observed_order),
            "order {} (b {b:?})",
            study.observed_order
        );
    }

    #[test]
    fn the_fit_recovers_exact_coefficients_and_r2() {
        let pts: Vec<(f64, f64)> = [0.05, 0.1, 0.2, 0.4]
            .iter()
            .map(|&u| (u, -0.03 * u + 28.3 * u * u))
            .collect();
        let f = fit(&pts);
        assert!((f.a + 0.03).abs() < 1e-9 && (f.b - 28.3).abs() < 1e-9);
        assert!((f.r2 - 1.0).abs() < 1e-12);
    }
}
