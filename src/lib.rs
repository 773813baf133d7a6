//! pulloff: equilibrium paths of adhering elastic spheres in humid air, traced by pseudo-arclength
//! continuation, and where they pull off.

// `!(x > 0.0)` is how this crate rejects NaN together with out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod bench;
pub mod continuation;
pub mod demo;
pub mod models;
pub mod report;
pub mod scene;
