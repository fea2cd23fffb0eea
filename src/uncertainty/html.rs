//! The report a person reads: the charts of a budget evaluation (contributions, Monte Carlo
//! histogram, XY scatter with the coverage regions and the tolerance zone, the adaptive
//! procedure's convergence) and one self-contained HTML file holding them with the budget
//! tables, the validation, the conformity decision and the provenance
//! (spec/budget-evidence.md, "Report a person reads").

use super::montecarlo::Samples;
use super::plot::{escape, Chart, Mark};
use super::report::{
    AdaptiveRecord, BudgetEvaluation, MethodResult, ESTIMATOR_NOTE, TABLE1_MM,
    WELCH_SATTERTHWAITE_NOTE,
};
use super::vision::{Budget, CalibrationMethod, OUTPUTS};
use crate::uncertainty::gum::BudgetRow;
use std::fmt::Write as _;

const BLUE: &str = "#3b6ea5";
const ORANGE: &str = "#d08a2e";
const RED: &str = "#b22222";
const GREEN: &str = "#2e8b57";

/// The name of a calibration method in headings.
pub fn method_name(c: CalibrationMethod) -> &'static str {
    match c {
        CalibrationMethod::Direct => "direct camera-TCP calibration (eq. 5)",
        CalibrationMethod::Conventional => "conventional hand-eye calibration (eq. 4)",
    }
}

/// Histogram (probability density) of the radial hole error |e| and of the Table 1 quantity
/// |e + τ|, with the paper's Table 1 distances and the coverage circle's radius marked.
pub fn histogram_chart(m: &MethodResult, id: &str) -> String {
    let he = &m.radial.histogram;
    let hv = &m.verified_radial.histogram;
    let end = |h: &crate::uncertainty::summary::Histogram| h.low + h.width * h.counts.len() as f64;
    let xmax = end(he).max(end(hv)).max(0.16);
    let n = m.radial.trials.max(1) as f64;
    let dens = |c: u64, w: f64| if w > 0.0 { c as f64 / (n * w) } else { 0.0 };
    let ymax = he
        .counts
        .iter()
        .map(|c| dens(*c, he.width))
        .chain(hv.counts.iter().map(|c| dens(*c, hv.width)))
        .fold(0.0, f64::max)
        .max(1e-12)
        * 1.08;
    let mut c = Chart::new(
        id,
        760.0,
        380.0,
        (0.0, xmax),
        (0.0, ymax),
        false,
        "radial error / mm",
        "probability density / (1/mm)",
        &format!(
            "Monte Carlo distribution of the radial error, {}",
            method_name(m.calibration)
        ),
    );
    for (h, colour) in [(he, BLUE), (hv, ORANGE)] {
        let mut pts = vec![[h.low, 0.0]];
        for (i, k) in h.counts.iter().enumerate() {
            let x0 = h.low + h.width * i as f64;
            let y = dens(*k, h.width);
            pts.push([x0, y]);
            pts.push([x0 + h.width, y]);
        }
        pts.push([end(h), 0.0]);
        c.line(&pts, colour, 1.8, false);
    }
    for d in TABLE1_MM {
        c.line(&[[d, 0.0], [d, ymax * 0.85]], RED, 1.2, true);
    }
    let r = m.xy.circle_radius;
    c.line(&[[r, 0.0], [r, ymax]], "black", 1.2, true);
    c.legend("|e|, drilled hole (mm)", BLUE, Mark::Line { dashed: false });
    c.legend(
        "|e + τ|, with the tracker (Table 1 quantity)",
        ORANGE,
        Mark::Line { dashed: false },
    );
    c.legend(
        "Table 1 distances (paper, 6 holes)",
        RED,
        Mark::Line { dashed: true },
    );
    c.legend(
        &format!(
            "{:.0} % circle radius of e: {:.4} mm",
            100.0 * m.xy.ellipse.p,
            r
        ),
        "black",
        Mark::Line { dashed: true },
    );
    c.finish()
}

/// XY scatter of (a subsample of) the Monte Carlo hole errors with the coverage ellipse, the
/// coverage circle about the nominal position and the tolerance circle, equal scales.
pub fn scatter_chart(m: &MethodResult, samples: &Samples, offset: usize, id: &str) -> String {
    let xy = &m.xy;
    let tol = m.conformity.tolerance_radius_mm;
    let lim = (tol.max(xy.circle_radius).max(xy.ellipse.semi_axes[0]) * 1.1).max(1e-9);
    let shown = samples.trials().min(3000);
    let mut c = Chart::new(
        id,
        0.0,
        0.0,
        (-lim, lim),
        (-lim, lim),
        false,
        "hole error e_x / mm",
        "hole error e_y / mm",
        &format!("XY hole error, {}", method_name(m.calibration)),
    )
    .legend_below(4)
    .square(460.0);
    if samples.outputs > offset + 1 && shown > 0 {
        let step = (samples.trials() / shown).max(1);
        let pts: Vec<[f64; 2]> = (0..samples.trials())
            .step_by(step)
            .map(|t| {
                [
                    samples.values[t * samples.outputs + offset],
                    samples.values[t * samples.outputs + offset + 1],
                ]
            })
            .collect();
        c.dots(&pts, BLUE, 1.3, 0.45);
    }
    let circle = |r: f64| -> Vec<[f64; 2]> {
        (0..=180)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 180.0;
                [r * t.cos(), r * t.sin()]
            })
            .collect()
    };
    let mut outline = xy.ellipse.outline(180);
    if let Some(p) = outline.first().copied() {
        outline.push(p);
    }
    c.line(&outline, RED, 2.0, false);
    c.line(&circle(xy.circle_radius), "black", 1.5, true);
    c.line(&circle(tol), GREEN, 2.0, false);
    c.line(
        &[[-lim * 0.04, 0.0], [lim * 0.04, 0.0]],
        "black",
        1.0,
        false,
    );
    c.line(
        &[[0.0, -lim * 0.04], [0.0, lim * 0.04]],
        "black",
        1.0,
        false,
    );
    c.legend(
        &format!(
            "Monte Carlo trials ({} of {} shown)",
            shown.min(samples.trials()),
            samples.trials()
        ),
        BLUE,
        Mark::Dot,
    );
    c.legend(
        &format!(
            "{:.0} % coverage ellipse (JCGM 102), semi-axes {:.4} / {:.4} mm",
            100.0 * xy.ellipse.p,
            xy.ellipse.semi_axes[0],
            xy.ellipse.semi_axes[1]
        ),
        RED,
        Mark::Line { dashed: false },
    );
    c.legend(
        &format!(
            "{:.0} % circle about the nominal position, r = {:.4} mm",
            100.0 * xy.ellipse.p,
            xy.circle_radius
        ),
        "black",
        Mark::Line { dashed: true },
    );
    c.legend(
        &format!("tolerance zone, true-position radius {tol} mm"),
        GREEN,
        Mark::Line { dashed: false },
    );
    c.finish()
}

/// Horizontal bars of the contributions |c_i| u(x_i) to e_x and e_y (µm), inputs sorted by
/// their larger share of u_c², those below 0.1 % of both summed into one bar.
pub fn contributions_chart(m: &MethodResult, id: &str) -> String {
    let mut rows: Vec<(&BudgetRow, &BudgetRow)> = m.budget_x.iter().zip(&m.budget_y).collect();
    rows.sort_by(|a, b| {
        let sa = a.0.share.max(a.1.share);
        let sb = b.0.share.max(b.1.share);
        sb.total_cmp(&sa)
    });
    let (big, small): (Vec<_>, Vec<_>) = rows
        .into_iter()
        .partition(|(x, y)| x.share.max(y.share) >= 1e-3);
    let mut bars: Vec<(String, f64, f64, f64, f64)> = big
        .iter()
        .map(|(x, y)| {
            (
                x.quantity.clone(),
                1e3 * x.contribution,
                1e3 * y.contribution,
                x.share,
                y.share,
            )
        })
        .collect();
    if !small.is_empty() {
        let rss = |f: &dyn Fn(&(&BudgetRow, &BudgetRow)) -> f64| {
            small.iter().map(|r| f(r).powi(2)).sum::<f64>().sqrt()
        };
        bars.push((
            format!("{} others (root sum of squares)", small.len()),
            1e3 * rss(&|r| r.0.contribution),
            1e3 * rss(&|r| r.1.contribution),
            small.iter().map(|r| r.0.share).sum(),
            small.iter().map(|r| r.1.share).sum(),
        ));
    }
    let n = bars.len();
    let vmax = bars
        .iter()
        .map(|b| b.1.max(b.2))
        .fold(0.0, f64::max)
        .max(1e-9);
    let labels: Vec<(f64, String)> = bars
        .iter()
        .enumerate()
        .map(|(k, b)| ((n - k) as f64, b.0.clone()))
        .collect();
    let mut c = Chart::new(
        id,
        820.0,
        80.0 + 24.0 * n as f64,
        (0.0, vmax * 1.3),
        (0.4, n as f64 + 0.6),
        false,
        "contribution |c_i| u(x_i) / µm (label: share of u_c²)",
        "",
        &format!(
            "Contributions to the hole error, {}",
            method_name(m.calibration)
        ),
    )
    .with_y_categories(labels)
    .legend_below(2);
    for (k, b) in bars.iter().enumerate() {
        let y = (n - k) as f64;
        for (v, share, y0, colour) in [(b.1, b.3, y + 0.2, BLUE), (b.2, b.4, y - 0.2, ORANGE)] {
            if share >= 5e-4 {
                c.rect(0.0, y0 - 0.18, v, y0 + 0.18, colour);
                c.text(
                    v + vmax * 0.01,
                    y0,
                    &format!("{:.1} %", 100.0 * share),
                    colour,
                );
            }
        }
    }
    c.legend(
        &format!("e_x (u_c = {:.4} mm)", m.guf.standard_uncertainty[0]),
        BLUE,
        Mark::Square,
    );
    c.legend(
        &format!("e_y (u_c = {:.4} mm)", m.guf.standard_uncertainty[1]),
        ORANGE,
        Mark::Square,
    );
    c.finish()
}

/// The adaptive procedure's convergence: twice the standard deviations of the block
/// statistics against the numerical tolerance δ (log scale), per block.
pub fn convergence_chart(a: &AdaptiveRecord, id: &str) -> String {
    type Series = (
        &'static str,
        &'static str,
        fn(&crate::uncertainty::montecarlo::StabilityCheck) -> f64,
    );
    let series: [Series; 5] = [
        ("δ, numerical tolerance", "black", |o| o.tolerance),
        ("2 s of the estimate", BLUE, |o| o.two_s_estimate),
        ("2 s of u", ORANGE, |o| o.two_s_uncertainty),
        ("2 s of the interval's low end", GREEN, |o| o.two_s_low),
        ("2 s of the interval's high end", RED, |o| o.two_s_high),
    ];
    let mut vals = Vec::new();
    for st in &a.history {
        if let Some(o) = st.outputs.first() {
            for (_, _, f) in &series {
                vals.push(f(o));
            }
        }
    }
    let pos: Vec<f64> = vals
        .into_iter()
        .filter(|v| *v > 0.0 && v.is_finite())
        .collect();
    let (lo, hi) = pos
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
    let (lo, hi) = if lo.is_finite() && hi > 0.0 {
        (
            10f64.powf(lo.log10().floor()),
            10f64.powf(hi.log10().ceil()),
        )
    } else {
        (1e-6, 1.0)
    };
    let n = a.history.iter().map(|st| st.blocks).max().unwrap_or(1) as f64;
    let mut c = Chart::new(
        id,
        760.0,
        380.0,
        (0.0, n + 1.0),
        (lo, if hi > lo { hi } else { lo * 10.0 }),
        true,
        &format!("block h (of {} trials each)", a.block_size),
        &format!("{} statistic / mm (log scale)", OUTPUTS[0]),
        "Adaptive Monte Carlo procedure (JCGM 101 7.9)",
    )
    .integer_x();
    for (name, colour, f) in &series {
        let pts: Vec<[f64; 2]> = a
            .history
            .iter()
            .filter_map(|st| st.outputs.first().map(|o| [st.blocks as f64, f(o)]))
            .collect();
        c.line(&pts, colour, 1.6, *name == series[0].0);
        c.dots(&pts, colour, 3.0, 1.0);
        c.legend(
            name,
            colour,
            Mark::Line {
                dashed: *name == series[0].0,
            },
        );
    }
    c.finish()
}

const CSS: &str = "body{font-family:'DejaVu Sans',Arial,sans-serif;max-width:1100px;margin:24px auto;padding:0 16px;color:#222;line-height:1.4}
h1{font-size:1.6em;border-bottom:2px solid #3b6ea5;padding-bottom:4px}h2{font-size:1.25em;margin-top:1.6em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:8px 0;font-size:0.9em}th,td{border:1px solid #bbb;padding:3px 7px;text-align:left;vertical-align:top}
th{background:#eef2f7}td.n{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
.ok{background:#e3f4e8;border:2px solid #2e8b57;padding:10px 14px}.bad{background:#fbe5e5;border:2px solid #b22222;padding:10px 14px}
figure{margin:16px 0}figcaption{font-size:0.9em;color:#444}svg{max-width:100%;height:auto}code{font-size:0.9em}.small{font-size:0.85em;color:#444}";

fn fmt_p(p: f64) -> String {
    format!("{p:.6}")
}

fn table_budget(s: &mut String, rows: &[BudgetRow]) {
    s.push_str("<table><tr><th>input</th><th>unit</th><th>estimate</th><th>u(x)</th><th>distribution</th><th>c</th><th>|c| u / mm</th><th>share of u²</th></tr>\n");
    for r in rows {
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td><td class=n>{:.4e}</td><td class=n>{:.3e}</td><td>{}</td><td class=n>{:.3e}</td><td class=n>{:.3e}</td><td class=n>{:.1} %</td></tr>",
            escape(&r.quantity),
            escape(&r.unit),
            r.estimate,
            r.standard_uncertainty,
            escape(&r.distribution),
            r.sensitivity,
            r.contribution,
            100.0 * r.share
        );
    }
    s.push_str("</table>\n");
}

/// The self-contained HTML report (inline CSS and SVG, no external resource).
//= spec/budget-evidence.md#report-a-person-reads
//# The report directory MUST hold one self-contained HTML file (no external resource) with the
//# provenance (budget SHA-256, seed, trials, software version), the conformity decision, the
//# validation of the GUF by Monte Carlo, the budget tables and the charts.
pub fn html_report(e: &BudgetEvaluation, samples: &Samples, budget: &Budget) -> String {
    let mut s = String::new();
    let p = e.primary.guf.coverage;
    let _ = writeln!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>Uncertainty report: {}</title><style>{CSS}</style></head><body>",
        escape(&e.title)
    );
    let _ = writeln!(s, "<h1>Uncertainty report: {}</h1>", escape(&e.title));
    // Provenance.
    s.push_str("<h2>Provenance</h2><table>\n");
    let mut prov = vec![
        ("budget file", format!("<code>{}</code>", escape(&e.budget_path))),
        ("budget SHA-256", format!("<code>{}</code>", e.budget_sha256)),
        ("seed", e.seed.to_string()),
        ("Monte Carlo trials per calibration method", e.trials.to_string()),
        ("software", escape(&e.software)),
        (
            "model",
            format!(
                "{:?} mode, {} iterations, coverage probability {p}; spec/uncertainty.md, engine spec/montecarlo.md (JCGM 100, 101, 102), conformity JCGM 106",
                budget.model.mode, budget.model.iterations
            ),
        ),
    ];
    if let Some(a) = &e.adaptive {
        prov.push((
            "adaptive procedure",
            format!(
                "n_dig = {}, {} blocks of {} trials, {}",
                a.significant_digits,
                a.blocks,
                a.block_size,
                if a.converged {
                    "stabilised"
                } else {
                    "NOT stabilised (trial ceiling)"
                }
            ),
        ));
    }
    for (k, v) in prov {
        let _ = writeln!(s, "<tr><th>{k}</th><td>{v}</td></tr>");
    }
    s.push_str("</table>\n");
    // Decision.
    let c = &e.primary.conformity;
    let _ = writeln!(
        s,
        "<h2>Conformity decision (JCGM 106)</h2><div class=\"{}\"><b>{}</b>: with the budget's {}, the probability that the drilled hole lies within the true-position tolerance zone of radius {} mm is p<sub>c</sub> = {} from the Monte Carlo trials ({}) and p<sub>c</sub> = {} from the GUF normal approximation (1 &minus; p<sub>c</sub> = {:.2e}). Decision rule: the position conforms when 1 &minus; p<sub>c</sub> (Monte Carlo) is at most the specific consumer's risk, here {}.<br>",
        if c.conforms { "ok" } else { "bad" },
        if c.conforms { "CONFORMS" } else { "DOES NOT CONFORM" },
        method_name(e.primary.calibration),
        c.tolerance_radius_mm,
        fmt_p(c.probability_mc),
        escape(&c.mc_nonconformity_text()),
        fmt_p(c.probability_guf),
        c.nonconformity_guf,
        c.consumer_risk
    );
    match c.acceptance_radius_mm {
        Some(a) => {
            let _ = writeln!(
                s,
                "Inspection of a drilled hole (standard uncertainty {:.4} / {:.4} mm per axis, the verification part of the budget): accept a hole measured within <b>{a:.4} mm</b> of its nominal position (guard band {:.4} mm) for a specific consumer's risk of at most {}.</div>",
                c.inspection_u_mm[0],
                c.inspection_u_mm[1],
                c.guard_band_mm.unwrap_or(0.0),
                c.consumer_risk
            );
        }
        None => {
            let _ = writeln!(
                s,
                "No acceptance limit: the inspection uncertainty is too large for this risk.</div>"
            );
        }
    }
    // Summary of both methods.
    let (d, cv) = if e.primary.calibration == CalibrationMethod::Direct {
        (&e.primary, &e.alternative)
    } else {
        (&e.alternative, &e.primary)
    };
    s.push_str("<h2>Prediction of both calibration methods (same trials)</h2><table><tr><th></th><th>direct (eq. 5)</th><th>conventional (eq. 4)</th></tr>\n");
    let row = |s: &mut String, name: &str, f: &dyn Fn(&MethodResult) -> String| {
        let _ = writeln!(
            s,
            "<tr><th>{name}</th><td class=n>{}</td><td class=n>{}</td></tr>",
            f(d),
            f(cv)
        );
    };
    row(&mut s, "u(e_x), u(e_y) / mm, Monte Carlo", &|m| {
        format!(
            "{:.4}, {:.4}",
            m.outputs[0].standard_uncertainty, m.outputs[1].standard_uncertainty
        )
    });
    row(&mut s, "u_c(e_x), u_c(e_y) / mm, GUF", &|m| {
        format!(
            "{:.4}, {:.4}",
            m.guf.standard_uncertainty[0], m.guf.standard_uncertainty[1]
        )
    });
    row(&mut s, "mean radial error / mm", &|m| {
        format!("{:.4}", m.radial.estimate)
    });
    row(
        &mut s,
        &format!("{:.0} % coverage circle radius / mm", 100.0 * p),
        &|m| format!("{:.4}", m.xy.circle_radius),
    );
    row(&mut s, "p<sub>c</sub>, Monte Carlo / GUF", &|m| {
        format!(
            "{} / {}",
            fmt_p(m.conformity.probability_mc),
            fmt_p(m.conformity.probability_guf)
        )
    });
    row(&mut s, "inspection acceptance radius / mm", &|m| {
        m.conformity
            .acceptance_radius_mm
            .map_or("none".into(), |a| format!("{a:.4}"))
    });
    row(
        &mut s,
        "predicted Table 1 distance |e + τ|, mean / mm",
        &|m| format!("{:.4}", m.verified_radial.estimate),
    );
    row(
        &mut s,
        &format!(
            "predicted Table 1 distance, {:.0} % interval / mm",
            100.0 * p
        ),
        &|m| {
            format!(
                "[{:.4}, {:.4}]",
                m.verified_radial.symmetric.low, m.verified_radial.symmetric.high
            )
        },
    );
    s.push_str("</table>\n");
    let pct: Vec<String> = TABLE1_MM
        .iter()
        .zip(&d.table1_percentiles)
        .map(|(x, q)| format!("{x:.3} mm at {:.1} %", 100.0 * q))
        .collect();
    let _ = writeln!(
        s,
        "<p>Paper, Table 1 (laser tracker): 0.084, 0.077, 0.079, 0.108, 0.115, 0.141 mm. As percentiles of the direct-calibration prediction of |e + τ|: {}.</p>",
        pct.join("; ")
    );
    // Validation.
    s.push_str("<h2>Validation of the GUF by Monte Carlo (JCGM 101 clause 8)</h2><table><tr><th>method</th><th>output</th><th>GUF y ± U / mm</th><th>Monte Carlo symmetric interval / mm</th><th>d_low / mm</th><th>d_high / mm</th><th>δ / mm</th><th>result</th></tr>\n");
    for m in [&e.primary, &e.alternative] {
        for (i, v) in m.validation.iter().enumerate() {
            let g = m.guf.interval(i);
            let o = &m.outputs[i].symmetric;
            let _ = writeln!(
                s,
                "<tr><td>{}</td><td>{}</td><td class=n>[{:+.5}, {:+.5}]</td><td class=n>[{:+.5}, {:+.5}]</td><td class=n>{:.1e}</td><td class=n>{:.1e}</td><td class=n>{:.1e}</td><td>{}</td></tr>",
                method_name(m.calibration),
                OUTPUTS[i],
                g.low,
                g.high,
                o.low,
                o.high,
                v.d_low,
                v.d_high,
                v.tolerance,
                if v.validated { "validated" } else { "<b>not validated</b>" }
            );
        }
    }
    s.push_str("</table>\n");
    // Charts.
    s.push_str("<h2>Charts</h2>\n");
    let figs = [
        (contributions_chart(&e.primary, "contrib"), "Contributions |c_i| u(x_i) of each input to e_x and e_y (GUF sensitivities), with each input's share of u_c²."),
        (histogram_chart(&e.primary, "hist"), "Monte Carlo histogram of the radial hole error and of the Table 1 quantity, with the paper's six distances."),
        (scatter_chart(&e.primary, samples, 0, "xy1"), "Monte Carlo hole errors of the budget's calibration method, with the coverage ellipse, the coverage circle about the nominal position and the tolerance zone (equal scales)."),
        (scatter_chart(&e.alternative, samples, 4, "xy2"), "The same trials under the other calibration method."),
    ];
    for (svg, cap) in figs {
        let _ = writeln!(
            s,
            "<figure>{svg}<figcaption>{}</figcaption></figure>",
            escape(cap)
        );
    }
    if let Some(a) = &e.adaptive {
        let _ = writeln!(
            s,
            "<figure>{}<figcaption>The adaptive procedure stops when every 2 s is below δ.</figcaption></figure>",
            convergence_chart(a, "conv")
        );
    }
    // Budget tables.
    for m in [&e.primary, &e.alternative] {
        let _ = writeln!(s, "<h2>GUM budget: {}</h2>", method_name(m.calibration));
        for (i, rows) in [&m.budget_x, &m.budget_y].iter().enumerate() {
            let nu = m.guf.effective_dof[i];
            let _ = writeln!(
                s,
                "<h3>{}</h3><p>u_c = {:.6} mm, ν_eff = {}, k = {:.3}, U({:.0} %) = {:.6} mm; Monte Carlo u = {:.6} mm.</p>",
                OUTPUTS[i],
                m.guf.standard_uncertainty[i],
                if nu.is_finite() { format!("{nu:.1}") } else { "∞".into() },
                m.guf.coverage_factor[i],
                100.0 * p,
                m.guf.expanded_uncertainty[i],
                m.outputs[i].standard_uncertainty
            );
            table_budget(&mut s, rows);
        }
    }
    // Inputs and notes.
    s.push_str("<h2>Inputs and their sources</h2><table><tr><th>input</th><th>unit</th><th>distribution</th><th>source</th></tr>\n");
    for i in &budget.inputs {
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td class=small>{}</td></tr>",
            escape(&i.name),
            escape(&i.unit),
            escape(&format!("{:?}", i.distribution)),
            escape(&i.source)
        );
    }
    s.push_str("</table>\n");
    let corr: Vec<String> = budget
        .correlations
        .iter()
        .map(|c| format!("r({}, {}) = {}", c.a, c.b, c.r))
        .collect();
    let _ =
        writeln!(
        s,
        "<h2>Notes</h2><ul><li>Correlations: {}.</li><li>{}.</li><li>{}.</li></ul>\n</body></html>",
        escape(&if corr.is_empty() { "none".to_string() } else { corr.join(", ") }),
        escape(ESTIMATOR_NOTE),
        escape(WELCH_SATTERTHWAITE_NOTE)
    );
    s
}
