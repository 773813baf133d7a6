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

// `pulloff::` paths name this crate inside it too (src/cli/reference.rs is shared with the tests).
extern crate self as pulloff;

pub mod cli;
pub mod continuation;
pub mod models;
pub mod report;
pub mod scene;

/// nalgebra, as this crate uses it, with [`vector!`](crate::vector) and [`matrix!`](crate::matrix)
/// that work in a crate that does not itself depend on nalgebra (nalgebra's own macros expand to
/// paths starting `nalgebra::`, which only resolve where nalgebra is a direct dependency).
pub mod nalgebra {
    pub use crate::{matrix, vector};
    pub use ::nalgebra::*;

    /// The matrix with these rows (what [`matrix!`](crate::matrix) expands to).
    #[doc(hidden)]
    pub fn from_rows<T: Scalar, const R: usize, const C: usize>(
        rows: [[T; C]; R],
    ) -> SMatrix<T, R, C> {
        SMatrix::from_fn(|i, j| rows[i][j].clone())
    }
}

/// A column vector of statically known size, `vector![1.0, 2.0, 3.0]`: an
/// [`SVector`](crate::nalgebra::SVector), as nalgebra's `vector!` gives it.
#[macro_export]
macro_rules! vector {
    ($($x:expr),* $(,)?) => {
        $crate::nalgebra::SVector::from([$($x),*])
    };
}

/// A matrix of statically known size, rows separated by `;`: `matrix![1.0, 2.0; 3.0, 4.0]`, an
/// [`SMatrix`](crate::nalgebra::SMatrix), as nalgebra's `matrix!` gives it.
#[macro_export]
macro_rules! matrix {
    ($($($x:expr),+ $(,)?);+ $(;)?) => {
        $crate::nalgebra::from_rows([$([$($x),+]),+])
    };
}
