//! Bodies, degrees of freedom and the sign conventions used everywhere.
//!
//! The bogie, corner and damper identifiers and the bogie geometry are
//! `railfdi-core`'s, re-exported here; the conventions they follow:
//!
//! * Axes: `x` forward (direction of travel), `y` to the left, `z` up.
//! * The leading bogie's centre is at `x = +L_bdx`, the trailing bogie's at
//!   `x = -L_bdx` (`L_bdx` is the bogie semi-spacing).
//! * A body's vertical displacement at a point `(x, y)` relative to its centre
//!   is `z + x·φ + y·ψ`, with bounce `z` in metres and pitch `φ`, roll `ψ` in
//!   radians. So a positive pitch lifts the front, a positive roll lifts the
//!   left side.
//! * A bogie's four primary suspensions sit at `(±L_bx, ±L_by)`:
//!   front-left `(+,+)`, front-right `(+,-)`, rear-left `(-,+)`,
//!   rear-right `(-,-)`; corner FL is `z + L_bx φ + L_by ψ` (thesis eq 5.1,
//!   [`BogieGeometry::corner`]).
//! * Damper extension velocity is bogie corner velocity minus wheel (track)
//!   velocity: positive when the bogie rises relative to the wheel.

pub use railfdi_core::geometry::{Bogie, BogieGeometry, Contact, Corner, DamperId};

/// The 13 degrees of freedom, in state-vector order.
///
/// The state vector is `[q; q̇]` with `q` in this order, so displacement `i`
/// is state `i` and its velocity is state `13 + i`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dof {
    /// Carbody bounce `z_bd` (m).
    CarbodyBounce,
    /// Carbody pitch `φ_bd` (rad).
    CarbodyPitch,
    /// Carbody roll `ψ_bd` (rad).
    CarbodyRoll,
    /// Bogie bounce `z_bi` (m).
    BogieBounce(Bogie),
    /// Bogie pitch `φ_bi` (rad).
    BogiePitch(Bogie),
    /// Bogie roll `ψ_bi` (rad).
    BogieRoll(Bogie),
    /// Air-spring mid-point mass `z_d` (m) on the given side (`true` = left).
    AirSpringMass {
        /// The bogie the air spring stands on.
        bogie: Bogie,
        /// `true` for the left air spring.
        left: bool,
    },
}

/// Number of degrees of freedom.
pub const N_DOF: usize = 13;
/// Number of states (`2 * N_DOF`).
pub const N_STATE: usize = 26;
/// Number of track inputs: displacement then velocity at 8 contacts.
pub const N_INPUT: usize = 16;
/// Number of primary dampers.
pub const N_DAMPER: usize = 8;

impl Dof {
    /// Position in `q`.
    pub const fn index(self) -> usize {
        match self {
            Dof::CarbodyBounce => 0,
            Dof::CarbodyPitch => 1,
            Dof::CarbodyRoll => 2,
            Dof::BogieBounce(b) => 3 + 3 * b.index(),
            Dof::BogiePitch(b) => 4 + 3 * b.index(),
            Dof::BogieRoll(b) => 5 + 3 * b.index(),
            Dof::AirSpringMass { bogie, left } => 9 + 2 * bogie.index() + if left { 0 } else { 1 },
        }
    }
}
