//! A model of its own, as a crate that depends on pulloff defines it: the file is the
//! repository's example examples/own_model.rs, built here outside the pulloff package.

// Its `main` is the example's, run by tests/examples.rs.
#[allow(dead_code)]
#[path = "../../../examples/own_model.rs"]
mod own_model;

pub use own_model::{Morse, MorseModel};
