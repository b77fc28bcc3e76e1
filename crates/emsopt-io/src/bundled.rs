//! The public data compiled into the program, with its provenance. The files are the
//! project's copies under `data/` (each folder's SOURCES.md gives origin and licence).

/// A bundled file.
#[derive(Debug, Clone, Copy)]
pub struct Bundled {
    /// Name a scenario uses.
    pub name: &'static str,
    /// File name under `data/`.
    pub file: &'static str,
    /// Contents.
    pub text: &'static str,
    /// Where it comes from and under which licence.
    pub provenance: &'static str,
}

macro_rules! bundled {
    ($name:expr, $file:expr, $prov:expr) => {
        Bundled {
            name: $name,
            file: $file,
            text: include_str!(concat!("../data/", $file)),
            provenance: $prov,
        }
    };
}

const CARCULATOR: &str =
    "carculator_utils (Paul Scherrer Institut), BSD-3-Clause; see data/cycles/SOURCES.md";
const FASTSIM: &str = "NREL FASTSim, Apache-2.0; see data/cycles/SOURCES.md";
const ADVISOR: &str =
    "NREL ADVISOR 2003 data (ADVISOR licence, non-proprietary files); see data/*/SOURCES.md";

/// Drive cycles (`time_s,speed_kmh`, 1 s).
pub const CYCLES: &[Bundled] = &[
    bundled!(
        "artemis_rural_road",
        "cycles/artemis_rural_road.csv",
        CARCULATOR
    ),
    bundled!("artemis_urban", "cycles/artemis_urban.csv", CARCULATOR),
    bundled!(
        "artemis_motorway_130",
        "cycles/artemis_motorway_130.csv",
        CARCULATOR
    ),
    bundled!(
        "artemis_motorway_150",
        "cycles/artemis_motorway_150.csv",
        CARCULATOR
    ),
    bundled!("nedc", "cycles/nedc.csv", CARCULATOR),
    bundled!("wltc_class3a", "cycles/wltc_class3a.csv", FASTSIM),
    bundled!("wltc_class3b", "cycles/wltc_class3b.csv", FASTSIM),
    bundled!("udds", "cycles/udds.csv", FASTSIM),
    bundled!("hwfet", "cycles/hwfet.csv", FASTSIM),
    bundled!("us06", "cycles/us06.csv", FASTSIM),
];

/// Engine fuel maps, with their torque-limit files.
pub const ENGINES: &[(Bundled, Bundled)] = &[
    (
        bundled!(
            "SI95",
            "engine/FC_SI95_saturn1.9L_map.csv",
            "ADVISOR FC_SI95.m: Saturn 1.9 L 95 kW DOHC SI"
        ),
        bundled!(
            "SI95 limits",
            "engine/FC_SI95_saturn1.9L_torque_limits.csv",
            ADVISOR
        ),
    ),
    (
        bundled!(
            "SI41",
            "engine/FC_SI41_emis_geo1.0L_map.csv",
            "ADVISOR FC_SI41_emis.m: Geo 1.0 L 41 kW SI, with HC/CO/NOx"
        ),
        bundled!(
            "SI41 limits",
            "engine/FC_SI41_emis_geo1.0L_torque_limits.csv",
            ADVISOR
        ),
    ),
    (
        bundled!(
            "SI63",
            "engine/FC_SI63_emis_saturn1.9L_nonenriched_map.csv",
            "ADVISOR FC_SI63_emis.m: Saturn 1.9 L 63 kW SOHC, non-enriched, with HC/CO/NOx"
        ),
        bundled!(
            "SI63 limits",
            "engine/FC_SI63_emis_saturn1.9L_nonenriched_torque_limits.csv",
            ADVISOR
        ),
    ),
];

/// 12 V lead-acid batteries (`soc,voc_V,r_dis_ohm,r_chg_ohm`).
pub const BATTERIES: &[Bundled] = &[
    bundled!(
        "PB25",
        "components/battery_ESS_PB25_hawker_genesis_12V26Ah.csv",
        "ADVISOR ESS_PB25.m: Hawker Genesis 12V26Ah10EP VRLA, 25 Ah"
    ),
    bundled!(
        "PB28",
        "components/battery_ESS_PB28_johnson_controls_12-95.csv",
        "ADVISOR ESS_PB28.m: Johnson Controls 12-95, 28 Ah"
    ),
    bundled!(
        "PB65",
        "components/battery_ESS_PB65_optima_D750S_draft.csv",
        "ADVISOR ESS_PB65_FocusEV.m: Optima D750S, 55 Ah (draft)"
    ),
    bundled!(
        "PB85",
        "components/battery_ESS_PB85_horizon_12N85.csv",
        "ADVISOR ESS_PB85.m: Horizon 12N85, 85 Ah (not confirmed)"
    ),
];

/// Capacities and limits of the bundled batteries.
pub const BATTERY_SCALARS: Bundled =
    bundled!("battery scalars", "components/battery_scalars.csv", ADVISOR);

/// The names of a list, for error messages.
pub fn names(list: &[Bundled]) -> String {
    list.iter().map(|b| b.name).collect::<Vec<_>>().join(", ")
}

/// Finds a bundled item by name (ignoring case).
pub fn find<'a>(list: &'a [Bundled], name: &str) -> Option<&'a Bundled> {
    list.iter().find(|b| b.name.eq_ignore_ascii_case(name))
}
