//! An FMU from a scenario: the start values from its model, its data files packed into
//! `resources/`, and the shared library found, checked and zipped in.

use crate::package::{write_fmu, Starts};
use emsopt_controller::case::Case;
use emsopt_io::scenario::{Scenario, Setup};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why an FMU could not be built.
#[derive(Debug, Error)]
pub enum Error {
    /// The scenario is not valid.
    #[error(transparent)]
    Scenario(#[from] emsopt_io::Error),
    /// A file could not be read.
    #[error("{path}: {action}: {cause}")]
    Io {
        path: String,
        action: &'static str,
        cause: std::io::Error,
    },
    /// No FMU library where it is looked for.
    #[error("no libemsopt_fmu.so beside {exe} nor in its ../lib/emsopt/: install with ./install.sh (which puts it there), or build it with `cargo build --release -p emsopt-fmu`, or set EMSOPT_FMU_LIBRARY to its path")]
    NoLibrary {
        /// The program that looked.
        exe: String,
    },
    /// The library given is not an FMU library.
    #[error("{path}: not an FMU library ({why}); give the libemsopt_fmu.so that `cargo build --release -p emsopt-fmu` builds")]
    NotLibrary {
        /// The file.
        path: String,
        /// What it is instead.
        why: &'static str,
    },
}

/// An FMU built: its bytes and the library inside.
#[derive(Clone, Debug)]
pub struct Fmu {
    /// The `.fmu` file's bytes.
    pub bytes: Vec<u8>,
    /// The shared library packed.
    pub library: PathBuf,
    /// Its size, bytes.
    pub library_bytes: usize,
}

impl Starts {
    /// The start values of the FMU of `case` on `setup`: the scenario's controller settings,
    /// the engine's idle speed and the cycle's duration.
    pub fn of(setup: &Setup, case: Case) -> Starts {
        let c = setup.scenario.controller_settings(case);
        let gains = |g: emsopt_controller::lambda_control::PiGains| (g.s0, g.kp, g.ki);
        Starts {
            battery: gains(c.battery),
            supercap: gains(c.supercap),
            soc: c.soc,
            u_c: c.u_c_v,
            idle_radps: setup.powertrain.engine.idle_speed,
            duration_s: setup.drive.duration_s(),
        }
    }
}

/// The FMU of RT1 or RT2 (by `case`) on `scenario` (its paths relative to `base`), with
/// `library` (else [`find_library`]'s) as its binary.
pub fn build(
    scenario: &Scenario,
    label: &str,
    base: &Path,
    case: Case,
    library: Option<&Path>,
) -> Result<Fmu, Error> {
    let setup = scenario.build(label, base)?;
    let library = match library {
        Some(p) => p.to_path_buf(),
        None => find_library()?,
    };
    let so = std::fs::read(&library).map_err(|cause| Error::Io {
        path: library.display().to_string(),
        action: "cannot read the FMU library",
        cause,
    })?;
    check_library(&library, &so)?;
    let (packed, data) = pack_data_files(&setup.scenario, base)?;
    let bytes = write_fmu(
        case,
        &packed.to_toml(),
        &Starts::of(&setup, case),
        &so,
        &data,
    )
    .map_err(|cause| Error::Io {
        path: library.display().to_string(),
        action: "cannot assemble the FMU with this library",
        cause,
    })?;
    Ok(Fmu {
        bytes,
        library,
        library_bytes: so.len(),
    })
}

/// The FMU's shared library: `$EMSOPT_FMU_LIBRARY`, else `libemsopt_fmu.so` beside the
/// running program (where cargo builds it) or in its `../lib/emsopt/` (where `install.sh`
/// puts it).
pub fn find_library() -> Result<PathBuf, Error> {
    if let Some(p) = std::env::var_os("EMSOPT_FMU_LIBRARY") {
        return Ok(PathBuf::from(p));
    }
    let exe = std::env::current_exe().map_err(|cause| Error::Io {
        path: "the running program".into(),
        action: "cannot locate it",
        cause,
    })?;
    let dir = exe.parent().map(Path::to_path_buf).unwrap_or_default();
    [
        dir.join("libemsopt_fmu.so"),
        dir.join("../lib/emsopt/libemsopt_fmu.so"),
        dir.join("../libemsopt_fmu.so"),
    ]
    .into_iter()
    .find(|p| p.exists())
    .ok_or_else(|| Error::NoLibrary {
        exe: exe.display().to_string(),
    })
}

/// Files packed into an FMU's resources: `(path inside resources/, bytes)`.
pub type DataFiles = Vec<(String, Vec<u8>)>;

/// The data files a scenario names by path (relative to `base`), to pack into an FMU's
/// resources: the scenario with those values renamed `data/<k>_<file name>` (the FMU
/// resolves them in its resources folder, wherever it is unpacked), and the files.
pub fn pack_data_files(s: &Scenario, base: &Path) -> Result<(Scenario, DataFiles), Error> {
    let mut data: DataFiles = Vec::new();
    let packed = s.map_data_paths(base, |path| -> Result<String, Error> {
        let bytes = std::fs::read(path).map_err(|cause| Error::Io {
            path: path.display().to_string(),
            action: "cannot read a data file",
            cause,
        })?;
        let name = path
            .file_name()
            .map_or("data".into(), |n| n.to_string_lossy().into_owned());
        Ok(match data.iter().find(|(_, b)| *b == bytes) {
            Some((n, _)) => n.clone(),
            None => {
                let n = format!("data/{}_{name}", data.len());
                data.push((n.clone(), bytes));
                n
            }
        })
    })?;
    Ok((packed, data))
}

/// Checks that `bytes` (read from `path`) are an FMU library: a 64-bit little-endian ELF
/// shared object whose dynamic symbol table defines `fmi2Instantiate`.
pub fn check_library(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let why = match elf_defines(bytes, b"fmi2Instantiate") {
        Ok(true) => return Ok(()),
        Ok(false) => "a shared object that does not define fmi2Instantiate",
        Err(why) => why,
    };
    Err(Error::NotLibrary {
        path: path.display().to_string(),
        why,
    })
}

/// Whether a 64-bit little-endian ELF shared object defines the dynamic symbol `name`;
/// `Err` says why `bytes` are not such an object. Reads with bounds checks only.
pub fn elf_defines(bytes: &[u8], name: &[u8]) -> Result<bool, &'static str> {
    let get = |at: usize, n: usize| bytes.get(at..at.checked_add(n)?);
    let u16_at = |at| get(at, 2).map(|b| u16::from_le_bytes([b[0], b[1]]));
    let u32_at = |at| get(at, 4).map(|b| u32::from_le_bytes(b.try_into().unwrap_or([0; 4])));
    let u64_at = |at| get(at, 8).map(|b| u64::from_le_bytes(b.try_into().unwrap_or([0; 8])));
    if get(0, 4) != Some(b"\x7fELF") {
        return Err("not an ELF file");
    }
    if get(4, 2) != Some(&[2, 1]) {
        return Err("not a 64-bit little-endian ELF file");
    }
    if u16_at(16) != Some(3) {
        return Err("an ELF file but not a shared object");
    }
    let bad = "a damaged ELF file";
    let shoff = u64_at(0x28).ok_or(bad)? as usize;
    let shentsize = u16_at(0x3A).ok_or(bad)? as usize;
    let shnum = u16_at(0x3C).ok_or(bad)? as usize;
    let section = |k: usize| -> Option<(u32, usize, usize, u32)> {
        let at = shoff.checked_add(k.checked_mul(shentsize)?)?;
        // sh_type, sh_offset, sh_size, sh_link
        Some((
            u32_at(at.checked_add(4)?)?,
            u64_at(at.checked_add(0x18)?)? as usize,
            u64_at(at.checked_add(0x20)?)? as usize,
            u32_at(at.checked_add(0x28)?)?,
        ))
    };
    for k in 0..shnum {
        let (kind, off, size, link) = section(k).ok_or(bad)?;
        if kind != 11 {
            continue; // SHT_DYNSYM
        }
        let (_, str_off, str_size, _) = section(link as usize).ok_or(bad)?;
        let strings = get(str_off, str_size).ok_or(bad)?;
        for sym in get(off, size).ok_or(bad)?.chunks_exact(24) {
            let name_at = u32::from_le_bytes([sym[0], sym[1], sym[2], sym[3]]) as usize;
            let shndx = u16::from_le_bytes([sym[6], sym[7]]);
            let found = strings
                .get(name_at..)
                .and_then(|t| t.split(|&c| c == 0).next())
                .is_some_and(|n| n == name);
            if found && shndx != 0 {
                return Ok(true);
            }
        }
    }
    Ok(false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn anything_but_an_elf_shared_object_is_refused_with_why() {
        for (bytes, why) in [
            (&b"PK\x03\x04zip"[..], "not an ELF file"),
            (
                &b"\x7fELF\x01\x01"[..],
                "not a 64-bit little-endian ELF file",
            ),
        ] {
            assert_eq!(elf_defines(bytes, b"fmi2Instantiate"), Err(why));
        }
        let mut exe = vec![0u8; 64];
        exe[..6].copy_from_slice(b"\x7fELF\x02\x01");
        exe[16] = 2; // ET_EXEC
        assert_eq!(
            elf_defines(&exe, b"x"),
            Err("an ELF file but not a shared object")
        );
        exe[16] = 3;
        // A section table beyond the file's end is damage, not a panic.
        exe[0x28..0x30].copy_from_slice(&u64::MAX.to_le_bytes());
        exe[0x3C] = 1;
        assert_eq!(elf_defines(&exe, b"x"), Err("a damaged ELF file"));
    }

    #[test]
    fn data_files_named_by_path_are_packed_once_and_renamed() {
        let d = tempfile::tempdir().unwrap();
        let bundled =
            emsopt_io::bundled::find(emsopt_io::bundled::CYCLES, "artemis_rural_road").unwrap();
        std::fs::write(d.path().join("c.csv"), bundled.text).unwrap();
        let mut s = Scenario::default();
        s.cycle.source = "c.csv".into();
        let (packed, data) = pack_data_files(&s, d.path()).unwrap();
        assert_eq!(packed.cycle.source, "data/0_c.csv");
        assert_eq!(data.len(), 1);
        assert_eq!(data[0].1, bundled.text.as_bytes());
        // A bundled name is not a path: nothing to pack.
        let (same, none) = pack_data_files(&Scenario::default(), d.path()).unwrap();
        assert_eq!(same, Scenario::default());
        assert!(none.is_empty());
    }
}
