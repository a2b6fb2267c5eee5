//! A contact structure placed on its mesh and solved: the state that Newton's residuals
//! ([`super::newton`]) and the optimality check ([`super::events`]) both read.

use super::features::{FeatureNodes, Structure};
use super::mesh::Node;
use super::peel::Peel;
use super::system::System;
use super::tolerances::Tolerances;

/// A placed and solved structure, with what judging it needs.
#[derive(Clone, Copy, Debug)]
pub struct Placed<'a> {
    /// The contact features.
    pub structure: &'a Structure,
    /// The first and last node of each feature in `nodes`.
    pub map: &'a [FeatureNodes],
    /// The mesh the structure is placed on.
    pub nodes: &'a [Node],
    /// The solved linear system of that mesh.
    pub system: &'a System,
    /// The problem's tolerances.
    pub tol: &'a Tolerances,
    /// Arc lengths where `EI κ` jumps (m).
    pub jumps: &'a [f64],
    /// The ground's lift-off condition.
    pub peel: Peel,
}

impl Placed<'_> {
    /// Index of the last node.
    #[inline]
    pub fn last(&self) -> usize {
        self.nodes.len() - 1
    }

    /// True when a jump in `EI κ` lies at `s` (within the node-merge gap).
    #[inline]
    pub fn jump_at(&self, s: f64) -> bool {
        self.jumps.iter().any(|&j| (j - s).abs() <= self.tol.min_gap)
    }
}
