//! Statistics of replica ensembles and time blocks: equivalence of two ensembles (cell by
//! cell, region means, random splits), trends of a run's time blocks, decorrelation times,
//! settle times, and the distributions and multiple-test corrections they use.

pub mod decorrelation;
pub mod distributions;
pub mod drift;
pub mod equivalence;
pub mod fluctuation_split;
pub mod joint;
pub mod margins;
pub mod multiple_tests;
pub mod region_means;
pub mod settle_times;
pub mod splits;
