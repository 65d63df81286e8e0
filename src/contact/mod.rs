//! Contacts: the force law (pure functions) and the neighbour lists that feed it.

pub mod law;
pub mod neighbours;
pub mod tree;
