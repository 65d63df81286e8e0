//! Experiments: single-particle impacts (vs analytic Hertz), the hollow-cylinder repose test,
//! and seeder mechanisms.

pub mod impact;
pub mod lab;
pub mod repose;
pub mod seeder;
