//! Measurement of reference holes (paper Section 2.2, Fig. 7): non-iterative and iterative
//! measurement, feature search, the XML records and the compensation of nominal drilling
//! positions.

pub mod compensate;
pub mod records;
