//! `emsopt energy`: a cycle's duration, distance and wheel energies.

use crate::cli::EnergyArgs;
use anyhow::Result;
use emsopt_core::vehicle::{wheel_energy, Vehicle};
use std::path::Path;

/// `emsopt energy`.
pub(crate) fn energy(args: EnergyArgs) -> Result<()> {
    let EnergyArgs {
        cycle,
        vehicle,
        json,
    } = args;
    let (v, note) = match &vehicle {
        Some(p) => emsopt_io::scenario::read_vehicle_file(p)?,
        None => (Vehicle::default(), None),
    };
    let notes: Vec<String> = note.into_iter().collect();
    let (c, _) = emsopt_io::scenario::read_cycle(&cycle, Path::new(""), "--cycle")?;
    let e = wheel_energy(&v, &c);
    if json {
        let j = emsopt_io::output::energy_json(&c, &e, &notes);
        println!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        println!(
            "cycle {}: {:.0} s, {:.3} km",
            c.name,
            e.duration_s,
            e.distance_m / 1000.0
        );
        println!(
            "  traction  {:>10.1} kJ (positive wheel energy)",
            e.traction_j / 1000.0
        );
        println!("  drag      {:>10.1} kJ", e.drag_j / 1000.0);
        println!("  rolling   {:>10.1} kJ", e.rolling_j / 1000.0);
        println!(
            "  braking   {:>10.1} kJ (to be taken at the wheels)",
            e.braking_j / 1000.0
        );
        if e.climbing_j != 0.0 {
            println!("  climbing  {:>10.1} kJ", e.climbing_j / 1000.0);
        }
        for n in &notes {
            println!("note: {n}");
        }
    }
    Ok(())
}
