//! The memory budget of one run, and the checks that refuse work that cannot fit before it
//! allocates: the tessellation of a surface, the elements of a mesh, the dense form-factor
//! matrix, a fit's least-squares system and hierarchical radiosity's nodes and links each
//! estimate what they would hold (in f64, so that no estimate can overflow) and ask
//! [`Budget::check`], which refuses with the figure needed and what to change.
//!
//! The budget is `solver.memory_budget_mib`, and never more than nine tenths of the machine's
//! physical memory where the system says how much that is (Linux: /proc/meminfo); with no
//! setting (the tessellation of an object, a fit) it is the machine's share alone.

use crate::error::{Error, Result};

/// The share of the machine's physical memory one run may take at most.
pub const MACHINE_SHARE: f64 = 0.9;

/// The bytes one run may allocate, and where the figure comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    bytes: f64,
    /// The setting, in MiB, where there is one.
    setting_mib: Option<u64>,
    /// The machine's share, in MiB, where it is known and lower than the setting.
    machine_mib: Option<u64>,
}

/// What an over-budget piece of work needs: the figure and the change that would make it fit.
#[derive(Debug, Clone, PartialEq)]
pub struct OverBudget {
    /// What would need the memory, e.g. "1.2e10 elements at the element size".
    pub what: String,
    /// Bytes needed.
    pub bytes: f64,
    /// What the budget is, e.g. "solver.memory_budget_mib = 8192".
    pub limit: String,
}

impl Budget {
    /// The budget under `solver.memory_budget_mib` = `setting_mib`.
    pub fn new(setting_mib: u64) -> Budget {
        Self::with_machine(Some(setting_mib), physical_memory_bytes())
    }

    /// The machine's share alone (where the machine does not say: unlimited).
    pub fn machine() -> Budget {
        Self::with_machine(None, physical_memory_bytes())
    }

    /// No budget at all (for checks of counts alone).
    pub fn unlimited() -> Budget {
        Self::with_machine(None, None)
    }

    /// The budget of a setting on a machine of `machine_bytes` physical memory.
    pub fn with_machine(setting_mib: Option<u64>, machine_bytes: Option<u64>) -> Budget {
        let setting = setting_mib.map_or(f64::INFINITY, |m| m as f64 * 1048576.0);
        let machine = machine_bytes.map(|b| b as f64 * MACHINE_SHARE);
        match machine {
            Some(m) if m < setting => Budget {
                bytes: m,
                setting_mib,
                machine_mib: Some((m / 1048576.0) as u64),
            },
            _ => Budget {
                bytes: setting,
                setting_mib,
                machine_mib: None,
            },
        }
    }

    /// The budget in bytes (infinite where nothing bounds it).
    pub fn bytes(&self) -> f64 {
        self.bytes
    }

    /// Whether the machine's share, rather than the setting, bounds the budget.
    pub fn machine_bound(&self) -> bool {
        self.machine_mib.is_some()
    }

    /// The budget in words: the setting, or the machine's share and the setting.
    pub fn limit(&self) -> String {
        match (self.machine_mib, self.setting_mib) {
            (Some(m), Some(s)) => {
                format!("{m} MiB, nine tenths of this machine's memory (solver.memory_budget_mib = {s})")
            }
            (Some(m), None) => format!("{m} MiB, nine tenths of this machine's memory"),
            (None, Some(s)) => format!("solver.memory_budget_mib = {s}"),
            (None, None) => "no limit".into(),
        }
    }

    /// `Err` with the figure when `bytes` (an estimate, possibly infinite or NaN from an
    /// overflowing count) passes the budget; `what` names the work.
    pub fn fits(&self, bytes: f64, what: impl FnOnce() -> String) -> std::result::Result<(), OverBudget> {
        if bytes <= self.bytes {
            return Ok(());
        }
        Err(OverBudget {
            what: what(),
            bytes,
            limit: self.limit(),
        })
    }

    /// [`Budget::fits`] as the crate's error: an object's (`object`: its name) or the
    /// solver's, with `hint` (what to change) and, where the setting bounds the budget, the
    /// advice to raise it.
    pub fn check(&self, bytes: f64, object: Option<&str>, what: impl FnOnce() -> String, hint: &str) -> Result<()> {
        self.fits(bytes, what).map_err(|o| o.error(object, hint, self))
    }
}

impl OverBudget {
    /// The error: `object`'s, or the solver's when `None`.
    pub fn error(self, object: Option<&str>, hint: &str, budget: &Budget) -> Error {
        let message = format!(
            "{} would need about {}, over the memory budget of {}",
            self.what,
            show_bytes(self.bytes),
            self.limit
        );
        let hint = if budget.setting_mib.is_some() && !budget.machine_bound() {
            format!("{hint}; or raise solver.memory_budget_mib if the machine has the memory")
        } else {
            format!("{hint}; or run it on a machine with more memory")
        };
        match object {
            Some(o) => Error::Object {
                object: o.to_string(),
                message,
                hint,
            },
            None => Error::Solver { message, hint },
        }
    }
}

/// Bytes in words: "512 MiB", "29.7 GiB", "8.0e10 GiB" (an overflowing count: "more than can
/// be counted").
pub fn show_bytes(bytes: f64) -> String {
    let gib = bytes / (1u64 << 30) as f64;
    if !bytes.is_finite() {
        "more memory than can be counted".into()
    } else if gib >= 1e6 {
        format!("{gib:.1e} GiB")
    } else if gib >= 1.0 {
        format!("{gib:.1} GiB")
    } else {
        format!("{:.0} MiB", (bytes / 1048576.0).ceil())
    }
}

/// A count in words: "359,994" up to a billion, "6.0e10" beyond.
pub fn show_count(n: f64) -> String {
    if n < 1e9 {
        let s = format!("{:.0}", n.max(0.0));
        let mut out = String::new();
        for (i, c) in s.chars().enumerate() {
            if i > 0 && (s.len() - i) % 3 == 0 {
                out.push(',');
            }
            out.push(c);
        }
        out
    } else {
        format!("{n:.1e}")
    }
}

/// The machine's physical memory, where the system says (Linux's /proc/meminfo `MemTotal`).
pub fn physical_memory_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib.saturating_mul(1024))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lower of the setting and the machine's share bounds the budget, and the error names
    /// the figure needed and which of the two bounds it.
    #[test]
    fn the_lower_bound_wins_and_is_named() {
        let b = Budget::with_machine(Some(1), Some(1 << 40));
        assert_eq!(b.bytes(), 1048576.0);
        assert!(b.check(1000.0, None, || "x".into(), "h").is_ok());
        let e = b
            .check(
                f64::INFINITY,
                Some("ball"),
                || "a sphere".into(),
                "use a larger tolerance",
            )
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("ball") && e.contains("memory_budget_mib = 1") && e.contains("raise"),
            "{e}"
        );
        let m = Budget::with_machine(Some(8192), Some(1 << 30));
        assert!(m.machine_bound() && m.limit().contains("921 MiB"), "{}", m.limit());
        assert_eq!(show_bytes(29.7 * (1u64 << 30) as f64), "29.7 GiB");
    }
}
