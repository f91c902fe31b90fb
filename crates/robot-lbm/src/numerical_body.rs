//! The numerical body shared by the towing [`crate::tunnel`] and the free-running
//! [`crate::plant`]: one immersed-boundary [`FORCING`] and marker surface ([`BodyShape::markers`]),
//! BGK + Smagorinsky LES, `f32` populations, the same lattice speed, water and absorbing
//! layers, so that the identified damping table and the free-running plant agree.

use lbm::{Collision, LbmError, PhysicalParams, Units};

use crate::geometry::{RobotDimensions, Surface};

/// Lattice velocity of the largest expected flow speed (Mach 0.14 at that speed; the local
/// speed-up around the body stays well below the Mach limit).
pub const LATTICE_SPEED: f64 = 0.08;

/// Largest local Mach number before a run is stopped as diverged.
pub const MACH_LIMIT: f64 = 0.5;

/// Kinematic viscosity of water at 20 °C, m²/s.
pub const WATER_VISCOSITY: f64 = 1e-6;

/// Density of water, kg/m³.
pub const WATER_DENSITY: f64 = 1000.0;

/// The collision model for the robot's Reynolds numbers (3·10⁴-10⁵), every body case's
/// ([`lbm::cases::COLLISION`]): BGK with the Smagorinsky model, C_s = 0.16 (plain BGK is
/// unstable at any affordable grid there).
///
/// Not TRT: water's viscosity puts τ⁺ − 1/2 at about 1e-5, where TRT with any fixed magic
/// number (3/16, 1/4, 1/12) is linearly unstable in a uniform current oblique to the lattice's
/// axes. A 1 mm/s disturbance of the (0.2, 0.2) m/s current grew by ×2700 in 15 s (decaying
/// along an axis), the Smagorinsky term being too weak at small amplitudes to hold it; a body
/// moving with the current was then carried past it, and a towed robot felt a spurious yaw
/// moment. BGK + LES damps the same disturbance in every direction up to the plant's Mach
/// budget (`tests/oblique_current.rs`).
pub fn default_collision() -> Collision {
    lbm::cases::COLLISION
}

/// The lattice units of water on a grid of spacing `dx` sized for flows up to `max_speed`
/// (m/s, mapped to [`LATTICE_SPEED`]): the tunnel's, the plant's and their tests' lattice.
pub fn water_units(dx: f64, max_speed: f64) -> Result<Units, LbmError> {
    Units::new(PhysicalParams {
        viscosity: WATER_VISCOSITY,
        density: WATER_DENSITY,
        dx,
        max_velocity: max_speed,
        max_lattice_velocity: LATTICE_SPEED,
    })
}

/// Largest relaxation rate of the absorbing layers per step.
pub const SPONGE_STRENGTH: f64 = 0.1;

/// How the immersed boundary imposes a body, towed or free: forcing passes per step
/// (multi-direct forcing), marker spacing and how far inside the solid's surface the markers
/// sit, in cells.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Forcing {
    /// Direct-forcing passes per lattice step (1 = plain direct forcing).
    pub passes: usize,
    /// Marker spacing, cells.
    pub spacing: f64,
    /// Marker retraction, cells (see [`crate::geometry::Surface::retracted`]).
    pub retraction: f64,
}

/// The one forcing of every body, the towing tunnel's and the free-running plant's, so that
/// the identified damping and the moving robot see the same numerical body: one direct-forcing
/// pass on markers 0.8 cells apart sitting
/// [`lbm::cases::IB_WALL_OFFSET`] inside the surface, so that the hydrodynamic body is the
/// solid. One pass, not the validation cases' three: with three passes a released sphere
/// (R = 3 cells) ran 10-12 % faster than its towed drag predicts (with or without the
/// retraction), with one pass within 1 % (`tests/released_sphere.rs`); the validation cases use the same
/// ([`lbm::cases::FORCING_PASSES`]). The free body's coupling is implicit for any number of
/// passes ([`crate::rigid_body`]).
pub const FORCING: Forcing = Forcing {
    passes: lbm::cases::FORCING_PASSES,
    spacing: lbm::cases::MARKER_SPACING,
    retraction: lbm::cases::IB_WALL_OFFSET,
};

/// The shape of a body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BodyShape {
    /// The simplified robot ([`Surface::robot`]).
    Robot(RobotDimensions),
    /// A sphere of the given radius, m (a test body).
    Sphere(f64),
}

impl BodyShape {
    /// The solid's surface with markers about `spacing` m apart, on the solid.
    pub fn solid(&self, spacing: f64) -> Surface {
        match self {
            Self::Robot(d) => Surface::robot(d, spacing),
            Self::Sphere(r) => Surface::sphere(*r, spacing),
        }
    }

    /// The numerical body on a lattice of spacing `dx`: the solid's markers [`FORCING`]'s
    /// spacing apart and retracted by its depth (volume and signed distance the solid's).
    pub fn markers(&self, dx: f64) -> Surface {
        self.solid(FORCING.spacing * dx)
            .retracted(FORCING.retraction * dx)
    }
}
