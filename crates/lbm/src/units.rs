//! Physical (SI) and lattice units.
//!
//! The user gives the kinematic viscosity `ν` [m²/s], the density `ρ` [kg/m³], the lattice
//! spacing `Δx` [m], the largest velocity the flow will see `U` [m/s] and the lattice velocity
//! that `U` shall map to, `u_lat` (a Mach-number budget: `Ma = u_lat / c_s`, `c_s = 1/√3`).
//! Then `Δt = u_lat Δx / U` and, from Eq. 14, `τ = ν Δt / (c_s² Δx²) + 1/2`.
//! Inside the solver everything is in lattice units (`Δx = Δt = ρ₀ = 1`).

use crate::LbmError;

/// The inputs from which the lattice units are derived.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicalParams {
    /// Kinematic viscosity ν [m²/s].
    pub viscosity: f64,
    /// Reference density ρ₀ [kg/m³].
    pub density: f64,
    /// Lattice spacing Δx [m].
    pub dx: f64,
    /// Largest expected flow speed U [m/s].
    pub max_velocity: f64,
    /// Lattice velocity that `max_velocity` maps to (≈ 0.05-0.1; Mach = this × √3).
    pub max_lattice_velocity: f64,
}

/// Conversion between SI and lattice units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Units {
    /// Lattice spacing Δx [m].
    pub dx: f64,
    /// Time step Δt [s].
    pub dt: f64,
    /// Reference density ρ₀ [kg/m³] (lattice density 1).
    pub density: f64,
    /// Kinematic viscosity ν [m²/s].
    pub viscosity: f64,
}

impl Units {
    /// Units for a lattice-unit problem (Δx = 1 m, U = 1 m/s mapped to `max_lattice_velocity`,
    /// ρ₀ = 1000 kg/m³) with the viscosity chosen so that the relaxation time is `tau`: the
    /// set-up of benchmarks and lattice-level tests.
    pub fn lattice(tau: f64, max_lattice_velocity: f64) -> Result<Self, LbmError> {
        Self::new(PhysicalParams {
            viscosity: (tau - 0.5) / 3.0 / max_lattice_velocity,
            density: 1000.0,
            dx: 1.0,
            max_velocity: 1.0,
            max_lattice_velocity,
        })
    }

    /// Derives Δt from the Mach budget (see the module docs).
    pub fn new(p: PhysicalParams) -> Result<Self, LbmError> {
        let positive = [
            ("viscosity", p.viscosity),
            ("density", p.density),
            ("dx", p.dx),
            ("max_velocity", p.max_velocity),
            ("max_lattice_velocity", p.max_lattice_velocity),
        ];
        for (name, value) in positive {
            if !(value > 0.0 && value.is_finite()) {
                return Err(LbmError::InvalidParameter(format!(
                    "{name} must be positive and finite, got {value}"
                )));
            }
        }
        if p.max_lattice_velocity > 0.3 {
            return Err(LbmError::InvalidParameter(format!(
                "max_lattice_velocity {} exceeds 0.3 (Mach 0.5): compressibility errors dominate",
                p.max_lattice_velocity
            )));
        }
        let dt = p.max_lattice_velocity * p.dx / p.max_velocity;
        Ok(Self {
            dx: p.dx,
            dt,
            density: p.density,
            viscosity: p.viscosity,
        })
    }

    /// Lattice viscosity `ν Δt / Δx²`.
    pub fn lattice_viscosity(&self) -> f64 {
        self.viscosity * self.dt / (self.dx * self.dx)
    }

    /// Relaxation time τ of Eq. 14.
    pub fn tau(&self) -> f64 {
        3.0 * self.lattice_viscosity() + 0.5
    }

    /// m/s → lattice velocity.
    pub fn velocity_to_lattice(&self, u: f64) -> f64 {
        u * self.dt / self.dx
    }

    /// Lattice velocity → m/s.
    pub fn velocity_to_si(&self, u: f64) -> f64 {
        u * self.dx / self.dt
    }

    /// Force density N/m³ → lattice force density.
    pub fn force_density_to_lattice(&self, f: f64) -> f64 {
        f * self.dt * self.dt / (self.density * self.dx)
    }

    /// Lattice force → N (a lattice force density summed over lattice volumes).
    pub fn force_to_si(&self, f: f64) -> f64 {
        f * self.density * self.dx.powi(4) / (self.dt * self.dt)
    }

    /// Lattice torque → N·m.
    pub fn torque_to_si(&self, m: f64) -> f64 {
        self.force_to_si(m) * self.dx
    }

    /// Lattice density deviation `ρ - 1` → pressure deviation `p - p₀` [Pa] (Eq. 17, `p = ρ c_s²`).
    pub fn pressure_to_si(&self, rho_minus_one: f64) -> f64 {
        rho_minus_one * crate::lattice::CS2 * self.density * (self.dx / self.dt).powi(2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq14_and_round_trips() {
        let u = Units::new(PhysicalParams {
            viscosity: 1e-6,
            density: 1000.0,
            dx: 0.05,
            max_velocity: 0.4,
            max_lattice_velocity: 0.1,
        })
        .unwrap();
        assert!((u.dt - 0.0125).abs() < 1e-15);
        assert!((u.tau() - (0.5 + 3.0 * 1e-6 * 0.0125 / 0.0025)).abs() < 1e-15);
        assert!((u.velocity_to_lattice(0.4) - 0.1).abs() < 1e-15);
        assert!((u.velocity_to_si(u.velocity_to_lattice(0.123)) - 0.123).abs() < 1e-15);
        // 1 N/m³ over 1 m³ is 1 N: lattice force density x lattice volume -> N
        let f_lat = u.force_density_to_lattice(1.0) * (1.0 / u.dx).powi(3);
        assert!((u.force_to_si(f_lat) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rejects_nonsense() {
        let p = PhysicalParams {
            viscosity: -1.0,
            density: 1000.0,
            dx: 0.05,
            max_velocity: 0.4,
            max_lattice_velocity: 0.1,
        };
        assert!(matches!(Units::new(p), Err(LbmError::InvalidParameter(_))));
    }
}
