//! The types every railfdi layer shares, with no numerics behind them: the
//! vehicle model, the signal kernels, the detectors and the recordings all
//! speak of these, and none of them needs another's dependencies to do so.
//!
//! * [`Bogie`], [`Corner`], [`DamperId`]: which bogie, which corner, which
//!   of the eight primary dampers, with their names and indices.
//! * [`BogieGeometry`]: where a bogie's corners are, and the corner
//!   projection (thesis eq 5.1-5.7), written once.
//! * [`Frame`]: one sample of a bogie's sensor box with the speed.
//! * [`timeline`]: a recording's timestamps placed on the frame grid,
//!   jitter accepted within a tolerance, dropouts as gaps.
//!
//! Sign conventions are in [`geometry`].
//!
//! ```
//! use railfdi_core::{Bogie, BogieGeometry, Corner, DamperId, Frame};
//! let damper: DamperId = DamperId::new(Bogie::Trailing, Corner::RearLeft);
//! assert_eq!((damper.index(), damper.to_string().as_str()), (6, "trailing bogie RL"));
//! let frame = Frame { bounce_mps2: 0.2, pitch_radps2: 0.1, roll_radps2: 0.0, speed_mps: 50.0 };
//! let rear_left = BogieGeometry::THESIS.corner(Corner::RearLeft, frame.bpr());
//! assert!((rear_left - (0.2 - 1.25 * 0.1)).abs() < 1e-15);
//! ```

mod error;
mod frame;
pub mod geometry;
pub mod timeline;

pub use error::CoreError;
pub use frame::Frame;
pub use geometry::{Bogie, BogieGeometry, Contact, Corner, DamperId};
