//! physics: the tensegrity plant on rapier3d (in progress). The only module importing rapier.
pub mod bench;
