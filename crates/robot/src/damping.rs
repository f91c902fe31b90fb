//! The damping table: identified hydrodynamic damping `F = a·u + b·u|u|` per disturbance.
//!
//! One table is read by the surrogate plant (its "true" damping) and by the controller (its
//! prediction model and the adaptation of that model). Each axis holds a list of fits, one per
//! cross-flow (disturbance) speed: the surge fits are indexed by the water's speed across the
//! surge axis, which is how the paper's Fig. 8 / Eq. 38 characterise a sway current. Between
//! two entries the coefficients are interpolated linearly; outside the table they are held at
//! the end values. Units: `a` in N·s/m (N·s·m/rad for yaw), `b` in N·s²/m² (N·s²·m/rad²).
//!
//! JSON schema (`resources/damping_table.json`):
//! ```json
//! { "source": "text",
//!   "surge": [ {"cross_speed": 0.0, "a": -0.0307, "b": 28.2862, "r2": null}, ... ],
//!   "sway":  [ ... same shape ... ],
//!   "yaw":   {"a": 0.02, "b": 0.01},
//!   "grid_study": [ {"dx": 0.05, "a": 0.01, "b": 33.3}, ... ] }
//! ```
//!
//! `grid_study` (optional, absent from the paper's table) holds the towed IB-LBM robot's
//! still-water fit on every lattice of the characterisation's grid study. The IB-LBM plant runs
//! on a coarser lattice than the one the table was identified on, and its diffuse interface
//! thickens the body, so it drags more; [`DampingTable::lattice_excess`] says how much, and the
//! plant gives that excess back (`robot_lbm::plant`).

use serde::{Deserialize, Serialize};

/// One least-squares fit `F = a·u + b·u|u|` at one cross-flow speed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DampingFit {
    /// Speed of the water across this axis during the fit, m/s (0 = still water).
    pub cross_speed: f64,
    /// Linear coefficient.
    pub a: f64,
    /// Quadratic coefficient.
    pub b: f64,
    /// Coefficient of determination of the fit, where it was identified.
    #[serde(default)]
    pub r2: Option<f64>,
}

/// Yaw damping `N = a·r + b·r|r|` (the paper identifies none; see the crate docs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct YawDamping {
    /// Linear coefficient, N·m·s/rad.
    pub a: f64,
    /// Quadratic coefficient, N·m·s²/rad².
    pub b: f64,
}

/// Damping coefficients per axis and disturbance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DampingTable {
    /// Where the numbers come from.
    pub source: String,
    /// Surge fits, sorted by `cross_speed`.
    pub surge: Vec<DampingFit>,
    /// Sway fits, sorted by `cross_speed`.
    pub sway: Vec<DampingFit>,
    /// Yaw damping.
    pub yaw: YawDamping,
    /// The still-water fit of the towed IB-LBM robot per lattice, sorted by `dx` (module docs);
    /// empty for a table that is not the IB-LBM's.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub grid_study: Vec<LatticeFit>,
}

/// The towed IB-LBM robot's still-water surge fit `F = a·u + b·u|u|` on one lattice.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LatticeFit {
    /// Lattice spacing, m.
    pub dx: f64,
    /// Linear coefficient, N·s/m.
    pub a: f64,
    /// Quadratic coefficient, N·s²/m².
    pub b: f64,
}

/// Drag `F = a·w + b·w|w|` that an IB-LBM lattice puts on the robot beyond the table's still
/// water (`w` the speed relative to the water).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ExcessDrag {
    /// Linear coefficient, N·s/m.
    pub a: f64,
    /// Quadratic coefficient, N·s²/m².
    pub b: f64,
}

/// Why a damping table was refused.
#[derive(Debug, Clone, PartialEq)]
pub enum DampingTableError {
    /// The JSON did not parse or did not have the schema's shape.
    Parse(String),
    /// An axis has no entry.
    EmptyAxis(&'static str),
    /// An axis is not sorted by strictly increasing, non-negative, finite `cross_speed`.
    Unsorted(&'static str),
    /// A coefficient is not finite.
    NotFinite(&'static str),
    /// The grid study is not sorted by strictly increasing, positive, finite `dx`.
    GridStudy,
}

impl std::fmt::Display for DampingTableError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Parse(e) => write!(f, "damping table does not parse: {e}"),
            Self::EmptyAxis(axis) => write!(f, "damping table: axis {axis} has no fit"),
            Self::Unsorted(axis) => write!(
                f,
                "damping table: {axis} fits must have strictly increasing, finite, non-negative cross_speed"
            ),
            Self::NotFinite(axis) => write!(f, "damping table: {axis} has a non-finite coefficient"),
            Self::GridStudy => write!(
                f,
                "damping table: grid_study must have strictly increasing, finite, positive dx and finite coefficients"
            ),
        }
    }
}

impl std::error::Error for DampingTableError {}

/// The paper's identified surge damping in still water (Eq. 37).
pub const PAPER_STATIC: DampingFit = DampingFit {
    cross_speed: 0.0,
    a: -0.0307,
    b: 28.2862,
    r2: None,
};
/// The paper's surge damping under a 0.3 m/s sway disturbance (Eq. 38).
pub const PAPER_SWAY_03: DampingFit = DampingFit {
    cross_speed: 0.3,
    a: 7.1857,
    b: 15.4976,
    r2: None,
};

impl DampingTable {
    /// The paper's table: Eq. 37 and Eq. 38 in surge, the same in sway by the body's symmetry,
    /// and our yaw choice `N = 0.02 r + 0.01 r|r|` (the paper gives none).
    pub fn paper() -> Self {
        Self {
            source: "paper Eq. 37 (still water) and Eq. 38 (0.3 m/s sway disturbance); sway = surge by symmetry; yaw: our choice".into(),
            surge: vec![PAPER_STATIC, PAPER_SWAY_03],
            sway: vec![PAPER_STATIC, PAPER_SWAY_03],
            yaw: YawDamping { a: 0.02, b: 0.01 },
            grid_study: Vec::new(),
        }
    }

    /// Parses and validates a table from JSON.
    pub fn from_json(text: &str) -> Result<Self, DampingTableError> {
        let table: Self =
            serde_json::from_str(text).map_err(|e| DampingTableError::Parse(e.to_string()))?;
        table.validate()?;
        Ok(table)
    }

    /// The table as pretty JSON (the resource file's format).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a damping table always serialises")
    }

    /// Checks ordering and finiteness of every axis.
    pub fn validate(&self) -> Result<(), DampingTableError> {
        for (axis, fits) in [("surge", &self.surge), ("sway", &self.sway)] {
            if fits.is_empty() {
                return Err(DampingTableError::EmptyAxis(axis));
            }
            if fits.iter().any(|f| !(f.a.is_finite() && f.b.is_finite())) {
                return Err(DampingTableError::NotFinite(axis));
            }
            let speeds_ok = fits
                .iter()
                .all(|f| f.cross_speed.is_finite() && f.cross_speed >= 0.0)
                && fits.windows(2).all(|w| w[0].cross_speed < w[1].cross_speed);
            if !speeds_ok {
                return Err(DampingTableError::Unsorted(axis));
            }
        }
        if !(self.yaw.a.is_finite() && self.yaw.b.is_finite()) {
            return Err(DampingTableError::NotFinite("yaw"));
        }
        let grid_ok = self
            .grid_study
            .iter()
            .all(|g| g.dx.is_finite() && g.dx > 0.0 && g.a.is_finite() && g.b.is_finite())
            && self.grid_study.windows(2).all(|w| w[0].dx < w[1].dx);
        if !grid_ok {
            return Err(DampingTableError::GridStudy);
        }
        Ok(())
    }

    /// The drag the IB-LBM robot has at lattice spacing `dx` beyond this table's still water
    /// (`surge` at cross speed 0): the grid study's fit interpolated linearly in `dx` (through
    /// the table's own fit at `dx` = 0: a lattice finer than the study's finest has the
    /// finest one's excess scaled down with `dx`; beyond the coarsest, extrapolated from the
    /// two coarsest), less the table's. `None` without a grid study.
    pub fn lattice_excess(&self, dx: f64) -> Option<ExcessDrag> {
        let (a0, b0) = self.surge_at(0.0);
        let mut points = vec![LatticeFit {
            dx: 0.0,
            a: a0,
            b: b0,
        }];
        points.extend(self.grid_study.iter().copied());
        if points.len() < 2 || !dx.is_finite() {
            return None;
        }
        let upper = points
            .partition_point(|p| p.dx < dx)
            .clamp(1, points.len() - 1);
        let (lo, hi) = (points[upper - 1], points[upper]);
        let t = (dx - lo.dx) / (hi.dx - lo.dx);
        Some(ExcessDrag {
            a: lo.a + t * (hi.a - lo.a) - a0,
            b: lo.b + t * (hi.b - lo.b) - b0,
        })
    }

    /// Surge coefficients `(a, b)` for a given speed of the water across the surge axis.
    pub fn surge_at(&self, cross_speed: f64) -> (f64, f64) {
        interpolate(&self.surge, cross_speed.abs())
    }

    /// Sway coefficients `(a, b)` for a given speed of the water across the sway axis.
    pub fn sway_at(&self, cross_speed: f64) -> (f64, f64) {
        interpolate(&self.sway, cross_speed.abs())
    }
}

/// Linear interpolation in `cross_speed`, held constant outside the table (NaN for a NaN speed).
fn interpolate(fits: &[DampingFit], speed: f64) -> (f64, f64) {
    if speed.is_nan() {
        return (f64::NAN, f64::NAN);
    }
    let first = fits[0];
    let last = fits[fits.len() - 1];
    if speed <= first.cross_speed {
        return (first.a, first.b);
    }
    if speed >= last.cross_speed {
        return (last.a, last.b);
    }
    let upper = fits.partition_point(|f| f.cross_speed <= speed);
    let (lo, hi) = (fits[upper - 1], fits[upper]);
    let t = (speed - lo.cross_speed) / (hi.cross_speed - lo.cross_speed);
    (lo.a + t * (hi.a - lo.a), lo.b + t * (hi.b - lo.b))
}

/// Damping force `a·u + b·u|u|` on a body moving at `u` relative to the water, made passive.
///
/// Eq. 37's `a` is slightly negative, so the plain law would push the robot forward below
/// `u₀ = -a/b` (1.1 mm/s for Eq. 37) and hold it there at a spurious equilibrium. When `a < 0`
/// and `b > 0`, the law is therefore replaced below `u₁ = 2u₀` by the quadratic bridge
/// `(b/2)·u|u|`, which meets the law at `u₁` (both give `2a²/b`): the force is continuous,
/// strictly increasing, zero only at `u = 0`, and never adds energy (`F·u ≥ 0`). Above `u₁`
/// (2.2 mm/s for Eq. 37) the identified law holds unchanged, so terminal speeds are the roots
/// of `a·u + b·u² = X`. With `a ≥ 0` the law is used everywhere.
pub fn damping_force(a: f64, b: f64, u: f64) -> f64 {
    let speed = u.abs();
    if a < 0.0 && b > 0.0 && b * speed < -2.0 * a {
        0.5 * b * u * speed
    } else {
        a * u + b * u * speed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_hits_the_entries_and_the_midpoint() {
        let t = DampingTable::paper();
        assert_eq!(t.surge_at(0.0), (-0.0307, 28.2862));
        assert_eq!(t.surge_at(0.3), (7.1857, 15.4976));
        assert_eq!(t.surge_at(0.9), (7.1857, 15.4976));
        let (a, b) = t.surge_at(-0.15);
        assert!((a - (-0.0307 + 7.1857) / 2.0).abs() < 1e-12);
        assert!((b - (28.2862 + 15.4976) / 2.0).abs() < 1e-12);
    }

    #[test]
    fn json_round_trip_and_validation() {
        let t = DampingTable::paper();
        assert_eq!(DampingTable::from_json(&t.to_json()).unwrap(), t);
        let mut bad = t.clone();
        bad.surge.swap(0, 1);
        assert_eq!(bad.validate(), Err(DampingTableError::Unsorted("surge")));
        assert!(matches!(
            DampingTable::from_json("{"),
            Err(DampingTableError::Parse(_))
        ));
    }

    #[test]
    fn the_lattice_excess_interpolates_the_grid_study_in_dx() {
        let mut t = DampingTable::paper();
        assert_eq!(t.lattice_excess(0.05), None);
        let fit = |dx, a, b| LatticeFit { dx, a, b };
        t.grid_study = vec![fit(0.025, 0.0, 38.2862), fit(0.05, 1.0, 58.2862)];
        t.validate().unwrap();
        let close =
            |e: ExcessDrag, a: f64, b: f64| (e.a - a).abs() < 1e-12 && (e.b - b).abs() < 1e-12;
        // on a grid of the study: its fit less the table's (a -0.0307, b 28.2862)
        assert!(close(t.lattice_excess(0.05).unwrap(), 1.0307, 30.0));
        assert!(close(t.lattice_excess(0.025).unwrap(), 0.0307, 10.0));
        // between grids, and towards the table's own fit at dx = 0
        assert!(close(t.lattice_excess(0.0375).unwrap(), 0.5307, 20.0));
        assert!(close(t.lattice_excess(0.0125).unwrap(), 0.01535, 5.0));
        // beyond the coarsest: the two coarsest grids' line
        assert!(close(t.lattice_excess(0.075).unwrap(), 2.0307, 50.0));
        assert_eq!(DampingTable::from_json(&t.to_json()).unwrap(), t);
        t.grid_study.swap(0, 1);
        assert_eq!(t.validate(), Err(DampingTableError::GridStudy));
    }

    proptest::proptest! {
        #[test]
        fn any_fit_with_positive_b_gives_a_passive_increasing_continuous_force(
            a in -1.0..10.0f64, b in 0.1..40.0f64, u in -1.0..1.0f64, du in 1e-9..1e-3f64,
        ) {
            let (f, g) = (damping_force(a, b, u), damping_force(a, b, u + du));
            proptest::prop_assert!(f * u >= 0.0);
            proptest::prop_assert!(g > f);
            // Lipschitz: the slope never exceeds that of the law at the larger speed.
            let slope = a.abs() + 2.0 * b * (u.abs() + du);
            proptest::prop_assert!(g - f <= slope * du * (1.0 + 1e-9) + 1e-15);
        }
    }

    #[test]
    fn damping_is_increasing_passive_and_the_law_above_the_bridge() {
        let (a, b) = (PAPER_STATIC.a, PAPER_STATIC.b);
        // 0.1 m/s in still water: -0.00307 + 0.282862 N.
        assert!((damping_force(a, b, 0.1) - 0.279792).abs() < 1e-9);
        assert!((damping_force(a, b, -0.1) + 0.279792).abs() < 1e-9);
        // The bridge meets the law at u1 = -2a/b: both give 2a²/b.
        let u1 = -2.0 * a / b;
        let meet = 2.0 * a * a / b;
        assert!((damping_force(a, b, u1 * (1.0 - 1e-12)) - meet).abs() < 1e-15);
        assert!((damping_force(a, b, u1 * (1.0 + 1e-12)) - meet).abs() < 1e-15);
        let mut previous = damping_force(a, b, -0.01);
        for i in -999..=1000 {
            let u = i as f64 * 1e-5;
            let f = damping_force(a, b, u);
            assert!(f > previous, "not increasing at u = {u}");
            assert!(f * u >= 0.0, "not passive at u = {u}");
            previous = f;
        }
        // A non-negative linear coefficient keeps the plain law everywhere.
        assert!((damping_force(7.1857, 15.4976, 1e-4) - (7.1857e-4 + 15.4976e-8)).abs() < 1e-18);
    }
}
