//! Which part of the towed robot limits its grid convergence: the towing tunnel of
//! `aquafmu cfd characterize` (same tunnel, forcing, collision, 6 m of travel, stream along
//! +x, surge axis into the stream) with the whole robot or a part of it, a sphere of the
//! shell's radius (a body with a published drag at this Reynolds number) or a single rod of
//! line elements (a check of the line-drag law), on each grid given. Prints the drag,
//! `b = F / u²` (the linear term is negligible: `characterize`'s fits), `C_d` on π r² (the
//! sphere's frontal disc) and, for the rod, the drag over its law in the undisturbed stream.
//!
//! `cargo run --release -p aquafmu-robot-lbm --example tunnel_bodies -- BODY DX[,DX...] [SPEED]`
//! with BODY one of `robot`, `dome` (the robot without its line elements), `lines` (the
//! robot's line elements without the dome), `sphere`, `rod` (a vertical cylinder of the legs'
//! 30 mm diameter, 0.3 m long, as line elements); SPEED in m/s, default 0.2.

use robot_lbm::geometry::{RobotDimensions, Surface};
use robot_lbm::line_drag::{cylinder_drag, LineElement};
use robot_lbm::numerical_body::{BodyShape, FORCING, WATER_VISCOSITY};
use robot_lbm::tunnel::{heading_for, surge_damping, Tunnel};

/// The rod's diameter and length, m.
const ROD: (f64, f64) = (0.03, 0.3);

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: tunnel_bodies robot|dome|lines|sphere|rod DX[,DX...] [SPEED]";
    let body = args.get(1).expect(usage).as_str();
    let grids: Vec<f64> = args
        .get(2)
        .expect(usage)
        .split(',')
        .map(|s| s.parse().expect("a grid spacing in m"))
        .collect();
    let speed: f64 = args
        .get(3)
        .map_or(0.2, |s| s.parse().expect("a speed in m/s"));
    let shell = robot::body::SHELL_RADIUS;
    for dx in grids {
        let robot = BodyShape::Robot(RobotDimensions::default()).markers(dx);
        let surface = match body {
            "robot" => robot,
            "dome" => {
                let mut dome = robot;
                dome.lines.clear();
                dome
            }
            "lines" => markerless(robot.lines),
            "sphere" => BodyShape::Sphere(shell).markers(dx),
            "rod" => markerless(rod(FORCING.spacing * dx)),
            _ => panic!("{usage}"),
        };
        let mut tunnel = Tunnel::robot(dx, speed, heading_for(speed, 0.0));
        tunnel.travel = 6.0;
        let start = std::time::Instant::now();
        let run = tunnel.run(&surface, |_| {}).expect("towed run");
        let drag = surge_damping(tunnel.heading, run.mean_load);
        let area = core::f64::consts::PI * shell * shell;
        let (d, l) = ROD;
        let law = 0.5 * 1000.0 * cylinder_drag(speed * d / WATER_VISCOSITY) * d * l * speed * speed;
        println!(
            "{body} dx {dx} m, u {speed} m/s: drag {drag:.4} N (std {:.4}), b {:.2}, C_d on pi r^2 {:.4}{}; {} cells x {} steps, {:.0} s",
            run.fx_std,
            drag / (speed * speed),
            2.0 * drag / (1000.0 * speed * speed * area),
            if body == "rod" { format!(", drag / law {:.4}", drag / law) } else { String::new() },
            run.cells,
            run.steps,
            start.elapsed().as_secs_f64()
        );
    }
}

/// A body of line elements only (no markers, nothing enclosed).
fn markerless(lines: Vec<LineElement>) -> Surface {
    let mut surface = Surface::sphere(1e-3, 1.0);
    surface.points.clear();
    surface.areas.clear();
    surface.lines = lines;
    surface.volume = 0.0;
    surface.yaw_moment = 0.0;
    surface
}

/// The rod as line elements at most `spacing` long, its ends attached (no end drag).
fn rod(spacing: f64) -> Vec<LineElement> {
    let (d, l) = ROD;
    let count = (l / spacing).ceil() as usize;
    (0..count)
        .map(|i| LineElement {
            centre: [0.0, 0.0, ((i as f64 + 0.5) / count as f64 - 0.5) * l],
            axis: [0.0, 0.0, 1.0],
            diameter: d,
            length: l / count as f64,
            cross_factor: 1.0,
            end_drag_area: 0.0,
        })
        .collect()
}
