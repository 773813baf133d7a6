//! The command line's own tools, outside the library: the bench and the independent references
//! it (and the tests) measure against.

pub mod bench;
pub mod fit_bench;
pub mod reference;
pub mod synth;
