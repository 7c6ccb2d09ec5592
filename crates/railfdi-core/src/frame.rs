//! One sample of a bogie's sensor box.

/// One sample of one bogie's sensor box, with the vehicle speed.
///
/// Four `f64` in this order (`repr(C)`), so a detector's input stage
/// loads a frame as one vector.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct Frame {
    /// Bounce acceleration, m/s².
    pub bounce_mps2: f64,
    /// Pitch acceleration, rad/s².
    pub pitch_radps2: f64,
    /// Roll acceleration, rad/s².
    pub roll_radps2: f64,
    /// Vehicle speed, m/s.
    pub speed_mps: f64,
}

impl Frame {
    /// `[bounce, pitch, roll]`.
    pub fn bpr(&self) -> [f64; 3] {
        [self.bounce_mps2, self.pitch_radps2, self.roll_radps2]
    }
}
