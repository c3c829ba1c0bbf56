//! The paper's study end to end: the case plan per profile, the analysis of each case's fields
//! (filtered points, bulk values, discharge, profiles) and the verdict on each claim.

pub mod analysis;
pub mod calibrate;
pub mod claims;
pub mod claims_collapse;
pub mod claims_flow;
pub mod claims_streamlines;
pub mod collapse;
pub mod ensemble_verdicts;
pub mod findings;
pub mod gamma_t;
pub mod numerics_check;
pub mod placement;
pub mod plan;
pub mod stagnant;
pub mod streamlines;
pub mod verdict;

pub use plan::{cases, Case, Profile, Start};
