//! Tested draft-gear loops, in SI: what a curve file holds once read (`study::curves` reads it),
//! and what [`super::GearFit`] is fitted to.

/// One tabulated branch: `(travel_m, force_n)` sorted by travel.
pub type Branch = Vec<(f64, f64)>;

/// The loop measured at one impact speed.
#[derive(Debug, Clone, PartialEq)]
pub struct GearLoop {
    pub impact_speed_m_s: f64,
    pub load: Branch,
    pub unload: Branch,
    /// The curve file's line of each point of `load` and of `unload`, in the same order (for
    /// errors that name rows; empty for loops not read from a file).
    pub lines: [Vec<usize>; 2],
}

impl GearLoop {
    /// Largest tabulated travel of this loop, either branch (m).
    pub fn peak_travel_m(&self) -> f64 {
        self.load.iter().chain(&self.unload).map(|p| p.0).fold(0.0, f64::max)
    }
    /// Largest tabulated force of this loop, either branch (N).
    pub fn peak_force_n(&self) -> f64 {
        self.load.iter().chain(&self.unload).map(|p| p.1).fold(0.0, f64::max)
    }
}

/// All loops of a curve file, sorted by impact speed.
#[derive(Debug, Clone, PartialEq)]
pub struct GearLoops {
    pub loops: Vec<GearLoop>,
}
