//! The memory budget of hierarchical radiosity. What refinement holds grows with its nodes and
//! links, and a round may add as many links as it has pairs to decide; so before each round
//! allocates, the bytes the tree, the links, the round's pairs and the solve's arrays would
//! hold with every pair linked are estimated from their counts and element sizes, and a solve
//! that would pass the budget is refused with that figure and what to change, instead of
//! growing until the kernel ends the process.
//!
//! The budget is `solver.memory_budget_mib`, and never more than nine tenths of the machine's
//! physical memory where the system says how much that is ([`crate::budget`]).

use super::links::{Candidate, EndFactors};
use super::oracle::Decision;
use super::tree::Node;
use super::visibility::Few;
use crate::budget::{physical_memory_bytes, MACHINE_SHARE};
use crate::error::{Error, Result};
use std::mem::size_of;

/// The bytes budget of one solve, and where it comes from.
#[derive(Debug, Clone, Copy)]
pub(super) struct Budget {
    bytes: u64,
    /// The setting, in MiB.
    setting_mib: u64,
    /// The machine's physical memory, in MiB, where it is known and lower than the setting.
    machine_mib: Option<u64>,
    bands: usize,
    /// Whether the nodes hold the luminaires' first shot (first_shot.rs).
    lit: bool,
}

impl Budget {
    /// The budget of a solve of `bands` bands under the setting `setting_mib`.
    pub(super) fn new(setting_mib: u64, bands: usize) -> Budget {
        let setting = setting_mib.saturating_mul(1 << 20);
        let machine = physical_memory_bytes().map(|b| (b as f64 * MACHINE_SHARE) as u64);
        let (bytes, machine_mib) = match machine {
            Some(m) if m < setting => (m, Some(m >> 20)),
            _ => (setting, None),
        };
        Budget {
            bytes,
            setting_mib,
            machine_mib,
            bands,
            lit: false,
        }
    }

    /// The same budget for nodes that hold the luminaires' first shot when `lit`.
    pub(super) fn lit(mut self, lit: bool) -> Budget {
        self.lit = lit;
        self
    }

    /// Bytes per node: the node, its exposure (two), closure byte and radiosity, the first shot
    /// and its spread where the scene has luminaires, and the solve's arrays per node and band
    /// (current, gathered, source, pushed, slopes and order).
    pub(super) fn node_bytes(&self) -> u64 {
        let lit = if self.lit { 8 + 4 } else { 0 };
        (size_of::<Node>() + 2 * 8 + 1 + 8 + 4 + lit + self.bands * 8 * 8) as u64
    }

    /// Bytes per link: its ends and coupling, visibility, clear flag and oracle factors, and
    /// the solve's copy of it in receiver order.
    pub(super) fn link_bytes() -> u64 {
        (size_of::<(u32, u32, f32)>() + 4 + 1 + size_of::<EndFactors>() + 16) as u64
    }

    /// Bytes per pair to decide: the pair, the next round's pairs it may make (four), its
    /// decision and the occluders it hands down.
    pub(super) fn pair_bytes() -> u64 {
        (5 * size_of::<Candidate>() + size_of::<Decision>() + size_of::<Few>() + 4) as u64
    }

    /// The estimate for `nodes` nodes, `links` links and `pairs` pairs to decide, each of which
    /// may become a link.
    pub(super) fn estimate(&self, nodes: usize, links: usize, pairs: usize) -> u64 {
        nodes as u64 * self.node_bytes()
            + (links + pairs) as u64 * Self::link_bytes()
            + pairs as u64 * Self::pair_bytes()
    }

    /// Refuses a round that would pass the budget; `when` says which (e.g. "pass 1, round 3").
    pub(super) fn check(&self, nodes: usize, links: usize, pairs: usize, when: &str) -> Result<()> {
        let need = self.estimate(nodes, links, pairs);
        if need <= self.bytes {
            return Ok(());
        }
        let mib = |b: u64| b.div_ceil(1 << 20);
        let limit = match self.machine_mib {
            Some(m) => format!(
                "{m} MiB, nine tenths of this machine's memory (solver.memory_budget_mib = {})",
                self.setting_mib
            ),
            None => format!("solver.memory_budget_mib = {}", self.setting_mib),
        };
        Err(Error::Solver {
            message: format!(
                "hierarchical radiosity would need about {} MiB at {when} ({nodes} nodes, {links} links, \
                 {pairs} pairs to decide), over the budget of {limit}",
                mib(need)
            ),
            hint: if self.machine_mib.is_some() {
                "make the solve coarser: a larger hierarchical.tolerance (links fall about as its square), \
                 meshing.element_size or hierarchical.root_size; or run it on a machine with more memory"
                    .into()
            } else {
                "raise solver.memory_budget_mib if the machine has the memory, or make the solve coarser: a \
                 larger hierarchical.tolerance (links fall about as its square), meshing.element_size or \
                 hierarchical.root_size"
                    .into()
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The estimate grows with each count at its element size, and a round over the budget is
    /// refused with the figure it needs and the setting to change.
    #[test]
    fn a_round_over_the_budget_is_refused_with_its_figure() {
        let b = Budget::new(1, 3);
        assert!(b.estimate(10, 0, 0) == 10 * b.node_bytes());
        assert!(b.estimate(0, 10, 0) == 10 * Budget::link_bytes());
        assert!(b.check(100, 100, 100, "pass 1, round 1").is_ok());
        let e = b
            .check(1000, 100_000, 10_000, "pass 1, round 7")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("MiB at pass 1, round 7") && e.contains("memory_budget_mib = 1"),
            "{e}"
        );
    }
}
