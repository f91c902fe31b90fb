//! The IB-LBM robot: the spherical robot of [`robot`] as an immersed body in the D3Q19 fluid
//! of [`lbm`] (no FFI, no I/O, never prints). All quantities at the interface are SI.
//!
//! - [`geometry`]: the robot's marker surface (hemispherical shell, propeller housings) and
//!   test bodies, with the signed distance used for the enclosed fluid.
//! - [`line_drag`]: the parts too thin to resolve (legs, housings) as drag line elements.
//! - [`rigid_body`]: the 3-DOF Newton-Euler coupling of a marker surface to the fluid
//!   (implicit in the immersed-boundary force, with the enclosed fluid's momentum).
//! - [`numerical_body`]: the settings the tunnel and the plant share (lattice speed, water,
//!   collision model, absorbing layers).
//! - [`plant`]: the free-running IB-LBM plant [`plant::LbmPlant`] (fidelity 1 of the plant FMU).
//! - [`tunnel`]: the towing tunnel, the characterisation rig that identifies the damping table.
//!
//! Place in the workspace: `plant-fmu` wraps [`plant::LbmPlant`]; `aquafmu cfd` and
//! `aquafmu characterize` run the tunnel and the plant.
#![forbid(unsafe_code)]

pub mod geometry;
pub mod line_drag;
pub mod numerical_body;
pub mod plant;
pub mod rigid_body;
pub mod tunnel;

use robot::RobotError;

/// Why the IB-LBM robot refused a configuration or a step.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// The robot model refused a parameter or its state became non-finite.
    Robot(RobotError),
    /// The fluid refused a configuration (or a tunnel run diverged: the message says where
    /// in the tunnel and when).
    Fluid(lbm::LbmError),
    /// The plant's fluid diverged.
    Diverged {
        /// World position `[x, y, z]` of the cell where it was found, m.
        position: [f64; 3],
        /// Plant time of the lattice step that diverged, s.
        time: f64,
        /// What was found there.
        reason: lbm::Divergence,
    },
    /// The robot came too close to the side of a fixed fluid domain.
    LeftDomain {
        /// The robot's world position `[x, y]`, m.
        position: [f64; 2],
        /// Plant time, s.
        time: f64,
    },
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Robot(e) => write!(f, "{e}"),
            Self::Fluid(e) => write!(f, "IB-LBM plant: {e}"),
            Self::Diverged {
                position: [x, y, z],
                time,
                reason,
            } => write!(
                f,
                "IB-LBM plant: the fluid diverged at t = {time:.3} s at world position \
                 ({x:.3}, {y:.3}, {z:.3}) m: {reason}"
            ),
            Self::LeftDomain {
                position: [x, y],
                time,
            } => write!(
                f,
                "IB-LBM plant: at t = {time:.3} s the robot, at ({x:.3}, {y:.3}) m, reached the \
                 side of the fixed fluid domain (a pool or channel does not travel with it)"
            ),
        }
    }
}

impl std::error::Error for Error {}

impl From<RobotError> for Error {
    fn from(e: RobotError) -> Self {
        Self::Robot(e)
    }
}

impl From<lbm::LbmError> for Error {
    fn from(e: lbm::LbmError) -> Self {
        Self::Fluid(e)
    }
}
