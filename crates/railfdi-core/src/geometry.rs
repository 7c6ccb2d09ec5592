//! Bogies, corners, dampers, the bogie geometry and the sign conventions
//! used everywhere.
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

use crate::error::{positive, CoreError};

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
    type Err = CoreError;

    /// `leading` or `trailing` (also `1` and `2`, as the sensor boxes are
    /// numbered), case-insensitive.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "leading" | "1" => Ok(Bogie::Leading),
            "trailing" | "2" => Ok(Bogie::Trailing),
            _ => Err(CoreError::UnknownName {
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
}

impl fmt::Display for Corner {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.code())
    }
}

impl FromStr for Corner {
    type Err = CoreError;

    /// The two-letter code (`FL`, `FR`, `RL`, `RR`), case-insensitive.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Corner::ALL
            .into_iter()
            .find(|c| c.code().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| CoreError::UnknownName {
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

/// Where a bogie's corners are: `L_bx` (half the wheelbase, m) and `L_by`
/// (half the lateral spacing of the primary suspensions, m). The one place
/// the corner projection (thesis eq 5.1-5.4) and its inverse (eq 5.5-5.7)
/// are written.
///
/// ```
/// use railfdi_core::{BogieGeometry, Corner};
/// let g = BogieGeometry::new(1.25, 1.0)?;
/// let c = g.to_corners([0.1, 0.02, -0.03]);
/// assert!((c[0] - (0.1 + 1.25 * 0.02 - 1.0 * 0.03)).abs() < 1e-15);
/// assert_eq!(g.corner(Corner::RearRight, [0.1, 0.02, -0.03]), c[3]);
/// let back = g.from_corners(c);
/// assert!((back[1] - 0.02).abs() < 1e-15);
/// # Ok::<(), railfdi_core::CoreError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BogieGeometry {
    semi_wheelbase_m: f64,
    semi_gauge_m: f64,
}

impl BogieGeometry {
    /// Both lengths finite and positive.
    pub fn new(semi_wheelbase_m: f64, semi_gauge_m: f64) -> Result<Self, CoreError> {
        Ok(Self {
            semi_wheelbase_m: positive("semi_wheelbase_m", semi_wheelbase_m)?,
            semi_gauge_m: positive("semi_gauge_m", semi_gauge_m)?,
        })
    }

    /// The thesis bogie (Table 2.1): `L_bx` = 1.25 m, `L_by` = 0.75 m.
    pub const THESIS: BogieGeometry = BogieGeometry {
        semi_wheelbase_m: 1.25,
        semi_gauge_m: 0.75,
    };

    /// `L_bx`, m.
    pub fn semi_wheelbase_m(&self) -> f64 {
        self.semi_wheelbase_m
    }

    /// `L_by`, m.
    pub fn semi_gauge_m(&self) -> f64 {
        self.semi_gauge_m
    }

    /// Eq 5.1-5.4 for one corner: its vertical displacement (or velocity,
    /// or acceleration) from the body's `[bounce, pitch, roll]`, `z + x φ +
    /// y ψ` at the corner's `(±L_bx, ±L_by)`.
    #[inline]
    pub fn corner(&self, corner: Corner, bpr: [f64; 3]) -> f64 {
        let [z, p, r] = bpr;
        z + corner.x_sign() * self.semi_wheelbase_m * p + corner.y_sign() * self.semi_gauge_m * r
    }

    /// Eq 5.1-5.4: `[FL, FR, RL, RR]` from `[bounce, pitch, roll]`
    /// (m/s², rad/s², rad/s²).
    #[inline]
    pub fn to_corners(&self, bpr: [f64; 3]) -> [f64; 4] {
        Corner::ALL.map(|c| self.corner(c, bpr))
    }

    /// Eq 5.5-5.7: `[bounce, pitch, roll]` from `[FL, FR, RL, RR]`. The
    /// four corners over-determine three motions; this is the least-squares
    /// inverse (exact for corners made by [`Self::to_corners`]).
    #[inline]
    pub fn from_corners(&self, c: [f64; 4]) -> [f64; 3] {
        let [fl, fr, rl, rr] = c;
        [
            (fl + fr + rl + rr) / 4.0,
            (fl + fr - rl - rr) / (4.0 * self.semi_wheelbase_m),
            (fl - fr + rl - rr) / (4.0 * self.semi_gauge_m),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bogies_and_corners_print_and_parse_themselves() {
        for b in Bogie::ALL {
            assert_eq!(b.to_string().parse::<Bogie>(), Ok(b));
            assert_eq!(Bogie::from_number(i64::from(b.number())), Some(b));
        }
        assert_eq!("2".parse::<Bogie>(), Ok(Bogie::Trailing));
        for c in Corner::ALL {
            assert_eq!(c.to_string().parse::<Corner>(), Ok(c));
            assert_eq!(c.code().to_lowercase().parse::<Corner>(), Ok(c));
        }
        assert!(matches!(
            "XL".parse::<Corner>(),
            Err(CoreError::UnknownName { what: "corner", .. })
        ));
        assert!(matches!(
            "middle".parse::<Bogie>(),
            Err(CoreError::UnknownName { what: "bogie", .. })
        ));
        for (i, d) in DamperId::ALL.iter().enumerate() {
            assert_eq!(d.index(), i);
        }
    }

    #[test]
    fn the_corners_follow_the_sign_conventions() {
        let g = BogieGeometry::new(1.25, 0.75).expect("positive");
        assert_eq!(g, BogieGeometry::THESIS);
        // a positive pitch lifts the front, a positive roll the left side
        let pitch = g.to_corners([0.0, 1.0, 0.0]);
        assert_eq!(pitch, [1.25, 1.25, -1.25, -1.25]);
        let roll = g.to_corners([0.0, 0.0, 1.0]);
        assert_eq!(roll, [0.75, -0.75, 0.75, -0.75]);
        assert_eq!(g.to_corners([2.0, 0.0, 0.0]), [2.0; 4]);
        let bpr = [0.3, -0.7, 1.9];
        let back = g.from_corners(g.to_corners(bpr));
        for (a, b) in back.iter().zip(bpr) {
            assert!((a - b).abs() < 1e-15, "{back:?}");
        }
        assert!(matches!(
            BogieGeometry::new(0.0, 0.75),
            Err(CoreError::NotPositive {
                field: "semi_wheelbase_m",
                ..
            })
        ));
        assert!(BogieGeometry::new(1.0, f64::NAN).is_err());
    }
}
