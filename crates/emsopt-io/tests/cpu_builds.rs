//! Both builds of the hot loops (`emsopt_core::cpu`: baseline SSE2 and, where the processor
//! has it, AVX2) give every strategy's run bit for bit, with and without the alternator
//! rate limit (then DP1 is `dp_rate`'s). One test in its own binary: the
//! switch between the builds is process-wide.

use emsopt_core::strategy::Strategy;
use emsopt_io::scenario::{Scenario, Setup};
use std::path::Path;

/// The default scenario on the first 300 s of its cycle (eSC bursts included), every
/// strategy it runs (DP1 over SOC × the polarisation; DP2 does not carry it), DP on a coarse
/// grid (a debug build runs it in seconds).
fn setup() -> Setup {
    let mut sc = Scenario::default();
    sc.strategies.run = Strategy::ALL
        .into_iter()
        .filter(|&s| s != Strategy::DP2)
        .collect();
    sc.strategies.dp_polarised.soc_points = 11;
    sc.strategies.dp_polarised.polarisation_points = 4;
    sc.strategies.dp_polarised.control_points = 9;
    short(sc)
}

/// The default scenario with the battery's polarisation off, every strategy: DP1 over SOC
/// and DP2, whose searches have both builds, on coarse grids.
fn unpolarised_setup() -> Setup {
    let mut sc = Scenario::default();
    sc.battery.polarisation.enabled = false;
    sc.strategies.run = Strategy::ALL.to_vec();
    sc.strategies.dp.soc_points = 101;
    sc.strategies.dp.control_points = 31;
    sc.strategies.dp2.soc_points = 11;
    sc.strategies.dp2.u_c_points = 11;
    sc.strategies.dp2.alt_points = 9;
    sc.strategies.dp2.dc_points = 5;
    short(sc)
}

/// The unpolarised scenario with an alternator rate limit: DP1 then runs over SOC ×
/// current (`emsopt_core::dp_rate`), every strategy keeps the limit.
fn rate_limited_setup() -> Setup {
    let mut sc = Scenario::default();
    sc.battery.polarisation.enabled = false;
    // DP2 does not model the limit (the study refuses it).
    sc.strategies.run = Strategy::ALL
        .into_iter()
        .filter(|&s| s != Strategy::DP2)
        .collect();
    sc.alternator.current_rate_limit_a_per_s = Some(10.0);
    sc.strategies.dp_rate.soc_points = 41;
    sc.strategies.dp_rate.current_points = 21;
    short(sc)
}

/// `sc` on the first 300 s of its cycle (eSC bursts included).
fn short(sc: Scenario) -> Setup {
    let mut s = sc.build("cpu builds", Path::new(".")).unwrap();
    s.cycle.time_s.truncate(301);
    s.cycle.speed_mps.truncate(301);
    let loads = &s.scenario.loads;
    let aux = emsopt_core::drive::LoadProfile::ConstantPower(loads.aux.power_w.unwrap());
    let esc = emsopt_core::drive::LoadProfile::Generator(loads.esc.generator.generator());
    s.drive = emsopt_core::drive::Drive::new(&s.powertrain, &s.cycle, &aux, &esc).unwrap();
    assert!(s.drive.steps.iter().any(|st| st.p_esc_w > 0.0));
    s
}

/// Every result's figures and per-step history, as text: `{:?}` prints each float's
/// shortest round-trip form, so equal text is equal bits.
fn run(s: &Setup, baseline: bool) -> Vec<String> {
    emsopt_core::cpu::set_baseline_only(baseline);
    let study = emsopt_io::study::run(s).unwrap();
    assert!(study.failures.is_empty(), "{:?}", study.failures);
    assert_eq!(study.results.len(), s.scenario.strategies.run.len());
    study
        .results
        .iter()
        .map(|r| {
            let mut r = r.clone();
            r.solve_time_ms = 0.0;
            format!("{r:?}")
        })
        .collect()
}

#[test]
fn baseline_and_avx2_builds_give_the_same_bits() {
    #[cfg(target_arch = "x86_64")]
    assert_eq!(
        {
            emsopt_core::cpu::set_baseline_only(false);
            emsopt_core::cpu::avx2()
        },
        std::is_x86_feature_detected!("avx2"),
        "the AVX2 build runs exactly where the processor has AVX2"
    );
    if !emsopt_core::cpu::avx2() {
        println!("this processor has no AVX2: only the baseline build runs here");
    }
    for s in [setup(), unpolarised_setup(), rate_limited_setup()] {
        compare(&s);
    }
}

fn compare(s: &Setup) {
    let avx2 = run(s, false);
    let baseline = run(s, true);
    assert!(
        !emsopt_core::cpu::avx2(),
        "the switch turns the AVX2 build off"
    );
    emsopt_core::cpu::set_baseline_only(false);
    for (a, b) in avx2.iter().zip(&baseline) {
        assert!(
            a == b,
            "the builds differ:\n{}\n{}",
            &a[..a.len().min(400)],
            &b[..b.len().min(400)]
        );
    }
}
