//! Experiments: single-particle impacts (vs analytic Hertz), the hollow-cylinder repose test,
//! seeder mechanisms, and hopper discharge against Beverloo.

pub mod hopper;
pub mod impact;
pub mod lab;
pub mod repose;
pub mod seeder;
