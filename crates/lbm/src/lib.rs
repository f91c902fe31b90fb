//! Pure D3Q19 immersed-boundary lattice Boltzmann solver (see `README.md` for the equations,
//! the validation table and the optimisation notes).
//!
//! - [`lattice`]: the D3Q19 velocity set (paper Eq. 11, corrected).
//! - [`units`]: SI ↔ lattice units; ν, ρ, Δx and a Mach budget give Δt and τ (Eq. 14).
//! - [`collision`]: BGK (Eq. 10-13, Guo forcing in its correct form), TRT and Smagorinsky LES.
//! - [`fluid`]: the lattice, boundary conditions and the fused stream-collide step.
//! - [`ibm`]: the direct-forcing immersed boundary with Peskin's 4-point kernel (Eq. 18-22).
//! - [`point_force`]: regularised point forces for bodies too thin to resolve (line elements).
//! - [`cases`]: the validation cases (Poiseuille, cylinder, sphere) shared by CLI and tests.
//! - [`io`]: VTK writers (`.vti`, `.vtp`) working from read-only accessors.
//! - [`pages`]: zeroed arrays on 2 MiB transparent huge pages, for the lattice.
//!
//! SI units at every public interface; lattice units inside. No FFI, no printing.
#![forbid(unsafe_code)]

pub mod cases;
pub mod collision;
mod error;
pub mod fluid;
pub mod ibm;
pub mod io;
pub mod lattice;
pub mod pages;
pub mod point_force;
mod real;
pub mod units;

pub use collision::{Collision, Operator};
pub use error::{Divergence, LbmError};
pub use fluid::{Boundary, Faces, Fields, Fluid, FluidConfig, Moments, Sponge, BLOCK_DEPTH};
pub use ibm::{ImmersedBoundary, Load, Markers};
pub use pages::{huge_page_share, HugePageBuffer};
pub use point_force::PointForces;
pub use real::Real;
pub use units::{PhysicalParams, Units};
