//! `emsopt list`: the bundled data.

use emsopt_io::bundled;

/// `emsopt list`.
pub(crate) fn list() {
    println!("cycles:");
    for b in bundled::CYCLES {
        println!("  {:<22} {}", b.name, b.provenance);
    }
    println!("engines:");
    for (b, _) in bundled::ENGINES {
        println!("  {:<22} {}", b.name, b.provenance);
    }
    println!("batteries:");
    for b in bundled::BATTERIES {
        println!("  {:<22} {}", b.name, b.provenance);
    }
}
