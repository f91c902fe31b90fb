//! The MPC quadratic programme (paper Eq. 25-30) and its Clarabel solver.
//!
//! Error model about the reference (Eq. 24, discretised with Euler as in Eq. 27):
//!
//! ```text
//! x̃(j+1) = (I + T A_t(j)) x̃(j) + T B_t (τ(j) - τ_d(j)) + r(j),   τ(j) = τ(k-1) + Σ_{i≤j} Δτ(i)
//! ```
//!
//! which is the increment-extended model of Eq. 25-27 with the state `ζ = [x̃, τ̃(k-1)]`
//! written with `τ` instead of `τ̃ = τ - τ_d` (so that `Δτ` is the real increment even where
//! `τ_d` changes along the horizon). `r(j) = x_d(j) + T ẋ_d(j) - x_d(j+1)` is the reference's
//! own defect under the Euler step: non-zero only where the reference is not a ramp (the
//! rectangle's corners, the line's acceleration), it lets the preview see a corner coming.
//! `Δτ(i) = 0` for `i ≥ Nc`.
//!
//! Decision vector `z = [τₛ(0), …, τₛ(Nc-1), ε]`, the planned commands with the yaw channel
//! scaled, `τₛ = [X, Y, N/yaw_scale]` (see [`RobotParams::yaw_scale`]). This is Eq. 28's
//! `[Δτ, ε]` after the invertible change of variables `Δτ(i) = τ(i) - τ(i-1)`: the cost and the
//! solution are the same, but Eq. 30 then touches 3 variables per row instead of up to 15,
//! which halves the solver's time. Cost (Eq. 28):
//! `Σ_{j=1}^{Np} x̃(j)ᵀ Q x̃(j) + Σ_i Δτₛ(i)ᵀ R Δτₛ(i) + ρ₂ ε² + ρ₁ ε`, condensed to
//! `½ zᵀ P z + qᵀ z` (P upper-triangular, as Clarabel wants). Constraints, all `A z + s = b,
//! s ≥ 0`:
//! - Eq. 29, hard: `|τₛ(i) - τₛ(i-1)| ≤ Δmax` per channel (`τ(-1)` = the previous command);
//! - Eq. 30, hard, with the box replaced by the set the propellers deliver without
//!   saturating: `|X(i)| + |Y(i)| + |N(i)|/yaw_scale ≤ 2√2·thrust_max` (8 facets per step);
//! - soft, with the slack `ε ≥ 0`: predicted surge and sway speed `|u(j)|, |v(j)| ≤ v_max + ε`
//!   every [`SOFT_STRIDE`] samples and at `Np` (a speed cannot run away between two checks
//!   0.5 s apart with the 1 N/sample increment limit; each checked sample costs 4 dense rows).
//!
//! Hard bounds are shrunk by 1e-7 (relative) so that the solver's feasibility tolerance never
//! puts a command outside the true bounds.
//!
//! Solver reuse: the sparsity of `P` and `A` is fixed by `(Np, Nc)`; after the first sample the
//! solver's data are overwritten in place (`update_P/q/A/b`), which keeps its allocations and
//! its symbolic factorisation. Clarabel is an interior-point method and has no warm start.
//! Presolve and equilibration are off: with them off a solve depends only on the data of that
//! sample, so a solver rebuilt after an FMU-state restore gives bit-identical commands (the
//! yaw scaling above already conditions the problem).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{Matrix6, Matrix6x3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::params::{ControllerConfig, RobotParams, Weights};

/// Relative shrink of the hard bounds (see the module docs).
const BOUND_MARGIN: f64 = 1e-7;
/// Interior-point iteration limit (a solve takes 8-15).
const MAX_ITERATIONS: u32 = 100;

/// Outcome of one QP, as the FMU output `qp_status` reports it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum QpStatus {
    /// 0: solved to full accuracy.
    Solved,
    /// 1: solved to reduced accuracy; the solution is used.
    SolvedReducedAccuracy,
    /// 2: infeasible (the previous command violates the current bounds, e.g. after
    /// `thrust_max` was lowered); the command steps back towards the bounds.
    Infeasible,
    /// 3: iteration limit; the previous plan is followed.
    IterationLimit,
    /// 4: numerical failure or no progress; the previous plan is followed.
    NumericalFailure,
    /// 5: non-finite measurement or problem data; the previous plan is followed.
    NonFiniteData,
    /// 6: the solver refused the problem at setup; the previous plan is followed.
    SetupFailed,
}

impl QpStatus {
    /// The integer code of the FMU output `qp_status`.
    pub fn code(self) -> i32 {
        match self {
            Self::Solved => 0,
            Self::SolvedReducedAccuracy => 1,
            Self::Infeasible => 2,
            Self::IterationLimit => 3,
            Self::NumericalFailure => 4,
            Self::NonFiniteData => 5,
            Self::SetupFailed => 6,
        }
    }

    /// Whether the QP's solution was used.
    pub fn is_solved(self) -> bool {
        matches!(self, Self::Solved | Self::SolvedReducedAccuracy)
    }
}

/// One sample `j` of the horizon: the discretised linearisation at the reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HorizonStep {
    /// `I + T A_t(j)`.
    pub transition: Matrix6<f64>,
    /// Reference input `τ_d(j)`.
    pub tau_ref: Vector3<f64>,
    /// Reference defect `r(j)`.
    pub defect: Vector6<f64>,
    /// Reference body velocity `ν_d(j)` (for the soft speed bound).
    pub nu_ref: Vector3<f64>,
}

/// The condensed QP and its solver, sized for one `(Np, Nc)`.
pub struct Mpc {
    np: usize,
    nc: usize,
    weights: Weights,
    increment_max: f64,
    speed_limit: f64,
    thrust_bound: f64,
    /// `T B_t`.
    input_matrix: Matrix6x3<f64>,
    /// `diag(1, 1, yaw_scale)`: scaled to real command.
    scale: Vector3<f64>,
    /// Horizon samples where the soft speed bound is checked.
    soft_points: Vec<usize>,
    /// `∂x̃(j)/∂τₛ(i)` for j = 1..Np (row-major by j), i = 0..Nc-1.
    sensitivity: Vec<Matrix6x3<f64>>,
    /// Free response `x̃(j)` for j = 1..Np with all `τ(i) = 0`.
    free: Vec<Vector6<f64>>,
    p_values: Vec<f64>,
    q: Vec<f64>,
    a_values: Vec<f64>,
    b: Vec<f64>,
    p_pattern: (Vec<usize>, Vec<usize>),
    a_pattern: (Vec<usize>, Vec<usize>),
    column: Vec<(usize, f64)>,
    solver: Option<DefaultSolver<f64>>,
}

impl std::fmt::Debug for Mpc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mpc")
            .field("np", &self.np)
            .field("nc", &self.nc)
            .finish_non_exhaustive()
    }
}

/// Samples between two checks of the soft speed bound.
pub const SOFT_STRIDE: usize = 5;

/// The facet signs of the deliverable set, `σ_f = (±1, ±1, ±1)`.
fn facet(f: usize) -> Vector3<f64> {
    let sign = |bit: usize| if f & bit == 0 { 1.0 } else { -1.0 };
    Vector3::new(sign(1), sign(2), sign(4))
}

impl Mpc {
    /// A QP for the configuration's horizons, weights and bounds (config validated by caller).
    pub fn new(config: &ControllerConfig, params: &RobotParams) -> Self {
        let (np, nc) = (config.horizon_p, config.horizon_c);
        let mut input_matrix = Matrix6x3::zeros();
        let inertia = Vector3::new(params.mass, params.mass, params.yaw_inertia);
        for i in 0..3 {
            input_matrix[(3 + i, i)] = config.sample_time / inertia[i];
        }
        let mut soft_points: Vec<usize> = (SOFT_STRIDE..=np).step_by(SOFT_STRIDE).collect();
        if soft_points.last() != Some(&np) {
            soft_points.push(np);
        }
        let rows = 14 * nc + 4 * soft_points.len() + 1;
        let mut mpc = Self {
            np,
            nc,
            weights: config.weights,
            increment_max: config.increment_max,
            speed_limit: config.speed_limit,
            thrust_bound: params.thrust_bound(),
            input_matrix,
            scale: Vector3::new(1.0, 1.0, params.yaw_scale()),
            soft_points,
            sensitivity: vec![Matrix6x3::zeros(); np * nc],
            free: vec![Vector6::zeros(); np],
            p_values: Vec::new(),
            q: vec![0.0; 3 * nc + 1],
            a_values: Vec::new(),
            b: vec![0.0; rows],
            p_pattern: (Vec::new(), Vec::new()),
            a_pattern: (Vec::new(), Vec::new()),
            column: Vec::new(),
            solver: None,
        };
        let n = mpc.variables();
        let (mut colptr, mut rowval) = (vec![0], Vec::new());
        for col in 0..n {
            let rows = if col < 3 * nc { 0..=col } else { col..=col };
            rowval.extend(rows);
            colptr.push(rowval.len());
        }
        mpc.p_values = vec![0.0; rowval.len()];
        mpc.p_pattern = (colptr, rowval);
        let (mut colptr, mut rowval) = (vec![0], Vec::new());
        let mut column = Vec::new();
        for col in 0..n {
            mpc.a_column(col, &mut column);
            rowval.extend(column.iter().map(|&(row, _)| row));
            colptr.push(rowval.len());
        }
        mpc.a_values = vec![0.0; rowval.len()];
        mpc.a_pattern = (colptr, rowval);
        mpc.column = column;
        mpc
    }

    /// Number of QP variables, `3·Nc + 1`.
    pub fn variables(&self) -> usize {
        3 * self.nc + 1
    }

    /// Number of QP constraints, `14·Nc + 4·(soft points) + 1`.
    pub fn constraints(&self) -> usize {
        self.b.len()
    }

    /// `∂x̃(j)/∂τₛ(i)`, j = 1..Np.
    fn xi(&self, j: usize, i: usize) -> &Matrix6x3<f64> {
        &self.sensitivity[(j - 1) * self.nc + i]
    }

    /// Entries `(row, value)` of column `col` of `A`, rows increasing.
    fn a_column(&self, col: usize, out: &mut Vec<(usize, f64)>) {
        let nc = self.nc;
        out.clear();
        let soft_row = |s: usize| 14 * nc + 4 * s;
        if col == 3 * nc {
            for s in 0..self.soft_points.len() {
                out.extend((0..4).map(|k| (soft_row(s) + k, -1.0)));
            }
            out.push((soft_row(self.soft_points.len()), -1.0));
            return;
        }
        let (i, c) = (col / 3, col % 3);
        let next = i + 1 < nc;
        out.push((col, 1.0));
        if next {
            out.push((col + 3, -1.0));
        }
        out.push((3 * nc + col, -1.0));
        if next {
            out.push((3 * nc + col + 3, 1.0));
        }
        out.extend((0..8).map(|f| (6 * nc + 8 * i + f, facet(f)[c])));
        for (s, &j) in self.soft_points.iter().enumerate() {
            if j <= i {
                continue;
            }
            let xi = self.xi(j, i);
            let (su, sv) = (xi[(3, c)], xi[(4, c)]);
            out.extend([
                (soft_row(s), su),
                (soft_row(s) + 1, -su),
                (soft_row(s) + 2, sv),
                (soft_row(s) + 3, -sv),
            ]);
        }
    }

    /// Solves the QP for the error `x̃(0)`, the previous command and the horizon (`Np + 1`
    /// steps; the last one only supplies `ν_d(Np)`). Returns the planned real increments
    /// `Δτ(0..Nc)` when solved.
    pub fn solve(
        &mut self,
        error: &Vector6<f64>,
        tau_prev: &Vector3<f64>,
        steps: &[HorizonStep],
    ) -> (Option<Vec<Vector3<f64>>>, QpStatus) {
        debug_assert_eq!(steps.len(), self.np + 1);
        self.predict(error, steps);
        self.fill(tau_prev, steps);
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !(finite(&self.p_values) && finite(&self.q) && finite(&self.a_values) && finite(&self.b))
        {
            return (None, QpStatus::NonFiniteData);
        }
        let solver = match self.solver.as_mut() {
            Some(solver) => {
                let updated = solver
                    .update_P(&self.p_values)
                    .and_then(|()| solver.update_q(&self.q))
                    .and_then(|()| solver.update_A(&self.a_values))
                    .and_then(|()| solver.update_b(&self.b));
                if updated.is_err() {
                    self.solver = None;
                    return (None, QpStatus::SetupFailed);
                }
                solver
            }
            None => match self.build_solver() {
                Some(solver) => self.solver.insert(solver),
                None => return (None, QpStatus::SetupFailed),
            },
        };
        solver.solve();
        let status = match solver.solution.status {
            SolverStatus::Solved => QpStatus::Solved,
            SolverStatus::AlmostSolved => QpStatus::SolvedReducedAccuracy,
            SolverStatus::PrimalInfeasible
            | SolverStatus::DualInfeasible
            | SolverStatus::AlmostPrimalInfeasible
            | SolverStatus::AlmostDualInfeasible => QpStatus::Infeasible,
            SolverStatus::MaxIterations | SolverStatus::MaxTime => QpStatus::IterationLimit,
            _ => QpStatus::NumericalFailure,
        };
        let x = &solver.solution.x;
        if !status.is_solved() {
            return (None, status);
        }
        if !finite(x) {
            return (None, QpStatus::NumericalFailure);
        }
        let mut previous = *tau_prev;
        let plan = (0..self.nc)
            .map(|i| {
                let tau =
                    Vector3::new(x[3 * i], x[3 * i + 1], x[3 * i + 2]).component_mul(&self.scale);
                let increment = tau - previous;
                previous = tau;
                increment
            })
            .collect();
        (Some(plan), status)
    }

    fn build_solver(&self) -> Option<DefaultSolver<f64>> {
        let n = self.variables();
        let m = self.constraints();
        let p = CscMatrix::new(
            n,
            n,
            self.p_pattern.0.clone(),
            self.p_pattern.1.clone(),
            self.p_values.clone(),
        );
        let a = CscMatrix::new(
            m,
            n,
            self.a_pattern.0.clone(),
            self.a_pattern.1.clone(),
            self.a_values.clone(),
        );
        let settings = DefaultSettings {
            verbose: false,
            presolve_enable: false,
            equilibrate_enable: false,
            max_iter: MAX_ITERATIONS,
            ..DefaultSettings::default()
        };
        let cones = [SupportedConeT::NonnegativeConeT(m)];
        DefaultSolver::new(&p, &self.q, &a, &self.b, &cones, settings).ok()
    }

    /// Free response (all `τ(i) = 0`) and sensitivities over the horizon.
    fn predict(&mut self, error: &Vector6<f64>, steps: &[HorizonStep]) {
        let (np, nc) = (self.np, self.nc);
        let scaled_input = self.input_matrix * nalgebra::Matrix3::from_diagonal(&self.scale);
        let mut x = *error;
        for (j, step) in steps.iter().take(np).enumerate() {
            x = step.transition * x - self.input_matrix * step.tau_ref + step.defect;
            self.free[j] = x;
            let applied = j.min(nc - 1);
            for i in 0..nc {
                let mut next = if j == 0 {
                    Matrix6x3::zeros()
                } else {
                    step.transition * self.sensitivity[(j - 1) * nc + i]
                };
                if i == applied {
                    next += scaled_input;
                }
                self.sensitivity[j * nc + i] = next;
            }
        }
    }

    /// `P`, `q`, `A`, `b` values for the current prediction.
    fn fill(&mut self, tau_prev: &Vector3<f64>, steps: &[HorizonStep]) {
        let (np, nc) = (self.np, self.nc);
        let w = self.weights;
        let q_diag = Vector6::new(
            w.position, w.position, w.heading, w.velocity, w.velocity, w.yaw_rate,
        );
        let tau_scaled = tau_prev.component_div(&self.scale);
        // P = 2(ΞᵀQΞ + DᵀRD), q = 2ΞᵀQ x_free - 2R τₛ(-1) (upper triangle, column-major);
        // D is the difference operator τ → Δτ.
        let mut p_index = 0;
        for col in 0..3 * nc {
            let (ic, cc) = (col / 3, col % 3);
            for row in 0..=col {
                let (ir, cr) = (row / 3, row % 3);
                let mut h = 0.0;
                for j in (ic.max(ir) + 1)..=np {
                    let (xr, xc) = (self.xi(j, ir), self.xi(j, ic));
                    for s in 0..6 {
                        h += xr[(s, cr)] * q_diag[s] * xc[(s, cc)];
                    }
                }
                if row == col {
                    h += w.increment * if ic + 1 < nc { 2.0 } else { 1.0 };
                } else if cr == cc && ir + 1 == ic {
                    h -= w.increment;
                }
                self.p_values[p_index] = 2.0 * h;
                p_index += 1;
            }
            let mut g = 0.0;
            for j in (ic + 1)..=np {
                let xi = self.xi(j, ic);
                let free = &self.free[j - 1];
                for s in 0..6 {
                    g += xi[(s, cc)] * q_diag[s] * free[s];
                }
            }
            if ic == 0 {
                g -= w.increment * tau_scaled[cc];
            }
            self.q[col] = 2.0 * g;
        }
        self.p_values[p_index] = 2.0 * w.slack_quadratic;
        self.q[3 * nc] = w.slack_linear;

        let mut column = std::mem::take(&mut self.column);
        let mut a_index = 0;
        for col in 0..self.variables() {
            self.a_column(col, &mut column);
            for &(_, value) in &column {
                self.a_values[a_index] = value;
                a_index += 1;
            }
        }
        self.column = column;

        let shrink = 1.0 - BOUND_MARGIN;
        for row in 0..3 * nc {
            let previous = if row < 3 { tau_scaled[row] } else { 0.0 };
            self.b[row] = self.increment_max * shrink + previous;
            self.b[3 * nc + row] = self.increment_max * shrink - previous;
        }
        for row in 6 * nc..14 * nc {
            self.b[row] = self.thrust_bound * shrink;
        }
        for (s, &j) in self.soft_points.iter().enumerate() {
            let speed = steps[j].nu_ref + self.free[j - 1].fixed_rows::<3>(3);
            let row = 14 * nc + 4 * s;
            self.b[row] = self.speed_limit - speed.x;
            self.b[row + 1] = self.speed_limit + speed.x;
            self.b[row + 2] = self.speed_limit - speed.y;
            self.b[row + 3] = self.speed_limit + speed.y;
        }
        let last = self.b.len() - 1;
        self.b[last] = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_follow_the_horizons() {
        let config = ControllerConfig::default();
        let mpc = Mpc::new(&config, &RobotParams::default());
        assert_eq!(mpc.variables(), 16);
        // Soft speed bound at j = 5, 10, 15, 20.
        assert_eq!(mpc.constraints(), 14 * 5 + 4 * 4 + 1);
        // P: full upper triangle of 15 plus the slack.
        assert_eq!(mpc.p_pattern.1.len(), 15 * 16 / 2 + 1);
    }

    #[test]
    fn at_the_reference_with_the_reference_input_nothing_changes() {
        let config = ControllerConfig::default();
        let params = RobotParams::default();
        let mut mpc = Mpc::new(&config, &params);
        let tau_ref = Vector3::new(0.5, -0.2, 0.0);
        let step = HorizonStep {
            transition: Matrix6::identity(),
            tau_ref,
            defect: Vector6::zeros(),
            nu_ref: Vector3::new(0.1, 0.0, 0.0),
        };
        let steps = vec![step; config.horizon_p + 1];
        let (plan, status) = mpc.solve(&Vector6::zeros(), &tau_ref, &steps);
        assert_eq!(status, QpStatus::Solved);
        for increment in plan.unwrap() {
            assert!(increment.norm() < 1e-6, "{increment}");
        }
    }
}
