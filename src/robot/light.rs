//! Light-source control (paper Section 2.2: the annular LED light is switched and dimmed from
//! the calibration and measurement modules), with a simulated implementation whose intensity
//! the simulated camera reads.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// What went wrong with the light source.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum LightError {
    /// The intensity asked for is not in 0..=1 (or NaN).
    #[error("invalid light intensity {0}: must be a fraction in 0..=1")]
    InvalidIntensity(f64),
    /// The light controller failed.
    #[error("light controller error: {0}")]
    Controller(String),
}

/// A dimmable light source.
pub trait LightSource {
    /// Sets the intensity as a fraction of full power (0 = off, 1 = full); returns the value applied.
    fn set_intensity(&mut self, fraction: f64) -> Result<f64, LightError>;
    /// The current intensity fraction.
    fn intensity(&self) -> f64;
}

/// A simulated light; clones share the same state (the simulated camera holds one), also
/// across threads.
#[derive(Clone, Debug)]
pub struct SimLight {
    /// The intensity fraction's bits (`f64::to_bits`).
    level: Arc<AtomicU64>,
}

impl Default for SimLight {
    fn default() -> Self {
        Self {
            level: Arc::new(AtomicU64::new(1.0f64.to_bits())),
        }
    }
}

impl LightSource for SimLight {
    fn set_intensity(&mut self, fraction: f64) -> Result<f64, LightError> {
        if !(0.0..=1.0).contains(&fraction) {
            return Err(LightError::InvalidIntensity(fraction));
        }
        self.level.store(fraction.to_bits(), Ordering::Relaxed);
        Ok(fraction)
    }

    fn intensity(&self) -> f64 {
        f64::from_bits(self.level.load(Ordering::Relaxed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clones_share_the_level_and_bad_values_are_refused() {
        let mut a = SimLight::default();
        let b = a.clone();
        a.set_intensity(0.25).unwrap();
        assert_eq!(b.intensity(), 0.25);
        assert!(a.set_intensity(f64::NAN).is_err());
        assert!(a.set_intensity(1.5).is_err());
        assert_eq!(b.intensity(), 0.25);
    }
}
