//! 3-DOF horizontal Newton-Euler motion of a rigid body in the IB-LBM fluid.
//!
//! The body moves in the horizontal plane only (surge, sway, yaw; heave, roll and pitch are
//! held by buoyancy and the paper's assumptions). Generalised velocity
//! `q = [V_x, V_y, r]` in the **fluid (inertial) frame**, so Newton's law needs no Coriolis
//! term; the body-frame `ν = [u, v, r]` is `R(ψ)ᵀ q`.
//!
//! # The equations
//!
//! With the direct-forcing immersed boundary the fluid inside the marker surface stays part of
//! the lattice, and the IB reaction `F_IB` (what [`lbm::ImmersedBoundary`] returns) also
//! contains the force that accelerates that enclosed fluid. The hydrodynamic load on the real
//! body is therefore `F_IB + d/dt P_V`, with `P_V = ρ ∫_V [u_x, u_y, x u_y - y u_x] dV` the
//! enclosed fluid's momentum (the internal-mass correction of Uhlmann 2005 / Kempe & Fröhlich
//! 2012), and Newton-Euler reads
//!
//! ```text
//! M_b q̇ = T + F_IB(q) + dP_V/dt        M_b = diag(m, m, I_z),  T = thrust (fluid frame)
//! ```
//!
//! # Why it is implicit in F_IB and uses the lattice's P_V (the density ratio)
//!
//! The robot is lighter than the fluid it encloses: 6.7 kg against ρV = 7.07 kg for the dome
//! of [`Surface::robot`] (its legs and housings are line elements, [`crate::line_drag`];
//! with them resolved, 8.2 kg), **density ratio m/ρV = 0.95** (0.82). The usual rigid approximation
//! `dP_V/dt ≈ ρV q̇` moves `ρV` to the left, `(m - ρV) q̇ = …`, a negative mass, and the
//! coupling diverges (explicitly for m/ρV below ≈ 1.2; we saw it diverge at 0.82 even with
//! the implicit IB force below). Instead:
//! - the direct forcing is affine in the body velocity, with every pass of the multi-direct
//!   forcing ([`FORCING`]): marker `k` gets `F_k = g_k (U_k(q) - u_k)` with
//!   `g_k = α ρ_k A_k Δx/Δt`, `u_k` the velocity interpolated with Peskin's kernel (the
//!   unforced `u*_k` in the first pass, corrected by the earlier passes' spread force after)
//!   and `ρ_k` the gathered density, the same in every pass; so each pass's correction, and
//!   the sum of the passes, is linear in the marker velocities `U = B q` and `u*` together,
//!   `F_IB(q) = A - K q` (`B` the map from `q` to the markers' horizontal velocities). `A`
//!   is the reaction of markers at rest and the columns of `K` those of unit velocities in
//!   fluid at rest, four dry runs of the passes on the solver's gathered supports
//!   ([`lbm::ImmersedBoundary::trial`]; for one pass `K = Σ g_k B_kᵀ B_k`). The gather (the
//!   fluid at the markers' supports, read once per step) comes before the marker velocities
//!   are set, and the forcing then uses the same nodes; `F_IB` is implicit;
//! - `P_V` is summed from the lattice itself (smoothed volume fraction, see
//!   [`RigidBody::enclosed_momentum`]) and its change is used lagged, as the centred
//!   difference over the last two steps.
//!
//! Per lattice step (`M_x` the carried excess and `w` its filtered velocity, below; `n` per
//! axis):
//!
//! ```text
//! (M_b - M_x/n + Δt K) q^{n+1} = M_b q^n - M_x w^n / n + Δt (T + A) + (P_V^n - P_V^{n-2}) / 2
//! w^{n+1} = w^n + (q^{n+1} - w^n) / n              n ≥ CARRIED_LAG steps
//! ```
//!
//! Why two steps: the one-step difference `P_V^n - P_V^{n-1}` feeds back at the period-two
//! (Nyquist) frequency, where the lattice's enclosed fluid answers the forcing late (pressure
//! crosses the body at the lattice sound speed in several steps). The robot's enclosed fluid
//! had a yaw inertia `ρJ` = 0.105 kg·m² with resolved housings, against the body's 0.0603
//! (yaw density ratio 0.57; the dome alone encloses 0.064): with the one-step difference its yaw and sway
//! rattled at ±0.44 rad/s from step to step (bounded, so it looked like noise), and the
//! energy that radiated doubled the drag the free robot felt at 0.05 m/s. The centred
//! difference is the same rate for anything slower than a few steps and is blind to the
//! period-two mode (`tests/released_robot.rs`; in a probe the robot stayed smooth down to a
//! mass of 1 kg, density ratios 0.12 in translation and 0.09 in yaw).
//!
//! The left-hand matrix is positive definite while `M_b + Δt K > M_x / n` (robot at
//! Δx = 0.05 m: 6.7 + 32.2 > 3.0 kg, 0.060 + 0.59 > 0.056 kg·m²), and the markers then get the
//! velocities of `q^{n+1}`; the solver's returned reaction equals `A - K q^{n+1}` to
//! round-off (tested). Released spheres with density ratios 0.5, 0.82 and 1 accelerate
//! smoothly and monotonically (tested at Δx = 0.05 m, sound speeds 2.9 and 11.5 m/s); at the
//! terminal speed the thrust balances the IB reaction, and a towed body at that speed feels
//! that drag within 10 % (`tests/released_sphere.rs`: within 1 % with the one
//! [`FORCING`], which the towing tunnel uses too). The momentum of body plus exterior fluid,
//! `m q + P_lattice - P_V`, changes by the thrust and the excess given back only, up to the
//! lag of `P_V`.
//!
//! # The fluid the diffuse surface carries (the added mass is numerical)
//!
//! The forcing sets the kernel-interpolated velocity at each marker to the body's, and the
//! 4-point kernel reaches two cells to either side: the fluid within about
//! [`IB_INERTIA_OFFSET`] = 1.2 Δx outside the markers moves with the body, so the lattice's
//! body is the marker surface grown by that much, the solid grown by
//! `IB_INERTIA_OFFSET - FORCING.retraction` = 0.7 Δx (volume `V_e`, yaw moment `J_e`,
//! [`Surface::dilated`]). `F_IB` pays for the grown body's fluid `ρ V_e q̇` and for its
//! potential-flow added mass `C_a ρ V_e`; only the enclosed `ρ V` is given back, so the lattice
//! alone makes the body accelerate as if its added mass were `(1 + C_a) ρ V_e - ρ V` instead
//! of `C_a ρ V`. For a sphere of R = 3 Δx (`C_a = 1/2`) that is 25.6 kg (measured 26.8; 14.6
//! at R = 6 Δx) instead of 7.1 kg; the robot's is 35 kg at Δx = 0.05 m and 15 kg at 0.025 m
//! instead of about 4 kg (`examples/added_mass.rs`). The retraction of [`FORCING`] took a third
//! off (markers on the solid: sphere 44 kg, robot 51 kg at 0.05 m); the rest goes as Δx.
//!
//! # Giving the carried excess back
//!
//! The coupling removes that measured error of the immersed boundary: the lattice's excess
//! over the potential flow, `M_x` in surge and sway and `I_x` in yaw
//! ([`RigidBody::set_carried_excess`]; the plant measures it for its body and grid in a short
//! trial before it starts, `crate::plant::LbmPlant::excess_trial`), is given back to the
//! body as the force `M_x ẇ`, `w` the body velocity low-pass filtered over [`CARRIED_LAG`]
//! steps, implicit in `q^{n+1}` so that the impulse given back is exactly `M_x Δw`; `w` starts
//! at the enclosed fluid's velocity, so a body released in a current (water started at the
//! current) is not pushed by the excess as well (it overtook a 0.32 m/s current by 45 % at
//! 1 s). Steady motion is untouched (the terminal speeds, the towed drag). The layer needs the
//! excess only for the body's acceleration relative to the water, `q̇ - u̇`, so `w` filters
//! `q - u_a`, `u_a` the water round the body ([`RigidBody::ambient_velocity`]: a shell beyond
//! the carried layer, whose mean moves with 1.3 % of the robot's own velocity in still water,
//! which the plant's trial measures and scales the excess by). On `q` alone a body carried by
//! a changing current was pushed by `M_x u̇` as well: at Δx = 0.05 m a step of the current from
//! 0.2 to 0.25 m/s sent the robot to 0.359 m/s before it fell back to 0.26 m/s over 3 s; on
//! `q - u_a` it reaches 0.250 m/s at 0.4 s after the step and settles at 0.240 m/s (0.188 m/s
//! under 0.2 m/s; 0.241-0.242 at 22-30 s).
//!
//! Taking `M_x` off the body's side of the solve at once, `(M_b - M_x + Δt K) q^{n+1} = (M_b -
//! M_x) q^n + …`, fails: `M_b - M_x` is negative for the robot (6.7 - 24.3 kg at Δx = 0.05 m
//! with the carried-layer model), and with `Δt K` = 32 kg the step's factor on `q^n` is below
//! -1: the robot diverged within 0.3 s. Through the filter the high frequencies see the body's
//! own mass and the lattice's instantaneous `Δt K`, and the excess acts only on motion slower
//! than the filter, where the lattice's added mass has formed. How slow the filter must be
//! depends on the excess against what the step holds, `M_b + Δt K`: with `M_x / n` at 0.34 of
//! it (the robot's modelled yaw excess at Δx = 0.05 m, n = 2) the yaw diverged after 1.2 s, at
//! 0.17 (n = 4) it held, and the robot's measured 3.9 kg·m² at Δx = 0.1 m with n = 8 (0.49)
//! made the open-water runs diverge; so `n` is the larger of [`CARRIED_LAG`] = 8 steps and
//! `M_x / (CARRIED_SHARE (M_b + Δt K))`, [`CARRIED_SHARE`] = 0.1, per axis (the robot at Δx =
//! 0.05 m: 8.2 steps in surge, 12.5 in yaw; at 0.1 m 19 and 39). With the filter's
//! velocity lagging by `n Δt q̇`, `F t / u - m` from rest counts `M_x n Δt / t` more;
//! `F Δt / Δu` does not. An explicit filter (the force from `q^n - w^n`) gives back only
//! `(n - 1) / n` of the excess.
//!
//! The carried-layer model, `M_x = (1 + 1/2) ρ (V_e - V)` and `I_x = ρ (J_e - J)`, explains the
//! sphere's excess (18.6 kg against the measured 19.6 kg at Δx = 0.05 m, 0.24 against 0.20
//! kg·m²) but not the robot's (24.3 kg against 32.0 kg, 0.45 against 0.81 kg·m²): its legs
//! (radius 0.015 m) are thinner than the retraction at Δx = 0.05 m and collapse onto their
//! axes, carrying more than the model counts, and its cylinders moving broadside have
//! `C_a` = 1, not 1/2. So the plant measures the excess instead of modelling it.
//!
//! Measured (`examples/added_mass.rs`, `F Δt / Δu - m` over 0.3-0.6 / 0.6-0.9 s under 0.5 N,
//! Δx = 0.05 m; the drag of the faster body counts as mass too, about 1.8 kg for the robot
//! at 0.6-0.9 s): sphere R = 0.15 m 26.8 kg -> 7.7 / 7.2 kg (potential flow 7.07), robot
//! 35 -> 5.1 / 5.0 kg (4.1); yaw: the sphere's 0.20 kg·m² of numerical added inertia -> 0.011
//! / 0.003 (0 in potential flow), the robot's 0.79 -> 0.12 / 0.07 kg·m² (its yaw filter is
//! 12.5 steps long, so the second interval still sees the filter's start).
//!
//! Counting the carried layer as enclosed fluid (the lagged term `ρ V_e` times the enclosed
//! mean velocity) brings the sphere to the grown sphere's 13.7 kg and the robot to about
//! 18 kg, but that lagged term then exceeds what the lattice gives back at once and the
//! coupling feeds the lattice's sound: spheres at density ratios 0.2 and 0.5 in a closed
//! 2 m × 1 m × 1 m box diverged within 1-5 s, also with three forcing passes (a stiffer
//! `Δt K`, 47 kg for the sphere at Δx = 0.05 m). Its mean over the grown volume instead
//! (20 kg) is not the cure either.

use lbm::{Fluid, ImmersedBoundary, Markers, Real};
use nalgebra::{Matrix3, Vector3};
use robot::RobotError;

use crate::geometry::Surface;
use crate::line_drag::LineDrag;
use crate::numerical_body::FORCING;
use crate::Error;
use sums::Candidates;

mod sums;

/// Gain α of the direct forcing (Eq. 18; 2 with Guo's half-force velocity).
pub const FORCING_GAIN: f64 = 2.0;

/// How far outside its markers the diffuse surface carries fluid with the body, in cells: a
/// sphere's added mass with the 4-point kernel is that of a rigid sphere this much larger
/// moving with its enclosed fluid (module docs; measured with one forcing pass 1.19 / 1.22 /
/// 1.25 / 1.22 Δx with the markers at radii of 3, 2.5, 2 and 1.5 cells, 1.12 Δx at 6 cells,
/// 1.24 Δx for [`FORCING`]'s markers at 2.5 cells, 1.24 Δx with three passes too; the
/// steady-Stokes radius of one such marker is 1.255 Δx, Kallemov et al. 2016).
pub const IB_INERTIA_OFFSET: f64 = 1.2;

/// Gap between the markers' horizontal reach and the shell of
/// [`RigidBody::ambient_velocity`], cells: beyond the carried layer (1.2 cells).
pub const AMBIENT_GAP: f64 = 2.0;

/// Width of the shell of [`RigidBody::ambient_velocity`], cells.
pub const AMBIENT_WIDTH: f64 = 3.0;

/// Shortest time constant of the low-pass filter through which the carried excess is given
/// back, in lattice steps (module docs: 2 steps let the robot's yaw diverge).
pub const CARRIED_LAG: f64 = 8.0;

/// Largest share of what one step holds, `M_b + Δt K`, that the excess may take per filter
/// step, `M_x / n` (module docs: 0.17-0.18 held, 0.34 and 0.49 diverged).
pub const CARRIED_SHARE: f64 = 0.1;

/// Inertia of the body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// Mass, kg.
    pub mass: f64,
    /// Yaw moment of inertia about the body origin, kg·m².
    pub yaw_inertia: f64,
}

/// Pose and velocity in the fluid frame (positions in the lattice's coordinates, node
/// `(i, j, k)` at `(i, j, k) Δx`).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BodyState {
    /// Position of the body origin `[x, y, z]`, m (z is held).
    pub position: [f64; 3],
    /// Heading ψ, rad (continuous, not wrapped).
    pub heading: f64,
    /// `q = [V_x, V_y, r]`: velocity in the fluid frame, m/s, and yaw rate, rad/s.
    pub velocity: [f64; 3],
    /// The enclosed fluid's momentum `[P_x, P_y, L_z]` at the start of the last two steps
    /// (last first; kg·m/s, kg·m²/s), for the lagged internal-fluid correction; `None`
    /// before the first step.
    pub enclosed_momentum: Option<[[f64; 3]; 2]>,
    /// The velocity `w` low-pass filtered with [`CARRIED_LAG`], whose rate times the carried
    /// excess is given back to the body (module docs); `None` before the first step.
    pub carried_velocity: Option<[f64; 3]>,
}

impl BodyState {
    /// Body-frame velocity `ν = [u, v, r]`.
    pub fn body_velocity(&self) -> [f64; 3] {
        let (s, c) = self.heading.sin_cos();
        let [vx, vy, r] = self.velocity;
        [c * vx + s * vy, -s * vx + c * vy, r]
    }
}

/// Generalised horizontal loads `[F_x, F_y, N]` (N, N, N·m) of one lattice step, fluid frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepLoads {
    /// The immersed-boundary reaction the solver returned.
    pub immersed_boundary: [f64; 3],
    /// The drag of the line elements ([`crate::line_drag`]).
    pub line_drag: [f64; 3],
    /// The hydrodynamic load on the body: the reaction and the line drag plus the
    /// enclosed-fluid correction and the excess given back.
    pub hydrodynamic: [f64; 3],
}

/// The parts of a coupled lattice step, announced to a caller that times them (the robot
/// crate keeps no clock): see [`RigidBody::step_observed`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Marker placement and what the step reads from the lattice, in two concurrent halves
    /// (`RigidBody::read_fluid`): the immersed boundary's gather (the fluid at the markers'
    /// kernel supports and its interpolation at the markers, `lbm::ImmersedBoundary::gather`),
    /// the body's linear response and the enclosed-fluid sum, beside the line elements'
    /// sample and the ambient shell's velocity.
    Gather,
    /// The implicit body solve.
    Coupling,
    /// The direct forcing and spreading (`lbm::ImmersedBoundary::force`).
    Forcing,
    /// The lattice's stream-collide step.
    Fluid,
    /// The body update and the caller's bookkeeping until the next step.
    Body,
}

/// What [`RigidBody::read_fluid`] reads for a coupled step.
struct FluidReading {
    /// `(K, A)` of the immersed boundary's reaction `A - K q`.
    response: (Matrix3<f64>, Vector3<f64>),
    /// The enclosed fluid's momentum ([`RigidBody::enclosed_momentum`]).
    enclosed: Vector3<f64>,
    /// [`RigidBody::ambient_velocity`].
    ambient: [f64; 2],
}

/// A rigid body coupled to a fluid through its marker surface.
#[derive(Clone, Debug)]
pub struct RigidBody {
    surface: Surface,
    inertia: Inertia,
    ib: ImmersedBoundary,
    markers: Markers,
    lines: LineDrag,
    /// The nodes that may lie inside the body, and the pose they were found at.
    candidates: Candidates,
    /// The lattice's excess inertia `[M_x, M_y, I_x]` given back ([`Self::set_carried_excess`]).
    excess: Vector3<f64>,
}

impl RigidBody {
    /// A body of the given surface and inertia (mass and yaw inertia finite and > 0).
    pub fn new(surface: Surface, inertia: Inertia) -> Result<Self, Error> {
        for (name, value) in [("mass", inertia.mass), ("yaw_inertia", inertia.yaw_inertia)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::Robot(RobotError::InvalidParameter {
                    name,
                    value,
                    requirement: "finite and > 0",
                }));
            }
        }
        let n = surface.points.len();
        Ok(Self {
            markers: Markers {
                positions: vec![[0.0; 3]; n],
                velocities: vec![[0.0; 3]; n],
                areas: surface.areas.clone(),
            },
            surface,
            inertia,
            ib: ImmersedBoundary::new(FORCING.passes, FORCING_GAIN)?,
            lines: LineDrag::default(),
            candidates: Candidates::default(),
            excess: Vector3::zeros(),
        })
    }

    /// The marker surface (body frame).
    pub fn surface(&self) -> &Surface {
        &self.surface
    }

    /// The inertia.
    pub fn inertia(&self) -> Inertia {
        self.inertia
    }

    /// The markers as last handed to the solver (fluid frame).
    pub fn markers(&self) -> &Markers {
        &self.markers
    }

    fn place(&mut self, state: &BodyState) {
        self.surface
            .place_into(state.position, state.heading, &mut self.markers.positions);
    }

    /// Holds the body at its pose, moving with its present velocity (a towed or fixed body),
    /// forces the fluid for its next step and returns the IB reaction plus the line elements'
    /// drag, `[F_x, F_y, N]`.
    pub fn hold<R: Real>(
        &mut self,
        fluid: &mut Fluid<R>,
        state: &BodyState,
    ) -> Result<[f64; 3], Error> {
        self.place(state);
        set_marker_velocities(&mut self.markers, state, state.velocity);
        self.lines.gather(fluid, &self.surface.lines, state)?;
        let load = self.ib.apply(fluid, &self.markers, state.position)?;
        let drag = self.lines.spread(fluid, state.velocity)?;
        Ok([
            load.force[0] + drag[0],
            load.force[1] + drag[1],
            load.torque[2] + drag[2],
        ])
    }

    /// One coupled lattice step under the thrust `[T_x, T_y, N]` (fluid frame): solves the
    /// implicit body update (module docs), forces the fluid, steps it and moves the body.
    ///
    /// On a fluid error the body state is left unchanged.
    pub fn step<R: Real>(
        &mut self,
        fluid: &mut Fluid<R>,
        state: &mut BodyState,
        thrust: [f64; 3],
    ) -> Result<StepLoads, Error> {
        self.step_observed(fluid, state, thrust, &mut |_| {})
    }

    /// [`Self::step`], calling `enter` as each [`Phase`] begins (in the order coupling,
    /// forcing, fluid, body), so that a benchmark can time the phases of the real step.
    ///
    /// The step runs on the thread pool, one hand-off from the calling thread per step: its
    /// parallel parts (the gather, the enclosed and ambient sums, the lattice step) then fork
    /// from a pool thread, where each would otherwise hand its work to the pool and wait for
    /// it to come back (a scheduling delay each on a loaded machine).
    pub fn step_observed<R: Real>(
        &mut self,
        fluid: &mut Fluid<R>,
        state: &mut BodyState,
        thrust: [f64; 3],
        enter: &mut (impl FnMut(Phase) + Send),
    ) -> Result<StepLoads, Error> {
        rayon::scope(|_| self.coupled_step(fluid, state, thrust, enter))
    }

    /// [`Self::step_observed`] on the calling thread.
    fn coupled_step<R: Real>(
        &mut self,
        fluid: &mut Fluid<R>,
        state: &mut BodyState,
        thrust: [f64; 3],
        enter: &mut impl FnMut(Phase),
    ) -> Result<StepLoads, Error> {
        enter(Phase::Gather);
        let units = *fluid.units();
        let dt = units.dt;
        self.place(state);
        let FluidReading {
            response: (k, a),
            enclosed,
            ambient: [ambient_x, ambient_y],
        } = self.read_fluid(fluid, state)?;
        enter(Phase::Coupling);
        let (k_lines, a_lines) = self.lines.linear_response();
        let (k, a) = (k + k_lines, a + a_lines);
        let [last, before_last] = state
            .enclosed_momentum
            .map_or([enclosed; 2], |p| p.map(Vector3::from));
        let correction = 0.5 * (enclosed - before_last);
        let m_b = Vector3::new(
            self.inertia.mass,
            self.inertia.mass,
            self.inertia.yaw_inertia,
        );
        let q_old = Vector3::from(state.velocity);
        // the excess is given back on the acceleration relative to the water round the body
        // (a body carried by a changing current is not pushed by it); `w` starts at the
        // enclosed fluid's velocity relative to it (0 in water started as the current)
        let ambient = Vector3::new(ambient_x, ambient_y, 0.0);
        let w = state.carried_velocity.map_or_else(
            || {
                let rho = units.density;
                let fluid_mass = Vector3::new(
                    rho * self.surface.volume,
                    rho * self.surface.volume,
                    rho * self.surface.yaw_moment,
                );
                enclosed.component_div(&fluid_mass) - ambient
            },
            Vector3::from,
        );
        let excess = self.excess;
        // per axis 1/n, n the filter's steps: at least CARRIED_LAG, longer where the excess is
        // large against what the step itself holds (M_x / n at most CARRIED_SHARE of it)
        let filter = Vector3::from_fn(|i, _| {
            let held = m_b[i] + dt * k[(i, i)];
            (CARRIED_SHARE * held / excess[i].abs()).min(1.0 / CARRIED_LAG)
        });
        let lhs = Matrix3::from_diagonal(&(m_b - excess.component_mul(&filter))) + k * dt;
        let rhs = m_b.component_mul(&q_old)
            - excess.component_mul(&(w + ambient)).component_mul(&filter)
            + (Vector3::from(thrust) + a) * dt
            + correction;
        let q_new = lhs
            .lu()
            .solve(&rhs)
            .filter(|q| q.iter().all(|v| v.is_finite()))
            .ok_or(RobotError::NonFiniteState { after: 0.0 })?;
        let q: [f64; 3] = q_new.into();
        set_marker_velocities(&mut self.markers, state, q);
        enter(Phase::Forcing);
        let load = self.ib.force(fluid, &self.markers, state.position)?;
        let line_drag = self.lines.spread(fluid, q)?;
        enter(Phase::Fluid);
        fluid.step()?;
        enter(Phase::Body);
        let reaction = [load.force[0], load.force[1], load.torque[2]];
        state.velocity = q;
        state.position[0] += dt * q[0];
        state.position[1] += dt * q[1];
        state.heading += dt * q[2];
        state.enclosed_momentum = Some([enclosed.into(), last.into()]);
        let relative = q_new - ambient - w;
        let given_back = excess.component_mul(&filter).component_mul(&relative) / dt;
        state.carried_velocity = Some((w + relative.component_mul(&filter)).into());
        Ok(StepLoads {
            immersed_boundary: reaction,
            line_drag,
            hydrodynamic: core::array::from_fn(|i| {
                reaction[i] + line_drag[i] + correction[i] / dt + given_back[i]
            }),
        })
    }

    /// What a coupled step reads from the lattice before the body solve ([`FluidReading`]),
    /// in two concurrent halves of similar cost: the immersed boundary's gather, its linear
    /// response and the enclosed fluid's momentum (whose sum reads the gathered nodes), beside
    /// the line elements' sample and the ambient shell. Each result is computed as on its own,
    /// so bit for bit as in the serial order.
    fn read_fluid<R: Real>(
        &mut self,
        fluid: &Fluid<R>,
        state: &BodyState,
    ) -> Result<FluidReading, Error> {
        let Self {
            surface,
            ib,
            markers,
            lines,
            candidates,
            ..
        } = self;
        let (body, ambient) = rayon::join(
            || -> Result<_, Error> {
                candidates.refresh(surface, fluid.units().dx, fluid.size(), state);
                ib.gather(fluid, markers)?;
                let response = linear_response(ib, markers, fluid, state)?;
                let enclosed = sums::enclosed_sum(surface, ib, fluid, state, &candidates.nodes);
                Ok((response, enclosed))
            },
            || -> Result<_, Error> {
                lines.gather(fluid, &surface.lines, state)?;
                Ok(sums::ambient_velocity(surface, fluid, state))
            },
        );
        let (response, enclosed) = body?;
        Ok(FluidReading {
            response,
            enclosed: Vector3::from(enclosed),
            ambient: ambient?,
        })
    }

    /// The excess inertia `[M_x, M_y, I_x]` (kg, kg, kg·m²) the coupling gives back (module
    /// docs), zero until set.
    pub fn carried_excess(&self) -> [f64; 3] {
        self.excess.into()
    }

    /// Sets the inertia the lattice adds to the body beyond its physical added mass, which the
    /// coupling then gives back (module docs; the plant measures it, `crate::plant`).
    pub fn set_carried_excess(&mut self, excess: [f64; 3]) {
        self.excess = Vector3::from(excess);
    }

    /// The enclosed fluid's momentum `[P_x, P_y, L_z]` from the lattice: `ρV` times the mean
    /// velocity of the nodes inside and `ρJ` times their mean angular velocity, the means
    /// weighted by the smoothed volume fraction `φ = clamp(1/2 - d/Δx, 0, 1)` (`d` the signed
    /// distance). Means rather than sums: as the body advances, nodes enter the volume at the
    /// front with fluid that is still being accelerated and leave at the rear, and a sum would
    /// count that exchange as a spurious drag `≈ ρ A U ΔU`; the mean is steady in steady
    /// motion, and it follows the lattice (not the body), which keeps the coupling stable.
    pub fn enclosed_momentum<R: Real>(&self, fluid: &Fluid<R>, state: &BodyState) -> [f64; 3] {
        let nodes: Vec<_> =
            sums::node_box(&self.surface, fluid.units().dx, fluid.size(), state).collect();
        sums::enclosed_sum(&self.surface, &self.ib, fluid, state, &nodes)
    }

    /// The mean horizontal fluid velocity on a vertical cylindrical shell round the body,
    /// `[u_x, u_y]` (m/s): radii [`AMBIENT_GAP`] to `AMBIENT_GAP + AMBIENT_WIDTH` cells beyond
    /// its markers' horizontal reach, over their height, weighted by a `sin²` bump across the
    /// shell so that the mean moves smoothly with the body. It changes with the water round the
    /// body (a current arriving), and only by a small share of the body's own velocity (its
    /// induced flow, which a sphere's dipole averages out of a concentric shell; measured by
    /// the plant's trial).
    pub fn ambient_velocity<R: Real>(&self, fluid: &Fluid<R>, state: &BodyState) -> [f64; 2] {
        sums::ambient_velocity(&self.surface, fluid, state)
    }

    /// The IB reaction `A - K q` the solver would return for the markers at `state` moving
    /// with `q` (for tests).
    pub fn predicted_reaction<R: Real>(
        &mut self,
        fluid: &Fluid<R>,
        state: &BodyState,
        q: [f64; 3],
    ) -> Result<[f64; 3], Error> {
        self.place(state);
        self.ib.gather(fluid, &self.markers)?;
        let (k, a) = linear_response(&mut self.ib, &mut self.markers, fluid, state)?;
        Ok((a - k * Vector3::from(q)).into())
    }
}

/// Sets the markers' velocities to those of the body at `state` moving with `q`.
fn set_marker_velocities(markers: &mut Markers, state: &BodyState, q: [f64; 3]) {
    let c = state.position;
    for (x, u) in markers.positions.iter().zip(markers.velocities.iter_mut()) {
        *u = [
            q[0] - q[2] * (x[1] - c[1]),
            q[1] + q[2] * (x[0] - c[0]),
            0.0,
        ];
    }
}

/// `(K, A)` of `F_IB(q) = A - K q` for the markers `ib` gathered: the forcing passes are
/// linear in the marker velocities and the fluid's together (module docs), so `A` is the
/// reaction of markers at rest and the columns of `K` those of unit body velocities in fluid
/// at rest ([`lbm::ImmersedBoundary::trial`]).
fn linear_response<R: Real>(
    ib: &mut ImmersedBoundary,
    markers: &mut Markers,
    fluid: &Fluid<R>,
    state: &BodyState,
) -> Result<(Matrix3<f64>, Vector3<f64>), Error> {
    let reaction = |load: lbm::Load| Vector3::new(load.force[0], load.force[1], load.torque[2]);
    set_marker_velocities(markers, state, [0.0; 3]);
    let a = reaction(ib.trial(fluid, markers, state.position, true)?);
    let mut k = Matrix3::zeros();
    for axis in 0..3 {
        let mut unit = [0.0; 3];
        unit[axis] = 1.0;
        set_marker_velocities(markers, state, unit);
        let column = reaction(ib.trial(fluid, markers, state.position, false)?);
        k.set_column(axis, &-column);
    }
    Ok((k, a))
}

#[cfg(test)]
mod tests;
