//! Ids: the indices every phase after model uses instead of names.
//!
//! Owns [`VarId`] and [`NodeId`], plain indices into the network's tables
//! (`model::network::Network::variables` and `nodes`); the compiled program addresses the
//! same variables by `VarId` too.

/// Index of a variable in the network's variable table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct VarId(pub u32);

/// Index of a node in the network's node table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub u32);
