//! Coarse-graining: kernel-weighted accumulation of particle data on a grid (box, Gaussian,
//! Lucy; `kernel`), and the continuum fields derived from the accumulated sums (with errors
//! from the spread between blocks).
//!
//! ```
//! use grains::cg::averaging::{Averaging, AveragingPlan};
//! use grains::cg::fields::{Fields, F};
//! use grains::SceneSpec;
//!
//! let mut spec = SceneSpec::builtin("box").unwrap();
//! spec.n = 100;
//! let mut world = spec.build().unwrap();
//! // Snapshots every 0.01 over an averaging window of 0.05 (in sqrt(d/g)), in two time blocks.
//! let plan = AveragingPlan {
//!     settle_time: 0.0,
//!     average_time: 0.05,
//!     sample_every: 0.01,
//!     cg_width: 1.0,
//!     kernel: grains::cg::kernel::KernelShape::Box,
//!     spacing: None,
//!     time_blocks: 2,
//!     steady: None,
//!     steady_reference: None,
//! };
//! let mut averaging = Averaging::new(&spec, &world, &plan).unwrap();
//! let steps = averaging.remaining_steps(&world);
//! averaging.run(&mut world, steps).unwrap();
//!
//! let fields = Fields::from_accumulator(&averaging.acc, world.material().density);
//! assert_eq!((fields.samples, fields.blocks), (4, 2));
//! let occupied: Vec<usize> = (0..fields.grid.cells())
//!     .filter(|&c| fields.get(c, F::Number) > 0.0)
//!     .collect();
//! assert!(!occupied.is_empty());
//! for c in occupied {
//!     // Where grains are, the mass density (m / d²) is finite and positive and the area
//!     // fraction lies in (0, 1].
//!     let (rho, phi) = (fields.get(c, F::Rho), fields.get(c, F::Phi));
//!     assert!(rho.is_finite() && rho > 0.0, "cell {c}: rho = {rho}");
//!     assert!(phi > 0.0 && phi <= 1.0, "cell {c}: phi = {phi}");
//! }
//! ```

pub mod accumulator;
pub mod averaging;
pub mod bracket;
pub mod coarsen;
pub mod fields;
pub mod filters;
pub mod geometry;
pub mod grid;
pub mod kernel;
mod legacy;
pub mod spread;
pub mod steady;
pub mod sums;

pub use accumulator::{Accumulator, Block, BlockKind, Header};
pub use averaging::Averaging;
pub use grid::CgGrid;
