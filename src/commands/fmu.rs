//! `emsopt fmu build`: an FMU of RT1 or RT2.

use crate::commands::load;
use anyhow::Result;
use emsopt_core::strategy::Case;
use std::path::Path;

/// `emsopt fmu build`.
pub(crate) fn fmu_build(scenario: Option<&Path>, case: Case, out: &Path) -> Result<()> {
    let (s, label, base) = load(scenario)?;
    let fmu = emsopt_fmu_model::assemble::build(&s, &label, &base, case, None)?;
    emsopt_io::output::write_atomic(out, &fmu.bytes)?;
    println!(
        "{}: RT{} FMU, {} bytes ({} bytes of it the linux64 library {})",
        out.display(),
        case.number(),
        fmu.bytes.len(),
        fmu.library_bytes,
        fmu.library.display()
    );
    match &fmu.win64 {
        Some((p, n)) => println!("  win64 library {} ({n} bytes)", p.display()),
        None => eprintln!(
            "note: linux64 only: no emsopt_fmu.dll found (./install.sh builds one when the mingw-w64 toolchain and Rust's x86_64-pc-windows-gnu target are installed; or set EMSOPT_FMU_LIBRARY_WIN64)"
        ),
    }
    Ok(())
}
