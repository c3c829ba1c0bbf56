//! Coarse-graining: box-kernel accumulation of particle data on a grid, and the continuum
//! fields derived from the accumulated sums (with errors from the spread between blocks).

pub mod accumulator;
pub mod averaging;
pub mod bracket;
pub mod coarsen;
pub mod fields;
pub mod filters;
pub mod geometry;
pub mod grid;
mod legacy;
pub mod steady;

pub use accumulator::{Accumulator, Block, BlockKind, Header};
pub use averaging::Averaging;
pub use grid::CgGrid;
