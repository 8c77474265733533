//! [`SimdData`]: the recursions' workspace for a block of configurations, one per lane.

use crate::algorithm::workspace::Workspace;
pub(crate) use crate::algorithm::workspace::{CosSin, SYM3_INDEX};

/// The per-worker workspace of the lane kernels.
pub type SimdData = Workspace<super::Lanes>;
