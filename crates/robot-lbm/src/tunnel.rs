//! The towing tunnel ([`Tunnel`]): the characterisation rig that identifies the robot's damping.
//!
//! A body held at rest in a uniform stream is, by Galilean invariance, a body towed through
//! still water. The stream `W` enters at `x_min` (velocity boundary), leaves at `x_max`
//! (zero-gradient outflow); the side, bottom and top faces are free-slip, so the walls take no
//! boundary layer. By default the lattice velocity of the stream is
//! [`crate::numerical_body::LATTICE_SPEED`] whatever `W`, so every speed costs the same number
//! of steps for the same distance travelled; [`Tunnel::time_step_speed`] tows on the plant's
//! lattice time step instead. The force is
//! averaged over the second half of the run (the wake of a bluff body at Re ~ 10⁴-10⁵ is
//! unsteady). The body is held at rest by the same immersed boundary as the free-running
//! plant's ([`crate::numerical_body::FORCING`] on [`crate::numerical_body::BodyShape::markers`]).

use lbm::fluid::Boundary;
use lbm::{Collision, Fluid, FluidConfig, Sponge};
use robot::RobotError;

use crate::geometry::Surface;
use crate::numerical_body::{default_collision, water_units, MACH_LIMIT, SPONGE_STRENGTH};
use crate::rigid_body::{BodyState, Inertia, RigidBody};
use crate::Error;

/// A towed-body run: a body at rest in a uniform stream.
#[derive(Clone, Debug, PartialEq)]
pub struct Tunnel {
    /// Lattice spacing, m.
    pub dx: f64,
    /// Box `[length, width, depth]`, m.
    pub size: [f64; 3],
    /// Distance from the inlet to the body origin, m.
    pub upstream: f64,
    /// Stream speed W, m/s (> 0).
    pub speed: f64,
    /// Heading of the body's surge axis in the tunnel frame, rad.
    pub heading: f64,
    /// Distance the stream travels during the run, m (force averaged over the second half).
    pub travel: f64,
    /// Collision model.
    pub collision: Collision,
    /// Absorbing layers per face, m (`[x_min, x_max, y_min, y_max, z_min, z_max]`).
    pub sponge: [f64; 6],
    /// The flow speed the lattice time step is sized for (mapped to [`crate::numerical_body::LATTICE_SPEED`], at
    /// least `speed`), m/s: `None` for the stream's own (every speed costs the same steps), or
    /// the plant's [`crate::plant::EXPERIMENT_FLOW_SPEED`] to tow on the plant's own lattice
    /// (on a coarse grid the drag depends on the time step: +7 % at Δx = 0.05 m, 0.2 m/s, with
    /// the plant's, +1.4 % at 0.025 m; `results/characterize/README.md`).
    pub time_step_speed: Option<f64>,
}

/// What a tunnel run measured.
#[derive(Clone, Debug, PartialEq)]
pub struct TunnelResult {
    /// Mean load on the body `[F_x, F_y, N]` over the second half, tunnel frame, N and N·m.
    pub mean_load: [f64; 3],
    /// Standard deviation of `F_x` over the second half, N.
    pub fx_std: f64,
    /// `(time, F_x, F_y)` at every step, s and N.
    pub series: Vec<(f64, f64, f64)>,
    /// Lattice cells.
    pub cells: usize,
    /// Lattice steps.
    pub steps: u64,
}

impl Tunnel {
    /// A tunnel for the robot: 2.4 m × 1.4 m × 1.0 m, body 0.8 m downstream of the inlet,
    /// 8 m of travel, the default collision, absorbing layers 0.5 m at the outlet and 0.2 m
    /// at the inlet (without them the weakly damped sound of the τ ≈ 1/2 lattice, reflected
    /// between inlet and outlet, grows until the Mach limit). No layers on the side walls:
    /// relaxing towards the free stream there narrows the tunnel and raised the drag by 25-33 %
    /// (a sphere's towed drag then disagreed with its free-running terminal speed).
    pub fn robot(dx: f64, speed: f64, heading: f64) -> Self {
        Self {
            dx,
            size: [2.4, 1.4, 1.0],
            upstream: 0.8,
            speed,
            heading,
            travel: 8.0,
            collision: default_collision(),
            sponge: [0.2, 0.5, 0.0, 0.0, 0.0, 0.0],
            time_step_speed: None,
        }
    }

    /// Lattice cells along x, y, z.
    pub fn cells(&self) -> [usize; 3] {
        self.size.map(|l| (l / self.dx).round().max(4.0) as usize)
    }

    /// Runs the body of marker surface `surface` (the numerical body,
    /// [`crate::numerical_body::BodyShape::markers`] on this grid) held in the stream;
    /// `progress` gets the fraction done.
    pub fn run(
        &self,
        surface: &Surface,
        mut progress: impl FnMut(f64),
    ) -> Result<TunnelResult, Error> {
        if !(self.speed > 0.0 && self.speed.is_finite() && self.travel > 0.0) {
            return Err(RobotError::InvalidParameter {
                name: "speed",
                value: self.speed,
                requirement: "finite and > 0, with a positive travel",
            }
            .into());
        }
        let time_step_speed = self.time_step_speed.unwrap_or(self.speed);
        if !(time_step_speed >= self.speed) {
            return Err(RobotError::InvalidParameter {
                name: "time_step_speed",
                value: time_step_speed,
                requirement: "at least the stream's speed",
            }
            .into());
        }
        let units = water_units(self.dx, time_step_speed)?;
        let cells = self.cells();
        let stream = [self.speed, 0.0, 0.0];
        let mut fluid = Fluid::<f32>::new(FluidConfig {
            size: cells,
            units,
            collision: self.collision,
            faces: [
                Boundary::Velocity(stream),
                Boundary::Outflow,
                Boundary::FreeSlip,
                Boundary::FreeSlip,
                Boundary::FreeSlip,
                Boundary::FreeSlip,
            ],
            body_force: [0.0; 3],
            mach_limit: MACH_LIMIT,
        })?;
        fluid.set_sponge(Sponge {
            thickness: self.sponge,
            strength: SPONGE_STRENGTH,
            velocity: stream,
        })?;
        fluid.initialise(|_| stream);
        let mut body = RigidBody::new(
            surface.clone(),
            Inertia {
                mass: 1.0,
                yaw_inertia: 1.0,
            },
        )?;
        let state = BodyState {
            position: [
                self.upstream,
                0.5 * (cells[1] - 1) as f64 * self.dx,
                0.5 * (cells[2] - 1) as f64 * self.dx,
            ],
            heading: self.heading,
            velocity: [0.0; 3],
            enclosed_momentum: None,
            carried_velocity: None,
        };
        let steps = (self.travel / (self.speed * units.dt)).ceil() as u64;
        let report_every = (steps / 100).max(1);
        let mut series = Vec::with_capacity(steps as usize);
        let mut loads = Vec::with_capacity(steps as usize);
        for step in 0..steps {
            let load = body.hold(&mut fluid, &state)?;
            fluid.step()?;
            series.push((fluid.time(), load[0], load[1]));
            loads.push(load);
            if (step + 1) % report_every == 0 {
                progress((step + 1) as f64 / steps as f64);
            }
        }
        let tail = &loads[loads.len() / 2..];
        let n = tail.len() as f64;
        let mean_load: [f64; 3] =
            core::array::from_fn(|i| tail.iter().map(|l| l[i]).sum::<f64>() / n);
        let fx_std = (tail
            .iter()
            .map(|l| (l[0] - mean_load[0]).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        Ok(TunnelResult {
            mean_load,
            fx_std,
            series,
            cells: cells.iter().product(),
            steps,
        })
    }
}

/// Body-frame surge damping from a tunnel load: the stream seen by the body is
/// `R(ψ)ᵀ [W, 0]`, and the damping is the load component opposing the surge motion.
pub fn surge_damping(heading: f64, load: [f64; 3]) -> f64 {
    let (s, c) = heading.sin_cos();
    -(c * load[0] + s * load[1])
}

/// The tunnel heading for a body moving forward at surge speed `u` through water that moves
/// at `v` across it (body frame): the stream seen by the body is `[-u, v]`.
pub fn heading_for(u: f64, v: f64) -> f64 {
    (-v).atan2(-u)
}
