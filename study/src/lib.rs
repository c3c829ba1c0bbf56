//! grains-study: the paper's study (Bhateja & Khakhar) built on the `grains` engine, and the
//! statistics of replica ensembles.
//!
//! - `reproduce`: the case plan per profile, the analysis of each case's fields, the claims
//!   and their verdicts, the friction calibration and the intruder placement.
//! - `rheology`: the paper's model fits (μ(I), φ(I), Beverloo) with uncertainties.
//! - `ensemble_stats`: whether two ensembles agree (cell by cell, by region means, by random
//!   splits), time-block trends, decorrelation times, multiple-test corrections.
//!
//! The engine (`grains`) knows nothing of this crate; everything here is a pure function of
//! accumulators, fields and scene specs.

pub mod ensemble_stats;
pub mod plane_shear;
pub mod reproduce;
pub mod rheology;
