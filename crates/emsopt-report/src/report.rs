//! `report.html`: one self-contained page (inline SVG, the font embedded, no network) with
//! the scenario, Tables 1 and 2, the figures, and where every part of the data comes from.

use crate::error::Result;
use crate::figure::Figure;
use base64::Engine;
use emsopt_core::strategy::Case;
use emsopt_io::output::{StrategySummary, Summary};
use std::fmt::Write;

/// Escapes text for HTML.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            _ => o.push(c),
        }
    }
    o
}

fn num(v: Option<f64>, p: usize) -> String {
    v.map_or("–".into(), |v| format!("{v:.p$}"))
}

const TABLE_NAMES: [&str; 2] = [
    "Table 1 — case study 1: battery only",
    "Table 2 — case study 2: battery and supercapacitor behind a one-way DC/DC",
];

fn table(out: &mut String, case: Case, rows: &[&StrategySummary]) {
    let two = case.has_supercap();
    let _ = writeln!(
        out,
        "<h3>{}</h3>\n<table>\n<tr>",
        TABLE_NAMES[usize::from(case.number()) - 1]
    );
    let mut head = vec![
        "strategy",
        "fuel [g]",
        "fuel [L/100 km]",
        "saving [%]",
        "ΔSOC<sub>bat</sub> [%]",
    ];
    if two {
        head.extend([
            "ΔSOC<sub>sc</sub> [%]",
            "ΔU<sub>c</sub> [V]",
            "at U<sub>c</sub> limits [s]",
        ]);
    }
    head.extend([
        "corrected fuel [g]",
        "corrected saving [%]",
        "s [–]",
        "converged",
        "to DP [%]",
        "solve [ms]",
    ]);
    for h in head {
        let _ = write!(out, "<th>{h}</th>");
    }
    out.push_str("</tr>\n");
    for r in rows {
        let _ = write!(
            out,
            "<tr><td>{}</td><td>{:.3}</td><td>{:.3}</td><td>{}</td><td>{:+.3}</td>",
            escape(r.strategy.name()),
            r.fuel_g,
            r.fuel_l_per_100km,
            num(r.saving_pct, 3),
            r.delta_soc_pct
        );
        if two {
            let _ = write!(
                out,
                "<td>{}</td><td>{}</td><td>{}</td>",
                num(r.delta_soc_sc_pct, 3),
                num(r.delta_u_c_v, 4),
                num(r.time_at_supercap_limits_s, 0)
            );
        }
        let conv = r.converged.map_or("–", |c| if c { "yes" } else { "NO" });
        let _ = writeln!(
            out,
            "<td>{:.3}</td><td>{}</td><td>{}</td><td>{conv}</td><td>{}</td><td>{:.1}</td></tr>",
            r.fuel_corrected_g,
            num(r.corrected_saving_pct, 3),
            num(r.s, 4),
            num(r.gap_to_dp_pct, 4),
            r.solve_time_ms
        );
    }
    out.push_str("</table>\n");
}

const STYLE: &str = "body{font-family:'emsopt-sans',sans-serif;max-width:1240px;margin:2em auto;padding:0 1em;color:#222}\
svg text{font-family:'emsopt-sans',sans-serif}\
table{border-collapse:collapse;margin:.5em 0 1.5em}th,td{border:1px solid #ccc;padding:.3em .6em;text-align:right}\
th{background:#f3f3f3}td:first-child{text-align:left;font-weight:bold}\
li.assumed{color:#8a4b00}figure{margin:1.5em 0}figcaption{color:#555;font-size:.9em}\
svg{max-width:100%;height:auto}pre{background:#f7f7f7;padding:1em;overflow-x:auto;font-size:.85em}\
.warn{color:#a00;font-weight:bold}";

/// The report page. `scenario_toml`: the resolved scenario; `figures`: `(figure, svg)`.
pub fn report_html(
    summary: &Summary,
    scenario_toml: &str,
    figures: &[(Figure, String)],
) -> Result<String> {
    let font = base64::engine::general_purpose::STANDARD.encode(crate::font::DEJAVU_SANS);
    let mut o = String::with_capacity(
        200_000 + font.len() + figures.iter().map(|f| f.1.len()).sum::<usize>(),
    );
    let title = format!("emsopt report: {} on {}", summary.scenario, summary.cycle);
    let _ = writeln!(
        o,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n\
         <style>@font-face{{font-family:'emsopt-sans';src:url(data:font/ttf;base64,{font}) format('truetype')}}{STYLE}</style></head><body>",
        escape(&title)
    );
    let _ = writeln!(
        o,
        "<h1>{}</h1>\n<p>{:.3} km in {:.0} s. Made by emsopt {}. Every figure is drawn from the \
         <code>timeseries_&lt;STRATEGY&gt;.csv</code> beside this page.</p>",
        escape(&title),
        summary.distance_km,
        summary.duration_s,
        env!("CARGO_PKG_VERSION")
    );
    o.push_str("<h2>Results</h2>\n");
    for case in Case::ALL {
        let rows: Vec<&StrategySummary> = summary
            .strategies
            .iter()
            .filter(|r| r.case == case)
            .collect();
        if !rows.is_empty() {
            table(&mut o, case, &rows);
        }
    }
    for r in summary
        .strategies
        .iter()
        .filter(|r| r.converged == Some(false))
    {
        let _ = writeln!(
            o,
            "<p class=\"warn\">{} did not meet its shooting tolerances: the closest run found is shown.</p>",
            escape(r.strategy.name())
        );
    }
    let _ = writeln!(
        o,
        "<p><b>Corrected fuel.</b> {}</p>",
        escape(&summary.correction_method)
    );
    o.push_str("<h2>Where the data comes from</h2>\n<p>Public measured data unless marked <b>ASSUMED</b>: \
                no public data exists for those parts, they are documented, configurable models (docs/model.md).</p>\n<ul>\n");
    for p in &summary.provenance {
        let assumed = p.contains("ASSUMED") || p.contains("assumed");
        let _ = writeln!(
            o,
            "<li{}>{}</li>",
            if assumed { " class=\"assumed\"" } else { "" },
            escape(p)
        );
    }
    o.push_str("</ul>\n<h2>Figures</h2>\n");
    for (f, svg) in figures {
        let body = svg.find("<svg").map_or(svg.as_str(), |i| &svg[i..]);
        let _ = writeln!(
            o,
            "<figure id=\"{0}\">{body}<figcaption>{1} (<a href=\"{0}.svg\">{0}.svg</a>, <a href=\"{0}.png\">{0}.png</a>)</figcaption></figure>",
            escape(&f.name),
            escape(&f.title)
        );
    }
    let _ = writeln!(
        o,
        "<h2>Scenario</h2>\n<p>Resolved, every default written out: save it as a file and \
         <code>emsopt run FILE</code> reproduces this report.</p>\n<pre>{}</pre>\n</body></html>",
        escape(scenario_toml)
    );
    Ok(o)
}
