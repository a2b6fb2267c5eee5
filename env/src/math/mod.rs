//! Small numerical kernels the model is built on: polynomials on an element and a banded
//! symmetric solver. Nothing here knows about beams.

pub(crate) mod banded;
pub(crate) mod dense;
pub(crate) mod poly;
pub(crate) mod rng;

pub use banded::BandedMatrix;
pub use rng::Rng;
