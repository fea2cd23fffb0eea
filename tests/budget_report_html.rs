//! The report a person reads (spec/budget-evidence.md, "Report a person reads"): the HTML file
//! is self-contained and carries the provenance, the decision, the validation, the tables and
//! the charts; every chart has axes with ticks, axis labels with units and a legend, and no
//! text of a chart lies outside its drawing.

use drillvision::uncertainty::montecarlo::MonteCarlo;
use drillvision::uncertainty::report::{
    contributions_svg, ellipse_svg, evaluate, histogram_svg, Trials,
};
use drillvision::uncertainty::vision::Budget;

const PAPER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/budgets/paper.toml");

fn attr(tag: &str, name: &str) -> Option<f64> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    let j = tag[i..].find('"')? + i;
    tag[i..j].parse().ok()
}

/// Every `<text>` of an SVG, as (x, y, anchor, font size, rotated, content).
fn texts(svg: &str) -> Vec<(f64, f64, String, f64, bool, String)> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find("<text ") {
        let tail = &rest[i..];
        let close = tail.find('>').unwrap();
        let tag = &tail[..close];
        let end = tail.find("</text>").unwrap();
        let content = tail[close + 1..end]
            .replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&amp;", "&")
            .replace("&quot;", "\"");
        let anchor = if tag.contains("text-anchor=\"middle\"") {
            "middle"
        } else if tag.contains("text-anchor=\"end\"") {
            "end"
        } else {
            "start"
        };
        out.push((
            attr(tag, "x").unwrap(),
            attr(tag, "y").unwrap(),
            anchor.to_string(),
            attr(tag, "font-size").unwrap_or(12.0),
            tag.contains("rotate("),
            content,
        ));
        rest = &tail[end..];
    }
    out
}

/// Checks one chart: size, axis labels with units, ticks, a legend, every text inside.
//= spec/budget-evidence.md#report-a-person-reads
//= type=test
//# Each chart MUST have axes with tick labels, axis labels with their units and a legend, and no
//# text of a chart may lie outside its drawing.
fn check_chart(svg: &str, name: &str, x_unit: &str) {
    let head = &svg[..svg.find('>').unwrap()];
    let (w, h) = (attr(head, "width").unwrap(), attr(head, "height").unwrap());
    let t = texts(svg);
    assert!(
        t.iter().any(|x| x.5.contains(x_unit)),
        "{name}: no axis label with `{x_unit}`"
    );
    let numeric = t
        .iter()
        .filter(|x| x.5.trim().parse::<f64>().is_ok())
        .count();
    assert!(numeric >= 4, "{name}: {numeric} tick labels");
    assert!(
        svg.matches("<line ").count() >= 8,
        "{name}: too few tick lines"
    );
    assert!(
        svg.contains("fill-opacity=\"0.9\""),
        "{name}: no legend box"
    );
    for (x, y, anchor, size, rotated, content) in &t {
        // 0.6 em per character over-estimates the width of DejaVu Sans / Arial text.
        let tw = 0.6 * size * content.chars().count() as f64;
        let (lo, hi) = match anchor.as_str() {
            "middle" => (x - tw / 2.0, x + tw / 2.0),
            "end" => (x - tw, *x),
            _ => (*x, x + tw),
        };
        if *rotated {
            assert!(
                y - tw / 2.0 >= 0.0 && y + tw / 2.0 <= h && *x >= size * 0.8,
                "{name}: rotated `{content}` cut off"
            );
        } else {
            assert!(
                lo >= 0.0 && hi <= w && *y >= size * 0.7 && *y <= h,
                "{name}: `{content}` at x {lo:.0}..{hi:.0}, y {y:.0} outside {w} x {h}"
            );
        }
    }
}

#[test]
fn html_report_is_self_contained_and_complete() {
    //= spec/budget-evidence.md#report-a-person-reads
    //= type=test
    //# The report directory MUST hold one self-contained HTML file (no external resource) with the
    //# provenance (budget SHA-256, seed, trials, software version), the conformity decision, the
    //# validation of the GUF by Monte Carlo, the budget tables and the charts.
    let (budget, bytes) = Budget::load(PAPER).unwrap();
    let mc = MonteCarlo::new(3).with_threads(2);
    let e = evaluate(&budget, PAPER, &bytes, &Trials::Fixed(20_000), &mc, &|_| {}).unwrap();
    let samples =
        drillvision::uncertainty::report::simulate_both(&budget, &mc, 0..20_000, &|_| {}).unwrap();
    let dir = tempfile::tempdir().unwrap();
    drillvision::uncertainty::report::write_report(dir.path(), &e, &samples, &budget).unwrap();
    let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    // The Markdown stays beside it.
    assert!(dir.path().join("report.md").exists());
    // Self-contained: the only URL is the SVG namespace; no script, link, image or import.
    let without_ns = html.replace("http://www.w3.org/2000/svg", "");
    for bad in [
        "http://", "https://", "<script", "<link", "<img", "@import", "src=",
    ] {
        assert!(!without_ns.contains(bad), "external resource `{bad}`");
    }
    // Provenance.
    let sha = drillvision::uncertainty::report::sha256_hex(&bytes);
    for want in [
        sha.as_str(),
        "<th>seed</th><td>3</td>",
        "<td>20000</td>",
        drillvision::SOFTWARE_VERSION,
        "CONFORMS",
        "Validation of the GUF by Monte Carlo",
        "GUM budget: direct camera-TCP calibration (eq. 5)",
        "GUM budget: conventional hand-eye calibration (eq. 4)",
        "robot_shift_x",
        "acceptance",
    ] {
        assert!(html.contains(want), "report.html lacks `{want}`");
    }
    assert_eq!(html.matches("<svg ").count(), 4, "four charts");
    assert!(
        html.matches("<tr>").count() > 4 * 37,
        "the four budget tables"
    );
    // Every SVG id of the page is unique (clip paths).
    let ids: Vec<&str> = html
        .match_indices("clipPath id=\"")
        .map(|(i, _)| &html[i + 14..i + 30])
        .collect();
    let mut u = ids.clone();
    u.sort();
    u.dedup();
    assert_eq!(u.len(), ids.len(), "clip path ids repeat: {ids:?}");
    // The charts, each on its own.
    check_chart(&histogram_svg(&e.primary), "histogram", "radial error / mm");
    check_chart(&ellipse_svg(&e.primary, &samples, 0), "scatter", "e_x / mm");
    check_chart(
        &ellipse_svg(&e.alternative, &samples, 4),
        "scatter 2",
        "e_y / mm",
    );
    check_chart(&contributions_svg(&e.primary), "contributions", "/ µm");
    // The adaptive procedure's convergence chart, and the HTML's fifth chart.
    let ea = evaluate(&budget, PAPER, &bytes, &Trials::Adaptive(1), &mc, &|_| {}).unwrap();
    let a = ea.adaptive.as_ref().unwrap();
    check_chart(
        &drillvision::uncertainty::report::convergence_svg(a),
        "convergence",
        "block h",
    );
    let sa = drillvision::uncertainty::report::simulate_both(&budget, &mc, 0..ea.trials, &|_| {})
        .unwrap();
    let ha = drillvision::uncertainty::html::html_report(&ea, &sa, &budget);
    assert_eq!(
        ha.matches("<svg ").count(),
        5,
        "four charts and the convergence"
    );
    let sc = ellipse_svg(&e.primary, &samples, 0);
    // spec/budget-evidence.md: 3000 trials shown; inputs below 0.1 % summed into one bar.
    assert!(sc.contains("(3000 of 20000 shown)"));
    let cb = contributions_svg(&e.primary);
    let shares: Vec<f64> = e
        .primary
        .budget_x
        .iter()
        .zip(&e.primary.budget_y)
        .map(|(x, y)| x.share.max(y.share))
        .collect();
    let bars = shares.iter().filter(|s| **s >= 1e-3).count();
    assert!(cb.contains(&format!(
        "{} others (root sum of squares)",
        shares.len() - bars
    )));
    for legend in [
        "coverage ellipse",
        "circle about the nominal",
        "tolerance zone",
    ] {
        assert!(sc.contains(legend), "scatter legend lacks `{legend}`");
    }
}
