//! `aquafmu cfd characterize` and `aquafmu cfd thrust`: the paper's Sec. 3 hydrodynamic
//! identification and Sec. 4.1 thrust-velocity runs on the IB-LBM robot.
//!
//! `characterize` tows the robot (a [`robot_lbm::tunnel::Tunnel`] run per point) at the surge
//! speeds, deflection angles and sway disturbances asked for, appends every finished point to
//! `runs.csv` (a rerun skips the points already there, so an interrupted sweep resumes), fits
//! `F = a·u + b·u²` by least squares with R², writes the damping table (schema of
//! `robot::damping`) from the mean of the 0° and 45° forces as the paper does, a resolution
//! study of `b`, and the PNG plots of Fig. 5-8.
//!
//! `thrust --force F` releases the robot from rest under a constant surge thrust in a channel
//! and reports the steady speed next to the surrogate's (from a damping table).

mod plots;
mod sweep;
mod thrust;

use robot::damping::DampingTable;

/// The IB-LBM characterisation's damping table (`results/characterize/damping_table.json`),
/// built in so that the commands run from any directory: the table both FMUs carry in their
/// resources (their tests check that the copies are this file). Rebuild after
/// `aquafmu cfd characterize` rewrites it.
const CHARACTERISED_TABLE: &str = include_str!("../../../results/characterize/damping_table.json");

/// [`CHARACTERISED_TABLE`], parsed.
pub fn characterised_table() -> DampingTable {
    DampingTable::from_json(CHARACTERISED_TABLE).expect("the committed table is valid (tested)")
}

pub use sweep::{characterize, CharacterizeArgs};
pub use thrust::{thrust, ThrustArgs};

#[cfg(test)]
mod tests {
    #[test]
    fn the_built_in_table_parses_and_has_its_grid_study() {
        let table = super::characterised_table();
        assert!(
            table.source.contains("IB-LBM characterisation"),
            "{}",
            table.source
        );
        assert!(table.grid_study.len() >= 3);
    }
}
