//! Swappable stage variants, one folder per stage, one file per variant. Built on
//! `src/`; `src/` never imports from here.
pub mod gather;
pub mod photon_tree;
