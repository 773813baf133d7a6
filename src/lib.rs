//! pulloff: equilibrium paths of adhering elastic spheres in humid air, traced by pseudo-arclength
//! continuation, and where they pull off.
//!
//! The layers, each knowing only those below it:
//! - [`continuation`]: a continuation engine that knows nothing about adhesion;
//! - [`models`]: the physical models as problems for it, each behind one façade,
//!   [`models::Model`];
//! - [`scene`]: JSON scenes turned into studies, run into domain results;
//! - [`report`]: those results as results.json, CSV and SVG.

// `!(x > 0.0)` is how this crate rejects NaN together with out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![deny(missing_docs)]

pub use nalgebra;

// `pulloff::` paths name this crate inside it too (src/cli/reference.rs is shared with the tests).
extern crate self as pulloff;

pub mod cli;
pub mod continuation;
pub mod models;
pub mod report;
pub mod scene;
