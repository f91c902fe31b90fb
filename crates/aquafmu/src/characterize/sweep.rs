//! The characterisation sweep: towed runs, fits, damping table, resolution study.

use std::collections::BTreeMap;
use std::fs::{self, OpenOptions};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use robot::damping::{DampingFit, DampingTable, YawDamping};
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
    /// Lattice spacings of the resolution study (still water, 0°, speeds 0.1, 0.2, 0.3 m/s).
    #[arg(long, value_delimiter = ',', default_value = "0.05,0.03,0.02")]
    pub resolution: Vec<f64>,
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
}

impl Point {
    fn key(&self) -> (i64, i64, i64, i64) {
        key(self.dx, self.angle_deg, self.surge, self.sway)
    }
}

fn key(dx: f64, angle: f64, surge: f64, sway: f64) -> (i64, i64, i64, i64) {
    let r = |v: f64| (v * 1e6).round() as i64;
    (r(dx), r(angle), r(surge), r(sway))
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

fn append_point(path: &Path, point: &Point) -> anyhow::Result<()> {
    let new = !path.exists();
    let file = OpenOptions::new().create(true).append(true).open(path)?;
    let mut writer = csv::WriterBuilder::new().has_headers(new).from_writer(file);
    writer.serialize(point)?;
    writer.flush()?;
    Ok(())
}

/// The points a full sweep needs: (dx, angle, surge, sway).
fn plan(args: &CharacterizeArgs) -> Vec<(f64, f64, f64, f64)> {
    let mut plan = Vec::new();
    for &angle in &args.angles {
        for &u in &args.speeds {
            plan.push((args.dx, angle, u, 0.0));
        }
    }
    for &v in &args.disturbances {
        for angle in [0.0, 45.0] {
            for &u in &args.speeds {
                plan.push((args.dx, angle, u, v));
            }
        }
    }
    for &dx in &args.resolution {
        for u in [0.1, 0.2, 0.3] {
            let p = (dx, 0.0, u, 0.0);
            if !plan
                .iter()
                .any(|q| key(q.0, q.1, q.2, q.3) == key(p.0, p.1, p.2, p.3))
            {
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
    /// The three-grid procedure on the resolution study's `b` (its three finest grids; `h` is
    /// Δx), if it has three grids.
    resolution_b: Option<GridStudy>,
    paper_eq37: (f64, f64),
    paper_eq38: (f64, f64),
    points_done: usize,
    points_planned: usize,
}

/// Every option in its range, then the largest lattice's memory and the sweep's time.
fn check(args: &CharacterizeArgs, max_memory: Option<f64>) -> anyhow::Result<()> {
    validate::positive("--dx", args.dx)?;
    for &dx in &args.resolution {
        validate::positive("--resolution", dx)?;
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
    let plan = plan(args);
    let cells = |dx: f64| {
        Tunnel::robot(dx, 0.1, 0.0)
            .cells()
            .iter()
            .product::<usize>() as f64
    };
    let largest = plan.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    // Each run: travel / (lattice speed · dx) steps.
    let updates: f64 = plan
        .iter()
        .map(|p| cells(p.0) * args.travel / (robot_lbm::numerical_body::LATTICE_SPEED * p.0))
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
        "aquafmu cfd characterize --dx {} --speeds {} --angles {} --disturbances {} --resolution {} --travel {}",
        args.dx,
        join(&args.speeds),
        join(&args.angles),
        join(&args.disturbances),
        join(&args.resolution),
        args.travel
    );
    for (i, &(dx, angle, u, v)) in plan.iter().enumerate() {
        if points.iter().any(|p| p.key() == key(dx, angle, u, v)) {
            continue;
        }
        let speed = u.hypot(v);
        let heading = heading_for(u, v);
        let mut tunnel = Tunnel::robot(dx, speed, heading);
        tunnel.travel = args.travel;
        let start = Instant::now();
        let surface = robot_surface(dx, angle);
        let result = tunnel
            .run(&surface, |_| {})
            .with_context(|| format!("towed run dx {dx} angle {angle} u {u} v {v}"))?;
        let (s, c) = heading.sin_cos();
        let [fx, fy, n] = result.mean_load;
        let point = Point {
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
        };
        eprintln!(
            "[{}/{}] dx {dx} angle {angle} u {u} v {v}: damping {:.4} N (std {:.4}), {} cells x {} steps in {:.1} s",
            i + 1,
            plan.len(),
            point.damping,
            point.fx_std,
            point.cells,
            point.steps,
            point.wall_s
        );
        append_point(&csv_path, &point)?;
        points.push(point);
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

/// The `(surge, damping)` points of one grid, angle and sway speed, by surge speed.
pub(super) fn select(points: &[Point], dx: f64, angle: f64, sway: f64) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| key(p.dx, p.angle_deg, 0.0, p.sway) == key(dx, angle, 0.0, sway))
        .map(|p| (p.surge, p.damping))
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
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

/// Mean of the 0° and 45° forces at the speeds both have.
pub(super) fn mean_0_45(points: &[Point], dx: f64, sway: f64) -> Vec<(f64, f64)> {
    let a = select(points, dx, 0.0, sway);
    let b = select(points, dx, 45.0, sway);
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
    for &dx in &args.resolution {
        let s = select(points, dx, 0.0, 0.0);
        if s.len() >= 3 {
            resolution.insert(format!("{dx}"), fit(&s));
        }
    }
    Summary {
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
    let mut surge: Vec<DampingFit> = summary
        .disturbance
        .iter()
        .map(|(v, f)| DampingFit {
            cross_speed: v.parse().unwrap_or(0.0),
            a: f.a,
            b: f.b,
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
    let table = DampingTable {
        source: format!(
            "IB-LBM characterisation ({}; dx {} m, {} points, mean of 0 and 45 deg); sway = surge by the X layout's 90-degree symmetry; yaw: our choice (not identified)",
            summary.command,
            args.dx,
            points.len()
        ),
        sway: surge.clone(),
        surge,
        yaw: YawDamping { a: 0.02, b: 0.01 },
    };
    table.validate()?;
    fs::write(args.out.join("damping_table.json"), table.to_json())?;
    Ok(())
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
    if let Some(g) = &s.resolution_b {
        println!(
            "  b: observed order {:.2}, extrapolated {:.2}, fine-grid GCI {:.1} %{}",
            g.observed_order,
            g.extrapolated,
            100.0 * g.gci_fine,
            if g.oscillatory { " (oscillatory)" } else { "" }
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
