//! Rheology from coarse-grained fields: the paper's model fits with uncertainties.

pub mod fit;
pub mod linear;

pub use fit::{fit_mu_of_i, fit_phi_of_i, FitResult, Point};
