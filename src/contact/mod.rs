//! Contacts: the force law (pure functions) and the fine search that feeds it: the sphere pairs
//! of two clumps within a skin (`fine_search`), over their bounding-sphere trees (`tree`), and
//! the blocks of listed pairs with their incidence on the bodies (`block_set`). The
//! broad search (body pairs) and the contact lists' upkeep are the world's
//! (`world/contact_lists.rs`).

pub mod block_set;
pub mod fine_search;
pub mod law;
pub mod tree;
