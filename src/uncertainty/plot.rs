//! Small SVG charts for the budget report: axes with ticks and units, a legend, contents clipped
//! to the plot area, and margins sized from the labels so that nothing is cut off
//! (spec/budget-evidence.md, "Report a person reads"). Hand-written: the four charts the report
//! needs do not justify a plotting crate and its font stack.

use std::fmt::Write as _;

/// Escapes text for SVG/HTML (`&`, `<`, `>`, `"`).
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            c => o.push(c),
        }
    }
    o
}

/// About the width of `text` at `size` px in a sans-serif font (0.6 em per character: a
/// generous estimate, so that margins computed from it hold the text).
pub fn text_width(text: &str, size: f64) -> f64 {
    0.6 * size * text.chars().count() as f64
}

/// "Nice" tick values (steps of 1, 2 or 5 times a power of ten) covering `[lo, hi]` with about
/// `n` intervals; every tick lies within the range.
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater)
        || !lo.is_finite()
        || !hi.is_finite()
    {
        return vec![lo];
    }
    let raw = (hi - lo) / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// A tick label with as many decimals as the step needs.
pub fn tick_label(v: f64, step: f64) -> String {
    let dec = if step > 0.0 {
        (-(step.log10() + 1e-9).floor()).max(0.0) as usize
    } else {
        0
    };
    let v = if v.abs() < step * 1e-6 { 0.0 } else { v };
    format!("{v:.dec$}")
}

/// What a legend entry shows.
#[derive(Clone, Copy, Debug)]
pub enum Mark {
    /// A line of the colour, optionally dashed.
    Line {
        /// Dashed.
        dashed: bool,
    },
    /// A filled dot.
    Dot,
    /// A filled square (bars).
    Square,
}

/// An x-y chart under construction: data coordinates map to the plot area, contents are
/// clipped to it, and [`Chart::finish`] draws the frame, ticks, labels, title and legend.
pub struct Chart {
    id: String,
    w: f64,
    h: f64,
    left: f64,
    right: f64,
    top: f64,
    bottom: f64,
    x: (f64, f64),
    y: (f64, f64),
    log_y: bool,
    x_label: String,
    y_label: String,
    title: String,
    body: String,
    legend: Vec<(String, String, Mark)>,
    y_tick_labels: Option<Vec<(f64, String)>>,
    legend_below: bool,
    integer_x: bool,
}

/// Font size of tick labels and legend (px).
const FONT: f64 = 12.0;

impl Chart {
    /// A chart of `w` x `h` px for the data ranges `x` and `y` (`log_y`: y on a log scale,
    /// range in data units > 0). `id` makes the clip path unique within one HTML page.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        id: &str,
        w: f64,
        h: f64,
        x: (f64, f64),
        y: (f64, f64),
        log_y: bool,
        x_label: &str,
        y_label: &str,
        title: &str,
    ) -> Self {
        let mut c = Self {
            id: id.to_string(),
            w,
            h,
            left: 0.0,
            right: 20.0,
            top: if title.is_empty() { 14.0 } else { 34.0 },
            bottom: 2.5 * FONT + 14.0,
            x,
            y,
            log_y,
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            title: title.to_string(),
            body: String::new(),
            legend: Vec::new(),
            y_tick_labels: None,
            legend_below: false,
            integer_x: false,
        };
        c.left = c
            .y_ticks()
            .iter()
            .map(|(_, l)| text_width(l, FONT))
            .fold(0.0, f64::max)
            + 14.0
            + 1.6 * FONT;
        c
    }

    /// Replaces the numeric y ticks by category labels at the given data positions (the bar
    /// chart's input names); the left margin grows to hold them.
    pub fn with_y_categories(mut self, labels: Vec<(f64, String)>) -> Self {
        let wmax = labels
            .iter()
            .map(|(_, l)| text_width(l, FONT))
            .fold(0.0, f64::max);
        self.y_tick_labels = Some(labels);
        self.left = wmax
            + 12.0
            + if self.y_label.is_empty() {
                0.0
            } else {
                1.6 * FONT
            };
        self
    }

    /// Makes the plot area a square of `side` px (equal scales when the x and y ranges are
    /// equal); call after the legend entries if the legend goes below.
    pub fn square(mut self, side: f64) -> Self {
        self.w = self.left + side + self.right;
        self.h = self.top + side + self.bottom;
        self
    }

    /// Puts the legend under the chart (the figure grows by its height) instead of inside the
    /// plot area's top right corner; call before [`Chart::square`] or any drawing.
    pub fn legend_below(mut self, entries: usize) -> Self {
        self.legend_below = true;
        let extra = 18.0 + 17.0 * entries as f64;
        self.bottom += extra;
        self.h += extra;
        self
    }

    /// Only whole numbers as x ticks (counts such as blocks).
    pub fn integer_x(mut self) -> Self {
        self.integer_x = true;
        self
    }

    fn y_ticks(&self) -> Vec<(f64, String)> {
        if let Some(l) = &self.y_tick_labels {
            return l.clone();
        }
        if self.log_y {
            let (a, b) = (
                self.y.0.log10().floor() as i32,
                self.y.1.log10().ceil() as i32,
            );
            (a..=b)
                .map(|e| 10f64.powi(e))
                .filter(|v| *v >= self.y.0 * (1.0 - 1e-9) && *v <= self.y.1 * (1.0 + 1e-9))
                .map(|v| (v, format!("1e{}", v.log10().round() as i32)))
                .collect()
        } else {
            let t = nice_ticks(
                self.y.0,
                self.y.1,
                ((self.h - self.top - self.bottom) / 60.0).clamp(2.0, 8.0) as usize,
            );
            let step = if t.len() > 1 { t[1] - t[0] } else { 1.0 };
            t.iter().map(|v| (*v, tick_label(*v, step))).collect()
        }
    }

    /// The x pixel of data `x`.
    pub fn px(&self, x: f64) -> f64 {
        self.left + (self.w - self.left - self.right) * (x - self.x.0) / (self.x.1 - self.x.0)
    }

    /// The y pixel of data `y`.
    pub fn py(&self, y: f64) -> f64 {
        let f = if self.log_y {
            (y.max(1e-300).log10() - self.y.0.log10()) / (self.y.1.log10() - self.y.0.log10())
        } else {
            (y - self.y.0) / (self.y.1 - self.y.0)
        };
        self.h - self.bottom - (self.h - self.bottom - self.top) * f
    }

    /// A polyline through data points.
    pub fn line(&mut self, pts: &[[f64; 2]], colour: &str, width: f64, dashed: bool) {
        let p: Vec<String> = pts
            .iter()
            .map(|q| format!("{:.1},{:.1}", self.px(q[0]), self.py(q[1])))
            .collect();
        let _ = writeln!(
            self.body,
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"{width}\"{}/>",
            p.join(" "),
            if dashed { " stroke-dasharray=\"6,4\"" } else { "" }
        );
    }

    /// Dots at data points.
    pub fn dots(&mut self, pts: &[[f64; 2]], colour: &str, r: f64, opacity: f64) {
        for q in pts {
            let _ = writeln!(
                self.body,
                "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{r}\" fill=\"{colour}\" fill-opacity=\"{opacity}\"/>",
                self.px(q[0]),
                self.py(q[1])
            );
        }
    }

    /// A filled rectangle between data corners.
    pub fn rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, colour: &str) {
        let (a, b) = (self.px(x0.min(x1)), self.px(x0.max(x1)));
        let (c, d) = (self.py(y0.max(y1)), self.py(y0.min(y1)));
        let _ = writeln!(
            self.body,
            "<rect x=\"{a:.1}\" y=\"{c:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"{colour}\"/>",
            (b - a).max(0.0),
            (d - c).max(0.0)
        );
    }

    /// Text at a data point (left-aligned, vertically centred), clipped like the data.
    pub fn text(&mut self, x: f64, y: f64, text: &str, colour: &str) {
        let _ = writeln!(
            self.body,
            "<text x=\"{:.1}\" y=\"{:.1}\" dy=\"0.35em\" fill=\"{colour}\" font-size=\"{}\">{}</text>",
            self.px(x),
            self.py(y),
            FONT - 1.0,
            escape(text)
        );
    }

    /// Adds a legend entry.
    pub fn legend(&mut self, label: &str, colour: &str, mark: Mark) {
        self.legend
            .push((label.to_string(), colour.to_string(), mark));
    }

    /// The SVG document.
    //= spec/budget-evidence.md#report-a-person-reads
    //# Each chart MUST have axes with tick labels, axis labels with their units and a legend, and no
    //# text of a chart may lie outside its drawing.
    pub fn finish(self) -> String {
        let legend_w = self
            .legend
            .iter()
            .map(|(l, _, _)| text_width(l, FONT))
            .fold(0.0, f64::max)
            + 40.0;
        let w = if self.legend_below && !self.legend.is_empty() {
            self.w.max(self.left + legend_w + 10.0)
        } else {
            self.w
        };
        let h = self.h;
        let (pl, pr, pt, pb) = (self.left, w - self.right, self.top, h - self.bottom);
        let mut s = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"DejaVu Sans, Arial, sans-serif\" font-size=\"{FONT}\">\n<rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n<defs><clipPath id=\"clip-{id}\"><rect x=\"{pl:.1}\" y=\"{pt:.1}\" width=\"{:.1}\" height=\"{:.1}\"/></clipPath></defs>\n",
            pr - pl,
            pb - pt,
            id = self.id
        );
        // Grid and ticks.
        let mut xt = nice_ticks(self.x.0, self.x.1, ((pr - pl) / 70.0).max(2.0) as usize);
        if self.integer_x && xt.len() > 1 && xt[1] - xt[0] < 1.0 {
            xt = (self.x.0.ceil() as i64..=self.x.1.floor() as i64)
                .map(|k| k as f64)
                .collect();
        }
        let xstep = if xt.len() > 1 { xt[1] - xt[0] } else { 1.0 };
        for v in &xt {
            let x = self.px(*v);
            let _ = writeln!(
                s,
                "<line x1=\"{x:.1}\" x2=\"{x:.1}\" y1=\"{pt:.1}\" y2=\"{pb:.1}\" stroke=\"#e4e4e4\"/>\n<line x1=\"{x:.1}\" x2=\"{x:.1}\" y1=\"{pb:.1}\" y2=\"{:.1}\" stroke=\"black\"/>\n<text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
                pb + 5.0,
                pb + 5.0 + FONT,
                tick_label(*v, xstep)
            );
        }
        for (v, l) in self.y_ticks() {
            let y = self.py(v);
            if self.y_tick_labels.is_none() {
                let _ = writeln!(
                    s,
                    "<line x1=\"{pl:.1}\" x2=\"{pr:.1}\" y1=\"{y:.1}\" y2=\"{y:.1}\" stroke=\"#e4e4e4\"/>"
                );
            }
            let _ = writeln!(
                s,
                "<line x1=\"{:.1}\" x2=\"{pl:.1}\" y1=\"{y:.1}\" y2=\"{y:.1}\" stroke=\"black\"/>\n<text x=\"{:.1}\" y=\"{y:.1}\" dy=\"0.35em\" text-anchor=\"end\">{}</text>",
                pl - 5.0,
                pl - 7.0,
                escape(&l)
            );
        }
        let _ = writeln!(
            s,
            "<g clip-path=\"url(#clip-{})\">\n{}</g>",
            self.id, self.body
        );
        let _ = writeln!(
            s,
            "<rect x=\"{pl:.1}\" y=\"{pt:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" stroke=\"black\"/>",
            pr - pl,
            pb - pt
        );
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
            (pl + pr) / 2.0,
            pb + 5.0 + 2.4 * FONT + 4.0,
            escape(&self.x_label)
        );
        if !self.y_label.is_empty() {
            let (x, y) = (4.0 + FONT, (pt + pb) / 2.0);
            let _ = writeln!(
                s,
                "<text x=\"{x:.1}\" y=\"{y:.1}\" text-anchor=\"middle\" transform=\"rotate(-90 {x:.1} {y:.1})\">{}</text>",
                escape(&self.y_label)
            );
        }
        if !self.title.is_empty() {
            let _ = writeln!(
                s,
                "<text x=\"{:.1}\" y=\"20\" text-anchor=\"middle\" font-size=\"{}\" font-weight=\"bold\">{}</text>",
                w / 2.0,
                FONT + 2.0,
                escape(&self.title)
            );
        }
        if !self.legend.is_empty() {
            let lw = legend_w;
            let lh = 8.0 + 17.0 * self.legend.len() as f64;
            let (x0, y0) = if self.legend_below {
                (pl, pb + 5.0 + 2.4 * FONT + 14.0)
            } else {
                (pr - lw - 6.0, pt + 6.0)
            };
            let _ = writeln!(
                s,
                "<rect x=\"{x0:.1}\" y=\"{y0:.1}\" width=\"{lw:.1}\" height=\"{lh:.1}\" fill=\"white\" fill-opacity=\"0.9\" stroke=\"#888\"/>"
            );
            for (k, (label, colour, mark)) in self.legend.iter().enumerate() {
                let y = y0 + 13.0 + 17.0 * k as f64;
                match mark {
                    Mark::Line { dashed } => {
                        let _ = writeln!(
                            s,
                            "<line x1=\"{:.1}\" x2=\"{:.1}\" y1=\"{y:.1}\" y2=\"{y:.1}\" stroke=\"{colour}\" stroke-width=\"2\"{}/>",
                            x0 + 6.0,
                            x0 + 30.0,
                            if *dashed { " stroke-dasharray=\"6,4\"" } else { "" }
                        );
                    }
                    Mark::Dot => {
                        let _ = writeln!(
                            s,
                            "<circle cx=\"{:.1}\" cy=\"{y:.1}\" r=\"3\" fill=\"{colour}\"/>",
                            x0 + 18.0
                        );
                    }
                    Mark::Square => {
                        let _ = writeln!(
                            s,
                            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"12\" height=\"10\" fill=\"{colour}\"/>",
                            x0 + 12.0,
                            y - 5.0
                        );
                    }
                }
                let _ = writeln!(
                    s,
                    "<text x=\"{:.1}\" y=\"{y:.1}\" dy=\"0.35em\">{}</text>",
                    x0 + 36.0,
                    escape(label)
                );
            }
        }
        s.push_str("</svg>\n");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_nice_and_inside() {
        let t = nice_ticks(0.0, 1.0, 5);
        assert_eq!(t.len(), 6);
        assert!(t
            .iter()
            .zip([0.0, 0.2, 0.4, 0.6, 0.8, 1.0])
            .all(|(a, b)| (a - b).abs() < 1e-12));
        let t = nice_ticks(-0.55, 0.55, 4);
        assert!(t.iter().all(|v| (-0.55..=0.55).contains(v)), "{t:?}");
        assert_eq!(tick_label(0.25, 0.05), "0.25");
        assert_eq!(tick_label(3.0, 1.0), "3");
        assert_eq!(
            escape("|e| < 0.5 & \"x\""),
            "|e| &lt; 0.5 &amp; &quot;x&quot;"
        );
    }
}
