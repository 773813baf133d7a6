//! pulloff: equilibrium paths of adhering elastic spheres in humid air, traced by pseudo-arclength
//! continuation, and where they pull off.

pub mod continuation;
pub mod demo;
