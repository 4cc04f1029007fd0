//! The worst relative error of every check of the partitioned room over seeds 0–7, per method:
//! what the tolerances of tests/integration/obstructed.rs (`radiosity::testing::room::method_cases`) are set
//! from. Prints one line per method.
//! Usage: cargo run --release -p radiosity --example obstructed_tolerances
use radiosity::testing::room::{checks, method_cases};

fn main() {
    for case in method_cases() {
        // per check: (name, lowest, highest) signed relative error (absolute for zero answers)
        let mut range: Vec<(&str, f64, f64)> = Vec::new();
        for seed in 0..8 {
            for (k, (_, name, got, want)) in checks(&case, seed).into_iter().enumerate() {
                let err = if want == 0.0 { got } else { got / want - 1.0 };
                if range.len() <= k {
                    range.push((name, err, err));
                }
                range[k].1 = range[k].1.min(err);
                range[k].2 = range[k].2.max(err);
            }
        }
        let line: Vec<String> = range
            .iter()
            .map(|(n, lo, hi)| format!("{n} [{lo:+.2e}, {hi:+.2e}]"))
            .collect();
        println!("{:?}: {}", case.method, line.join("; "));
    }
}
