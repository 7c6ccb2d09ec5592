//! Bodies, corners, contacts and the sign conventions used everywhere.
//!
//! # Conventions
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
//!   rear-right `(-,-)`; corner FL is `z + L_bx φ + L_by ψ` (thesis eq 5.1).
//! * Damper extension velocity is bogie corner velocity minus wheel (track)
//!   velocity: positive when the bogie rises relative to the wheel.

use std::fmt;
use std::str::FromStr;

use crate::error::VehicleError;

/// One of the two bogies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Bogie {
    /// The front bogie in the direction of travel (bogie 1, at `x = +L_bdx`).
    Leading,
    /// The rear bogie (bogie 2, at `x = -L_bdx`).
    Trailing,
}

impl Bogie {
    /// Both bogies, leading first.
    pub const ALL: [Bogie; 2] = [Bogie::Leading, Bogie::Trailing];

    /// 0 for the leading bogie, 1 for the trailing one.
    pub const fn index(self) -> usize {
        match self {
            Bogie::Leading => 0,
            Bogie::Trailing => 1,
        }
    }

    /// The sensor box's number: 1 for the leading bogie, 2 for the
    /// trailing one (as recordings and fleet tables name them).
    pub const fn number(self) -> u8 {
        self.index() as u8 + 1
    }

    /// The bogie numbered `n` (1 or 2).
    pub const fn from_number(n: i64) -> Option<Bogie> {
        match n {
            1 => Some(Bogie::Leading),
            2 => Some(Bogie::Trailing),
            _ => None,
        }
    }

    /// `+1` for the leading bogie (at `+L_bdx`), `-1` for the trailing one.
    pub const fn x_sign(self) -> f64 {
        match self {
            Bogie::Leading => 1.0,
            Bogie::Trailing => -1.0,
        }
    }

    /// Short name: `leading` or `trailing`.
    pub const fn name(self) -> &'static str {
        match self {
            Bogie::Leading => "leading",
            Bogie::Trailing => "trailing",
        }
    }
}

impl fmt::Display for Bogie {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Bogie {
    type Err = VehicleError;

    /// `leading` or `trailing` (also `1` and `2`, as the sensor boxes are
    /// numbered), case-insensitive.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "leading" | "1" => Ok(Bogie::Leading),
            "trailing" | "2" => Ok(Bogie::Trailing),
            _ => Err(VehicleError::UnknownName {
                what: "bogie",
                value: s.to_string(),
                expected: "leading (1) or trailing (2)",
            }),
        }
    }
}

/// One corner of a bogie, where a primary spring and damper sit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Corner {
    /// Front left, at `(+L_bx, +L_by)`.
    FrontLeft,
    /// Front right, at `(+L_bx, -L_by)`.
    FrontRight,
    /// Rear left, at `(-L_bx, +L_by)`.
    RearLeft,
    /// Rear right, at `(-L_bx, -L_by)`.
    RearRight,
}

impl Corner {
    /// The four corners in the order FL, FR, RL, RR used by every array.
    pub const ALL: [Corner; 4] = [
        Corner::FrontLeft,
        Corner::FrontRight,
        Corner::RearLeft,
        Corner::RearRight,
    ];

    /// Position in [`Corner::ALL`].
    pub const fn index(self) -> usize {
        match self {
            Corner::FrontLeft => 0,
            Corner::FrontRight => 1,
            Corner::RearLeft => 2,
            Corner::RearRight => 3,
        }
    }

    /// `+1` for front corners, `-1` for rear ones.
    pub const fn x_sign(self) -> f64 {
        match self {
            Corner::FrontLeft | Corner::FrontRight => 1.0,
            Corner::RearLeft | Corner::RearRight => -1.0,
        }
    }

    /// `+1` for left corners, `-1` for right ones.
    pub const fn y_sign(self) -> f64 {
        match self {
            Corner::FrontLeft | Corner::RearLeft => 1.0,
            Corner::FrontRight | Corner::RearRight => -1.0,
        }
    }

    /// Two-letter code: `FL`, `FR`, `RL`, `RR`.
    pub const fn code(self) -> &'static str {
        match self {
            Corner::FrontLeft => "FL",
            Corner::FrontRight => "FR",
            Corner::RearLeft => "RL",
            Corner::RearRight => "RR",
        }
    }

    /// Vertical displacement (or velocity, or acceleration) of this corner
    /// from a body's bounce, pitch and roll (thesis eq 5.1-5.4).
    pub fn from_body(
        self,
        bounce: f64,
        pitch: f64,
        roll: f64,
        semi_wheelbase_m: f64,
        semi_gauge_m: f64,
    ) -> f64 {
        bounce + self.x_sign() * semi_wheelbase_m * pitch + self.y_sign() * semi_gauge_m * roll
    }
}

impl fmt::Display for Corner {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.code())
    }
}

impl FromStr for Corner {
    type Err = VehicleError;

    /// The two-letter code (`FL`, `FR`, `RL`, `RR`), case-insensitive.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Corner::ALL
            .into_iter()
            .find(|c| c.code().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| VehicleError::UnknownName {
                what: "corner",
                value: s.to_string(),
                expected: "FL, FR, RL or RR",
            })
    }
}

/// One of the eight primary dampers (or wheel-rail contacts) of the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct DamperId {
    /// Which bogie.
    pub bogie: Bogie,
    /// Which corner of that bogie.
    pub corner: Corner,
}

impl DamperId {
    /// All eight, leading bogie first, corners in FL, FR, RL, RR order.
    pub const ALL: [DamperId; 8] = {
        let mut all = [DamperId::new(Bogie::Leading, Corner::FrontLeft); 8];
        let mut b = 0;
        while b < 2 {
            let mut c = 0;
            while c < 4 {
                all[b * 4 + c] = DamperId::new(Bogie::ALL[b], Corner::ALL[c]);
                c += 1;
            }
            b += 1;
        }
        all
    };

    /// The damper at `corner` of `bogie`.
    pub const fn new(bogie: Bogie, corner: Corner) -> Self {
        Self { bogie, corner }
    }

    /// Position `bogie * 4 + corner` in every 8-element array of this crate.
    pub const fn index(self) -> usize {
        self.bogie.index() * 4 + self.corner.index()
    }

    /// The wheelset the damper sits over, counted from the front of the
    /// vehicle: leading front 0, leading rear 1, trailing front 2,
    /// trailing rear 3.
    pub const fn wheelset(self) -> usize {
        let rear = match self.corner {
            Corner::FrontLeft | Corner::FrontRight => 0,
            Corner::RearLeft | Corner::RearRight => 1,
        };
        self.bogie.index() * 2 + rear
    }
}

impl fmt::Display for DamperId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} bogie {}", self.bogie, self.corner)
    }
}

/// A wheel-rail contact: same indexing as [`DamperId`], since each primary
/// suspension corner sits above one wheel.
pub type Contact = DamperId;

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bogies_and_corners_print_and_parse_themselves() {
        for b in Bogie::ALL {
            assert_eq!(b.to_string().parse::<Bogie>(), Ok(b));
        }
        assert_eq!("2".parse::<Bogie>(), Ok(Bogie::Trailing));
        for c in Corner::ALL {
            assert_eq!(c.to_string().parse::<Corner>(), Ok(c));
            assert_eq!(c.code().to_lowercase().parse::<Corner>(), Ok(c));
        }
        assert!(matches!(
            "XL".parse::<Corner>(),
            Err(VehicleError::UnknownName { what: "corner", .. })
        ));
        assert!(matches!(
            "middle".parse::<Bogie>(),
            Err(VehicleError::UnknownName { what: "bogie", .. })
        ));
    }
}
