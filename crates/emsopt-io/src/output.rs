//! Result files: the summary (JSON) and one time series (CSV) per strategy, written
//! atomically: to a temporary file in the same folder, then renamed, so that a reader
//! never sees a half-written file.

use crate::error::{Error, Result};
use crate::scenario::Setup;
use crate::study::{Run, StrategyResult, Study};
use emsopt_core::start_stop::EngineMode;
use emsopt_core::strategy::{Case, Method, Strategy};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// An I/O error of `action` on `p`, for `map_err`.
fn io(action: &'static str, p: &Path) -> impl FnOnce(std::io::Error) -> Error {
    let p = p.display().to_string();
    move |cause| Error::Io {
        path: p,
        action,
        cause,
    }
}

/// Writes `bytes` to `path` through a temporary file and a rename ([`AtomicFile`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write as _;
    let mut f = AtomicFile::create(path)?;
    // A failed write (a full disk) leaves no temporary file, and the error names the output.
    f.write_all(bytes).map_err(io("cannot write", path))?;
    f.commit()
}

/// A file written through a temporary file beside it (buffered), renamed into place by
/// [`AtomicFile::commit`]; dropped uncommitted (an error on the way), the temporary file is
/// removed and the earlier file, if any, stays as it was.
pub struct AtomicFile {
    path: PathBuf,
    tmp: PathBuf,
    file: Option<std::io::BufWriter<std::fs::File>>,
}

impl AtomicFile {
    /// Starts writing `path`.
    pub fn create(path: &Path) -> Result<Self> {
        let name = path
            .file_name()
            .map_or("out".into(), |n| n.to_string_lossy().into_owned());
        let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
        let file = std::fs::File::create(&tmp).map_err(io("cannot write", path))?;
        Ok(AtomicFile {
            path: path.to_path_buf(),
            tmp,
            file: Some(std::io::BufWriter::new(file)),
        })
    }

    /// The file's name, for messages.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes the file and renames it into place.
    pub fn commit(mut self) -> Result<()> {
        use std::io::Write as _;
        let file = self.file.take();
        let done = file
            .map_or(Ok(()), |mut f| f.flush())
            .map_err(io("cannot write", &self.path));
        done.and_then(|()| {
            std::fs::rename(&self.tmp, &self.path).map_err(io(
                "cannot rename the temporary file into place",
                &self.path,
            ))
        })
    }
}

impl std::io::Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match &mut self.file {
            Some(f) => f.write(buf),
            None => Err(std::io::Error::other("the file is closed")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.as_mut().map_or(Ok(()), |f| f.flush())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        // Committed: renamed, so this finds nothing; otherwise the half-written file goes.
        self.file = None;
        let _ = std::fs::remove_file(&self.tmp);
    }
}

/// Checks that `dir` exists, is a folder and is writable, before any work starts.
pub fn prepare_dir(dir: &Path) -> Result<()> {
    let label = dir.display().to_string();
    let fail = |action: &'static str, cause: std::io::Error| Error::Io {
        path: label.clone(),
        action,
        cause,
    };
    match std::fs::metadata(dir) {
        Err(e) => {
            return Err(fail(
                "the output folder does not exist (create it first, e.g. mkdir -p)",
                e,
            ))
        }
        Ok(m) if !m.is_dir() => {
            return Err(fail(
                "the output path is not a folder",
                std::io::Error::other("a file is in the way"),
            ))
        }
        Ok(_) => {}
    }
    let probe = dir.join(format!(".emsopt-write-test-{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(|e| fail("the output folder is not writable", e))?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

/// The list of files the last run wrote into an output folder (so that the next run removes
/// the ones it does not write again, and nothing else).
pub const OUTPUTS_LIST: &str = ".emsopt-outputs";

/// A run's output folder, written as a whole: every file goes into a hidden staging folder
/// inside it, and [`RunOutput::commit`] moves them in (`summary.json` last, so its presence
/// means the set is complete) and removes what an earlier run wrote that this one did not
/// (the time series and figures of strategies not run this time). Dropped without a commit
/// (an error), the staging folder is removed and the folder keeps its previous outputs (or,
/// if `begin` created it, is removed again).
#[derive(Debug)]
pub struct RunOutput {
    dir: PathBuf,
    staging: PathBuf,
    committed: bool,
    /// The folders `begin` created, `dir` first and its new parents after: dropped without
    /// a commit, they are removed again (each only if empty).
    created: Vec<PathBuf>,
}

impl RunOutput {
    /// Creates `dir` (with its parents) if needed, checks that it is a writable folder and
    /// opens a staging folder in it. Staging folders of runs no longer alive are removed.
    pub fn begin(dir: &Path) -> Result<RunOutput> {
        let created: Vec<PathBuf> = dir
            .ancestors()
            .filter(|p| !p.as_os_str().is_empty())
            .take_while(|p| !p.exists())
            .map(Path::to_path_buf)
            .collect();
        std::fs::create_dir_all(dir).map_err(|cause| Error::Io {
            path: dir.display().to_string(),
            action: "cannot create the output folder",
            cause,
        })?;
        prepare_dir(dir)?;
        if let Ok(entries) = std::fs::read_dir(dir) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if let Some(pid) = name.strip_prefix(".emsopt-staging-") {
                    let alive = Path::new("/proc").join(pid).exists();
                    if !alive {
                        let _ = std::fs::remove_dir_all(e.path());
                    }
                }
            }
        }
        let staging = dir.join(format!(".emsopt-staging-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&staging);
        std::fs::create_dir(&staging).map_err(|cause| Error::Io {
            path: staging.display().to_string(),
            action: "cannot create the staging folder inside the output folder",
            cause,
        })?;
        Ok(RunOutput {
            dir: dir.to_path_buf(),
            staging,
            committed: false,
            created,
        })
    }

    /// Where to write the run's files.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// The output folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Moves the staged files into the folder and removes the previous run's files that
    /// were not written again; returns the names written.
    pub fn commit(mut self) -> Result<Vec<String>> {
        let mut names: Vec<String> = std::fs::read_dir(&self.staging)
            .map_err(io("cannot list the staged outputs", &self.staging))?
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        // summary.json last: when it is there, so is everything it describes.
        names.sort_by_key(|n| n == "summary.json");
        let list = self.dir.join(OUTPUTS_LIST);
        let previous = std::fs::read_to_string(&list).unwrap_or_default();
        let previous: Vec<&str> = previous.lines().filter(|l| !l.is_empty()).collect();
        // First the list of both runs' files, so that an interruption below leaves nothing
        // the next run would not know it wrote; then the new files, summary.json last; then
        // the previous run's files not written again; then the list of this run's.
        let mut both: Vec<&str> = previous.clone();
        both.extend(
            names
                .iter()
                .map(String::as_str)
                .filter(|n| !previous.contains(n)),
        );
        write_atomic(&list, (both.join("\n") + "\n").as_bytes())?;
        for n in &names {
            let to = self.dir.join(n);
            std::fs::rename(self.staging.join(n), &to)
                .map_err(io("cannot move the output into place", &to))?;
        }
        for old in previous {
            let stale = !names.iter().any(|n| n == old);
            // Only plain names this tool wrote; never a path out of the folder.
            if stale && !old.contains('/') && !old.contains('\\') && !old.starts_with('.') {
                match std::fs::remove_file(self.dir.join(old)) {
                    Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                        return Err(io(
                            "cannot remove a previous run's output",
                            &self.dir.join(old),
                        )(e))
                    }
                    _ => {}
                }
            }
        }
        write_atomic(&list, (names.join("\n") + "\n").as_bytes())?;
        let _ = std::fs::remove_dir(&self.staging);
        self.committed = true;
        Ok(names)
    }
}

impl Drop for RunOutput {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
            // Only empty folders: remove_dir fails on anything put there since.
            for d in &self.created {
                if std::fs::remove_dir(d).is_err() {
                    break;
                }
            }
        }
    }
}

/// One strategy in the summary.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct StrategySummary {
    /// The strategy (its name in the outputs).
    #[serde(rename = "name")]
    pub strategy: Strategy,
    /// Case study (1 or 2 in the outputs).
    pub case: Case,
    /// Fuel, g.
    pub fuel_g: f64,
    /// Fuel, L/100 km.
    pub fuel_l_per_100km: f64,
    /// Hydrocarbons, g (when the engine has pollutant maps).
    pub hc_g: Option<f64>,
    /// Carbon monoxide, g (when the engine has pollutant maps).
    pub co_g: Option<f64>,
    /// Nitrogen oxides, g (when the engine has pollutant maps).
    pub nox_g: Option<f64>,
    /// What the energy management minimised when pollutants are priced (paper Remark 1),
    /// `fuel + Σ w_i·emission_i`, g (`engine.emission_weights`; none when all are zero).
    pub cost_g: Option<f64>,
    /// Saving against the case's baseline, %.
    pub saving_pct: Option<f64>,
    /// SOC(T) − SOC(0), % SOC.
    pub delta_soc_pct: f64,
    /// Change of the supercapacitor state `SOC_sc = (U_c² − U_min²)/(U_max² − U_min²)`,
    /// % (case 2 only).
    pub delta_soc_sc_pct: Option<f64>,
    /// U_c(T) − U_c(0), V (case 2 only).
    pub delta_u_c_v: Option<f64>,
    /// Time with U_c at the operating band's limits (within 1 mV), s (case 2 only).
    pub time_at_supercap_limits_s: Option<f64>,
    /// Share of the DC/DC's input energy taken while the fuel was cut (the supercapacitor
    /// filled from braking), % (case 2 only).
    pub dcdc_braking_share_pct: Option<f64>,
    /// The supercapacitor's energy books: `Σ −Ū_c·I_sc·Δt − ½·C·(U_c(T)² − U_c(0)²)`, J
    /// (case 2 only; zero but for rounding).
    pub supercap_energy_residual_j: Option<f64>,
    /// Fuel corrected for the net change of stored energy, g.
    pub fuel_corrected_g: f64,
    /// Fuel price of a joule stored in the battery used for the correction (equivalence
    /// factor), –.
    pub correction_factor: f64,
    /// Fuel price of a joule stored in the supercapacitor used for the correction, – (case
    /// 2 only).
    pub correction_factor_supercap: Option<f64>,
    /// Saving of the corrected fuel against the baseline's corrected fuel, %.
    pub corrected_saving_pct: Option<f64>,
    /// Co-state λ1 (constant for OPTI, final estimate for RT), J (`−s·U_oc·Q_bat`).
    pub lambda_j: Option<f64>,
    /// Equivalence factor s1 matching λ1, –.
    pub s: Option<f64>,
    /// Shooting evaluations (OPTI): full passes of the cycle.
    pub iterations: Option<usize>,
    /// Whether the OPTI shooting met its tolerances (false: the closest run found, or one
    /// side of a jump of the residual, is reported).
    pub converged: Option<bool>,
    /// Corrected fuel above DP's corrected fuel (the global optimum of the same case), %,
    /// when DP ran.
    pub gap_to_dp_pct: Option<f64>,
    /// Alternator electrical energy, kJ.
    pub alternator_kj: f64,
    /// Share of it produced with the fuel cut off (braking), %.
    pub alternator_braking_share_pct: f64,
    /// Mean alternator efficiency, %.
    pub alternator_efficiency_pct: f64,
    /// Charge put into the battery but not stored (coulombic inefficiency), Ah.
    pub battery_charge_lost_ah: f64,
    /// Energy lost with it, `Σ U_oc·(1 − η_coul)·(−I_bat)·Δt` while charging, kJ (a term of
    /// the energy balance).
    pub battery_coulombic_loss_kj: f64,
    /// Relative residual of the energy balance, –.
    pub energy_balance_residual: f64,
    /// Solve time, ms.
    pub solve_time_ms: f64,
    /// What start-stop did (absent without it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start_stop: Option<StartStopSummary>,
}

/// What start-stop did over a strategy's run.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct StartStopSummary {
    /// Times the engine stopped.
    pub stops: usize,
    /// Time with the engine stopped, s.
    pub engine_off_s: f64,
    /// Energy the starter drew, kJ.
    pub cranking_kj: f64,
    /// The lowest bus voltage of a cranking, V (null: no cranking).
    pub min_cranking_voltage_v: Option<f64>,
}

/// The whole summary.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Summary {
    /// The emsopt version that made it.
    pub emsopt_version: String,
    /// The git commit it was built from; `null` when built outside the repository.
    pub emsopt_commit: Option<String>,
    /// Scenario name.
    pub scenario: String,
    /// Cycle name.
    pub cycle: String,
    /// Duration, s.
    pub duration_s: f64,
    /// Distance, km.
    pub distance_km: f64,
    /// Where every part of the data comes from; parts marked ASSUMED are models, not
    /// measurements.
    pub provenance: Vec<String>,
    /// How `fuel_corrected_g` is computed.
    pub correction_method: String,
    /// DP1's convergence in its SOC and control grids, when asked for (`--dp-convergence`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dp_convergence: Option<crate::study::DpConvergence>,
    /// Per strategy.
    pub strategies: Vec<StrategySummary>,
    /// The strategies that failed, with why (absent when none did).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub failed: Vec<crate::study::Failure>,
}

/// Method of the stored-energy correction, as said in every summary.
pub const CORRECTION_METHOD: &str = "fuel_corrected_g = fuel_g − (s · ΔE_bat + s_sc · ΔE_sc) / Q_lhv, where ΔE_bat \
is the change of the battery's inner energy Σ U_oc·(−I_stored)·Δt over the cycle (I_stored the charge stored: \
I_bat discharging, η_coul·I_bat charging), ΔE_sc the supercapacitor's ½·C·U_c² change (summed as \
Σ Ū_c·(−I_sc)·Δt at the mid-step voltage, which equals it), and each store's energy is priced at its own \
marginal fuel price at the case's optimum. The battery's s, shared by all strategies of a case: that case's OPTI \
equivalence factor when it converged, else the other case's, else 1/(η̄_engine·η̄_alternator) of the baseline run \
(the mean price along its chain). The supercapacitor's s_sc: OPTI2's −λ2/(C·U_c) on the cycle's last step \
(λ2 at the end is the multiplier of the end condition on U_c; where ΔU_c jumps over zero with s2, as when free \
braking energy can fill the supercapacitor or not at the same fuel, that price is where it jumps), else the \
battery's s.";

/// The price of stored energy used for a case, and where it comes from.
pub fn correction_price(study: &Study, case: Case) -> (f64, &'static str) {
    // Only a converged optimum's equivalence factor is a price.
    let usable =
        |r: &&StrategyResult| r.strategy.method != Method::Optimal || r.converged() != Some(false);
    let of = |method: Method| {
        study
            .results
            .iter()
            .filter(usable)
            .find(|r| r.strategy == Strategy::new(method, case))
    };
    let any_opti = study
        .results
        .iter()
        .filter(usable)
        .find(|r| r.strategy.method == Method::Optimal)
        .and_then(|r| r.s());
    if let Some(s) = of(Method::Optimal).and_then(|r| r.s()) {
        (s, "OPTI's equivalence factor")
    } else if let Some(s) = any_opti {
        (
            s,
            "the other case's OPTI equivalence factor (same engine and cycle)",
        )
    } else if let Some(b) = of(Method::Baseline) {
        (
            b.totals().chain_factor(),
            "the baseline's mean chain 1/(η̄_engine·η̄_alternator)",
        )
    } else {
        let first = study.results.iter().find(|r| r.case() == case);
        (
            first.map_or(1.0, |r| r.totals().chain_factor()),
            "the first strategy's mean chain 1/(η̄_engine·η̄_alternator)",
        )
    }
}

/// The price of the supercapacitor's stored energy (case 2), and where it comes from: OPTI2's
/// equivalence factor on its last step when OPTI2 ran, else the battery's price for case 2.
pub fn supercap_price(study: &Study) -> (f64, &'static str) {
    study
        .results
        .iter()
        .find(|r| r.strategy == Strategy::OPTI2)
        .and_then(|r| r.s_supercap())
        .map_or_else(
            || {
                (
                    correction_price(study, Case::Dual).0,
                    "the battery's price (OPTI2 did not run)",
                )
            },
            |s| {
                (
                    s,
                    "OPTI2's supercapacitor equivalence factor at the cycle's end",
                )
            },
        )
}

impl Summary {
    /// Builds the summary of a study.
    pub fn new(setup: &Setup, study: &Study) -> Summary {
        let lhv = setup.drive.lhv_j_per_kg;
        let density = setup.powertrain.engine.fuel_density_kg_m3;
        let dist_km = setup.drive.distance_m() / 1000.0;
        let price = |case: Case| correction_price(study, case);
        let sc = &setup.supercap;
        let emissions = setup.drive.has_emissions();
        let priced = setup.powertrain.engine.emission_weights.any();
        let of = |method: Method, case: Case| {
            study
                .results
                .iter()
                .find(move |r| r.strategy == Strategy::new(method, case))
        };
        let s_sc = supercap_price(study).0;
        // Each store at its own price; case 1 has no supercapacitor energy to price.
        let corrected = |t: &emsopt_core::simulate::Totals, case: Case| {
            t.corrected_fuel_each_kg(price(case).0, s_sc, lhv)
        };
        let dp = |case: Case| {
            of(Method::DynamicProgramming, case).map(|r| corrected(r.totals(), case) * 1e3)
        };
        let baseline = |case: Case| {
            of(Method::Baseline, case).map(|r| (r.totals().fuel_kg, corrected(r.totals(), case)))
        };
        let strategies = study
            .results
            .iter()
            .map(|r| {
                let t = r.totals();
                let fuel_g = t.fuel_kg * 1e3;
                let (s_corr, _) = price(r.case());
                let corr_g = corrected(t, r.case()) * 1e3;
                let base = baseline(r.case());
                StrategySummary {
                    strategy: r.strategy,
                    case: r.case(),
                    fuel_g,
                    fuel_l_per_100km: t.fuel_kg / density * 1e3 / dist_km * 100.0,
                    hc_g: emissions.then_some(t.emissions_kg[0] * 1e3),
                    co_g: emissions.then_some(t.emissions_kg[1] * 1e3),
                    nox_g: emissions.then_some(t.emissions_kg[2] * 1e3),
                    cost_g: priced.then_some(t.cost_kg * 1e3),
                    saving_pct: base.map(|(b, _)| (1.0 - t.fuel_kg / b) * 100.0),
                    delta_soc_pct: r.run.delta_soc() * 100.0,
                    delta_soc_sc_pct: match &r.run {
                        Run::Dual(x) => Some((sc.soc(x.u_c_end) - sc.soc(x.u_c_start)) * 100.0),
                        Run::Single(_) => None,
                    },
                    delta_u_c_v: match &r.run {
                        Run::Dual(x) => Some(x.delta_u_c()),
                        Run::Single(_) => None,
                    },
                    time_at_supercap_limits_s: match &r.run {
                        Run::Dual(x) => Some(x.time_at_limits_s),
                        Run::Single(_) => None,
                    },
                    dcdc_braking_share_pct: match &r.run {
                        Run::Dual(_) if t.dcdc_in_j > 0.0 => {
                            Some(t.dcdc_in_cut_j / t.dcdc_in_j * 100.0)
                        }
                        Run::Dual(_) => Some(0.0),
                        Run::Single(_) => None,
                    },
                    supercap_energy_residual_j: match &r.run {
                        Run::Dual(x) => {
                            Some(t.supercap_j - (sc.energy_j(x.u_c_end) - sc.energy_j(x.u_c_start)))
                        }
                        Run::Single(_) => None,
                    },
                    fuel_corrected_g: corr_g,
                    correction_factor: s_corr,
                    correction_factor_supercap: (r.case() == Case::Dual).then_some(s_sc),
                    corrected_saving_pct: base.map(|(_, b)| (1.0 - corr_g / 1e3 / b) * 100.0),
                    lambda_j: r.lambda(),
                    s: r.s(),
                    iterations: r.iterations(),
                    converged: r.converged(),
                    gap_to_dp_pct: dp(r.case()).map(|d| (corr_g / d - 1.0) * 100.0),
                    alternator_kj: t.alternator_e_j / 1e3,
                    alternator_braking_share_pct: if t.alternator_e_j > 0.0 {
                        t.alternator_e_cut_j / t.alternator_e_j * 100.0
                    } else {
                        0.0
                    },
                    alternator_efficiency_pct: t.alternator_efficiency() * 100.0,
                    battery_charge_lost_ah: t.battery_charge_lost_as / 3600.0,
                    battery_coulombic_loss_kj: t.battery_coulombic_loss_j / 1e3,
                    energy_balance_residual: t.balance_residual_j() / t.fuel_j.max(1.0),
                    solve_time_ms: r.solve_time_ms,
                    start_stop: match &r.run {
                        Run::Single(x) => x.start_stop,
                        Run::Dual(x) => x.start_stop,
                    }
                    .map(|b| StartStopSummary {
                        stops: b.stops,
                        engine_off_s: b.engine_off_s,
                        cranking_kj: b.cranking_j / 1e3,
                        min_cranking_voltage_v: b.min_cranking_voltage_v,
                    }),
                }
            })
            .collect();
        Summary {
            emsopt_version: env!("CARGO_PKG_VERSION").into(),
            emsopt_commit: crate::COMMIT.map(String::from),
            scenario: setup.scenario.name.clone(),
            cycle: setup.cycle.name.clone(),
            duration_s: setup.drive.duration_s(),
            distance_km: dist_km,
            provenance: setup.provenance.clone(),
            dp_convergence: None,
            correction_method: {
                let mut m = CORRECTION_METHOD.to_string();
                for case in Case::ALL {
                    if study.results.iter().any(|r| r.case() == case) {
                        m.push_str(&format!(
                            " Case {}: s = {:.4}, {}.",
                            case.number(),
                            price(case).0,
                            price(case).1
                        ));
                    }
                }
                if study.results.iter().any(|r| r.case() == Case::Dual) {
                    let (s, why) = supercap_price(study);
                    m.push_str(&format!(" Supercapacitor: s_sc = {s:.4}, {why}."));
                }
                m
            },
            strategies,
            failed: study.failures.clone(),
        }
    }

    /// Pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// The human table.
    pub fn to_table(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{} on {}: {:.3} km in {:.0} s",
            self.scenario, self.cycle, self.distance_km, self.duration_s
        );
        let _ = writeln!(
            s,
            "{:<7} {:>4} {:>10} {:>10} {:>9} {:>9} {:>10} {:>11} {:>10} {:>8} {:>9}",
            "strategy",
            "case",
            "fuel_g",
            "l_100km",
            "saving_%",
            "dSOC_%",
            "dSOCsc_%",
            "fuel_corr_g",
            "corr_sav_%",
            "s",
            "time_ms"
        );
        let opt = |v: Option<f64>, p: usize| v.map_or("-".to_string(), |v| format!("{v:.p$}"));
        for r in &self.strategies {
            let _ = writeln!(
                s,
                "{:<7} {:>4} {:>10.3} {:>10.3} {:>9} {:>9.3} {:>10} {:>11.3} {:>10} {:>8} {:>9.1}",
                r.strategy.name(),
                r.case.number(),
                r.fuel_g,
                r.fuel_l_per_100km,
                opt(r.saving_pct, 3),
                r.delta_soc_pct,
                opt(r.delta_soc_sc_pct, 3),
                r.fuel_corrected_g,
                opt(r.corrected_saving_pct, 3),
                opt(r.s, 4),
                r.solve_time_ms
            );
        }
        for f in &self.failed {
            let _ = writeln!(s, "{:<7} FAILED: {}", f.strategy.name(), f.error);
        }
        if self.strategies.iter().any(|r| r.gap_to_dp_pct.is_some()) {
            let _ = writeln!(
                s,
                "\nCorrected fuel above DP (the global optimum of the same case):"
            );
            let not_dp = |r: &&StrategySummary| r.strategy.method != Method::DynamicProgramming;
            for r in self.strategies.iter().filter(not_dp) {
                if let Some(g) = r.gap_to_dp_pct {
                    let _ = writeln!(s, "  {:<7} {:+.4} %", r.strategy.name(), g);
                }
            }
        }
        if let Some(c) = &self.dp_convergence {
            let _ = writeln!(s, "\nDP1 grid convergence (corrected fuel):");
            // The control grid's run at the full SOC grid is the SOC grid's last: once.
            let points =
                c.soc_grid.iter().chain(c.control_grid.iter().filter(|p| {
                    p.control_points != c.soc_grid[c.soc_grid.len() - 1].control_points
                }));
            for p in points {
                let _ = writeln!(
                    s,
                    "  {:>6} SOC × {:>4} currents: {:.4} g (raw {:.4} g, ΔSOC {:+.4} %), {:.0} ms",
                    p.soc_points,
                    p.control_points,
                    p.fuel_corrected_g,
                    p.fuel_g,
                    p.delta_soc_pct,
                    p.solve_time_ms
                );
            }
            let _ = writeln!(
                s,
                "  estimated grid error of DP1 (SOC half → full plus currents full → 4×): {:.4} g, {:.4} %",
                c.grid_error_g, c.grid_error_pct
            );
        }
        for r in self
            .strategies
            .iter()
            .filter(|r| r.converged == Some(false))
        {
            let _ = writeln!(
                s,
                "\nWarning: {} did not converge (ΔSOC {:+.3} %{}); see docs/model.md.",
                r.strategy.name(),
                r.delta_soc_pct,
                r.delta_u_c_v
                    .map_or(String::new(), |d| format!(", ΔU_c {d:+.3} V"))
            );
        }
        let _ = writeln!(s, "\nCorrected fuel: {}", self.correction_method);
        for p in self.provenance.iter().filter(|p| p.contains("ASSUMED")) {
            let _ = writeln!(s, "Note: {p}");
        }
        s
    }
}

/// `emsopt energy --json`: a cycle's duration, distance (km) and wheel energies (kJ).
pub fn energy_json(
    cycle: &emsopt_core::cycle::Cycle,
    e: &emsopt_core::vehicle::WheelEnergy,
    notes: &[String],
) -> serde_json::Value {
    serde_json::json!({
        "cycle": cycle.name,
        "notes": notes,
        "duration_s": e.duration_s,
        "distance_km": e.distance_m / 1000.0,
        "traction_kj": e.traction_j / 1000.0,
        "drag_kj": e.drag_j / 1000.0,
        "rolling_kj": e.rolling_j / 1000.0,
        "braking_kj": e.braking_j / 1000.0,
        "climbing_kj": e.climbing_j / 1000.0,
        "kinetic_change_kj": e.kinetic_change_j / 1000.0,
    })
}

/// The columns of a strategy's time series: [`crate::columns::COLUMNS`], with case 2's
/// DC/DC and supercapacitor columns for a case-2 strategy, the pollutants' where the engine
/// has their maps and the cost's where pollutants are priced.
pub fn timeseries_columns(
    setup: &Setup,
    r: &StrategyResult,
) -> Vec<&'static crate::columns::Column> {
    use crate::columns::Emissions;
    let two = matches!(r.run, Run::Dual(_));
    let maps = setup.drive.has_emissions();
    let priced = setup.powertrain.engine.emission_weights.any();
    let start_stop = setup.drive.start_stop.is_some();
    crate::columns::COLUMNS
        .iter()
        .filter(|c| two || !c.dual_only)
        .filter(|c| start_stop || !c.start_stop_only)
        .filter(|c| match c.emissions {
            Emissions::Any => true,
            Emissions::Maps => maps,
            Emissions::Priced => priced,
        })
        .collect()
}

/// Calls `f` with every row of a strategy's time series, in time order.
pub fn for_each_row(setup: &Setup, r: &StrategyResult, mut f: impl FnMut(&crate::columns::Row)) {
    use crate::columns::{Row, SupercapRow};
    let steps = setup.drive.steps.iter();
    let crank = |engine| match (engine, setup.drive.start_stop) {
        (EngineMode::Crank, Some(ss)) => ss.crank_current_a,
        _ => 0.0,
    };
    match &r.run {
        Run::Single(run) => {
            for (s, rec) in steps.zip(run.history.iter().flatten()) {
                let d = &rec.decision;
                let ran = emsopt_core::simulate::as_run(s, rec.engine);
                f(&Row {
                    step: &ran,
                    soc: rec.soc,
                    bus: rec.flows.bus(),
                    lambda1: d.lambda1,
                    s1: d.s1,
                    hamiltonian: d.hamiltonian,
                    u_esc: rec.flows.u_bat,
                    supercap: None,
                    engine_on: !rec.engine.is_stopped(),
                    crank_current_a: crank(rec.engine),
                });
            }
        }
        Run::Dual(run) => {
            let sc = &setup.supercap;
            for (s, rec) in steps.zip(run.history.iter().flatten()) {
                let (fl, d) = (&rec.flows, &rec.decision);
                let ran = emsopt_core::simulate::as_run(s, rec.engine);
                f(&Row {
                    step: &ran,
                    soc: rec.soc,
                    bus: fl.bus(),
                    lambda1: d.lambda1,
                    s1: d.s1,
                    hamiltonian: d.hamiltonian,
                    u_esc: fl.u_sc,
                    supercap: Some(SupercapRow {
                        i_dc_out: fl.i_dc_out,
                        p_dc_in: fl.p_dc_in,
                        u_c: rec.u_c,
                        i_sc: fl.i_sc,
                        soc_sc: sc.soc(rec.u_c),
                        lambda2: d.lambda2,
                        s2: d.s2,
                    }),
                    engine_on: !rec.engine.is_stopped(),
                    crank_current_a: crank(rec.engine),
                });
            }
        }
    }
}

/// The time series of one strategy as CSV, the columns of [`timeseries_columns`].
pub fn timeseries_csv(setup: &Setup, r: &StrategyResult) -> String {
    use crate::columns::Cell;
    let columns = timeseries_columns(setup, r);
    let mut out = String::with_capacity(320 * setup.drive.len());
    let names: Vec<&str> = columns.iter().map(|c| c.name).collect();
    out.push_str(&names.join(","));
    out.push('\n');
    for_each_row(setup, r, |row| {
        for (k, c) in columns.iter().enumerate() {
            if k > 0 {
                out.push(',');
            }
            let _ = write!(out, "{}", (c.get)(row).unwrap_or(Cell::Maybe(None)));
        }
        out.push('\n');
    });
    out
}

/// One written time series.
#[derive(Clone, Debug)]
pub struct TimeSeriesFile {
    /// Strategy.
    pub strategy: Strategy,
    /// The file.
    pub path: std::path::PathBuf,
    /// Its text.
    pub csv: String,
}

/// Writes `summary.json` and `timeseries_<NAME>.csv` per strategy into `dir`; returns the
/// time series written.
pub fn write_all(
    dir: &Path,
    setup: &Setup,
    study: &Study,
    summary: &Summary,
) -> Result<Vec<TimeSeriesFile>> {
    let mut files = Vec::with_capacity(study.results.len());
    for r in &study.results {
        let path = dir.join(format!("timeseries_{}.csv", r.name()));
        let csv = timeseries_csv(setup, r);
        write_atomic(&path, csv.as_bytes())?;
        files.push(TimeSeriesFile {
            strategy: r.strategy,
            path,
            csv,
        });
    }
    write_atomic(&dir.join("summary.json"), summary.to_json().as_bytes())?;
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;
    use crate::study::{Detail, Run, StrategyResult};
    use emsopt_core::case1::opti::Opti1Detail;
    use emsopt_core::case1::simulate::simulate_single;
    use emsopt_core::case1::single::Single;
    use emsopt_core::case1::Bl1Voltage;
    use emsopt_core::case2::opti::Opti2Detail;

    #[test]
    fn only_a_converged_optimum_prices_stored_energy() {
        let setup = Scenario::default()
            .build("d", std::path::Path::new("."))
            .unwrap();
        let net = Single::new(&setup.drive, &setup.battery);
        let mut bl1 = Bl1Voltage { setpoint_v: 14.3 };
        let run = simulate_single(net, &mut bl1, 0.8, false).unwrap();
        let r = |strategy: Strategy, s: Option<f64>, converged: Option<bool>| StrategyResult {
            strategy,
            run: Run::Single(run.clone()),
            solve_time_ms: 0.0,
            detail: match (s, converged) {
                (Some(s1), Some(converged)) if strategy == Strategy::OPTI1 => {
                    Detail::Opti1(Opti1Detail {
                        lambda1_j: 0.0,
                        s1,
                        iterations: 1,
                        other_side: (!converged).then_some((s1, 0.0, 0.0)),
                    })
                }
                (Some(s1), Some(converged)) => Detail::Opti2(Opti2Detail {
                    lambda1_j: 0.0,
                    s1,
                    iterations: 1,
                    converged,
                    s2_end: f64::NAN,
                }),
                _ => Detail::None,
            },
        };
        let study = Study {
            results: vec![
                r(Strategy::OPTI1, Some(3.3), Some(true)),
                r(Strategy::BL2, None, None),
                r(Strategy::OPTI2, Some(9.9), Some(false)),
            ],
            failures: Vec::new(),
        };
        assert_eq!(correction_price(&study, Case::Single).0, 3.3);
        assert_eq!(
            correction_price(&study, Case::Dual).0,
            3.3,
            "the unconverged OPTI2 must not price case 2"
        );
        let study = Study {
            results: vec![
                r(Strategy::BL2, None, None),
                r(Strategy::OPTI2, Some(3.5), Some(true)),
            ],
            failures: Vec::new(),
        };
        assert_eq!(correction_price(&study, Case::Dual).0, 3.5);
        let study = Study {
            results: vec![r(Strategy::BL1, None, None)],
            failures: Vec::new(),
        };
        let (s, why) = correction_price(&study, Case::Single);
        assert!(s > 1.0 && why.contains("baseline"));
    }
}
