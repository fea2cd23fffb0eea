//! Compensation of nominal drilling positions from measured reference holes (paper Section 2.2,
//! after Zhu et al. 2013): the measured positions of two or more reference holes define a
//! plane transform from nominal to actual, which then corrects the nominal positions of the
//! holes to be drilled.
//!
//! - Two holes: the exact similarity (rotation, uniform scale, translation) that maps both
//!   nominal positions onto the measured ones.
//! - Three or more: the least-squares rigid (rotation + translation, Kabsch/Umeyama without
//!   scale), similarity (Umeyama 1991) or affine (linear least squares) transform, with every
//!   reference hole's residual and a report of the holes whose residual exceeds the outlier
//!   limit.
//!
//! All points are [`PlanePoint`]s (mm) in one plane frame of the workpiece; see
//! [`PlaneFrame`] for taking 3-D world points to such a frame and back.

use crate::units::PlanePoint;
use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// What went wrong in compensation.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum CompensateError {
    /// Too few reference holes for the model.
    #[error("{model} compensation needs at least {needed} reference holes, got {got}")]
    TooFewHoles {
        /// The model asked for.
        model: &'static str,
        /// Its minimum.
        needed: usize,
        /// How many were given.
        got: usize,
    },
    /// The reference holes do not determine the transform (coincident or collinear).
    #[error("reference holes are degenerate: {0}")]
    Degenerate(String),
    /// A coordinate is not finite.
    #[error("{0}")]
    NotFinite(String),
}

/// The transform model of the compensation.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TransformModel {
    /// Rotation and translation.
    Rigid,
    /// Rotation, uniform scale and translation.
    Similarity,
    /// General affine map (needs three non-collinear holes).
    Affine,
}

impl TransformModel {
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            TransformModel::Rigid => "rigid",
            TransformModel::Similarity => "similarity",
            TransformModel::Affine => "affine",
        }
    }
}

/// A plane transform `p' = A p + t`.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Transform2 {
    /// The linear part, row-major.
    pub a: [[f64; 2]; 2],
    /// The translation, mm.
    pub t: [f64; 2],
}

impl Transform2 {
    /// Applies the transform.
    pub fn apply(&self, p: PlanePoint) -> PlanePoint {
        PlanePoint::new(
            self.a[0][0] * p.x + self.a[0][1] * p.y + self.t[0],
            self.a[1][0] * p.x + self.a[1][1] * p.y + self.t[1],
        )
    }

    /// Rotation angle of the linear part (rad), `atan2(a10 - a01, a00 + a11)`.
    pub fn rotation_rad(&self) -> f64 {
        (self.a[1][0] - self.a[0][1]).atan2(self.a[0][0] + self.a[1][1])
    }

    fn from(a: Matrix2<f64>, t: Vector2<f64>) -> Self {
        Self {
            a: [[a[(0, 0)], a[(0, 1)]], [a[(1, 0)], a[(1, 1)]]],
            t: [t[0], t[1]],
        }
    }
}

/// The fitted compensation with its residuals.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Compensation {
    /// The model actually used (two holes always give the exact similarity).
    pub model: TransformModel,
    /// Nominal -> actual.
    pub transform: Transform2,
    /// Measured minus transformed nominal, per reference hole (mm).
    pub residuals_mm: Vec<[f64; 2]>,
    /// RMS of the residual lengths, mm.
    pub rms_mm: f64,
    /// Indices of the reference holes whose residual length exceeds the outlier limit.
    pub outliers: Vec<usize>,
    /// The outlier limit used, mm.
    pub outlier_limit_mm: f64,
}

impl Compensation {
    /// The compensated (corrected) drilling position of a nominal hole.
    pub fn correct(&self, nominal: PlanePoint) -> PlanePoint {
        self.transform.apply(nominal)
    }
}

/// Fits the compensation from the nominal and measured (actual) positions of the reference
/// holes, in the same order. `model` is used for three or more holes; two holes always give
/// the exact similarity. Residuals longer than `outlier_limit_mm` are reported as outliers.
pub fn fit(
    nominal: &[PlanePoint],
    measured: &[PlanePoint],
    model: TransformModel,
    outlier_limit_mm: f64,
) -> Result<Compensation, CompensateError> {
    if nominal.len() != measured.len() {
        return Err(CompensateError::Degenerate(format!(
            "{} nominal positions but {} measured ones",
            nominal.len(),
            measured.len()
        )));
    }
    if let Some(i) =
        (0..nominal.len()).find(|&i| !nominal[i].is_finite() || !measured[i].is_finite())
    {
        return Err(CompensateError::NotFinite(format!(
            "reference hole {i} has a non-finite coordinate"
        )));
    }
    let n = nominal.len();
    //= spec/compensation.md#models
    //# With two reference holes the compensation MUST be the exact similarity that maps both
    //# nominal positions onto the measured ones.
    let (used, tr) = if n == 2 {
        (
            TransformModel::Similarity,
            umeyama(nominal, measured, true)?,
        )
    } else {
        let needed = 3;
        if n < needed {
            return Err(CompensateError::TooFewHoles {
                model: model.name(),
                needed: if n < 2 { 2 } else { needed },
                got: n,
            });
        }
        //= spec/compensation.md#models
        //# With three or more reference holes the compensation MUST be the least-squares
        //# transform of the chosen model (rigid, similarity or affine).
        let t = match model {
            TransformModel::Rigid => umeyama(nominal, measured, false)?,
            TransformModel::Similarity => umeyama(nominal, measured, true)?,
            TransformModel::Affine => affine(nominal, measured)?,
        };
        (model, t)
    };
    let residuals_mm: Vec<[f64; 2]> = nominal
        .iter()
        .zip(measured)
        .map(|(p, q)| {
            let r = *q - tr.apply(*p);
            [r.x, r.y]
        })
        .collect();
    let rms_mm = (residuals_mm
        .iter()
        .map(|r| r[0] * r[0] + r[1] * r[1])
        .sum::<f64>()
        / n as f64)
        .sqrt();
    //= spec/compensation.md#residuals
    //# Every reference hole's residual MUST be reported, and a hole whose residual length
    //# exceeds the outlier limit MUST be listed as an outlier.
    let outliers = residuals_mm
        .iter()
        .enumerate()
        .filter(|(_, r)| r[0].hypot(r[1]) > outlier_limit_mm)
        .map(|(i, _)| i)
        .collect();
    Ok(Compensation {
        model: used,
        transform: tr,
        residuals_mm,
        rms_mm,
        outliers,
        outlier_limit_mm,
    })
}

fn centroid(p: &[PlanePoint]) -> Vector2<f64> {
    let n = p.len() as f64;
    Vector2::new(
        p.iter().map(|q| q.x).sum::<f64>() / n,
        p.iter().map(|q| q.y).sum::<f64>() / n,
    )
}

/// Umeyama (1991): the least-squares rotation (+ uniform scale) and translation.
fn umeyama(
    from: &[PlanePoint],
    to: &[PlanePoint],
    with_scale: bool,
) -> Result<Transform2, CompensateError> {
    let (cf, ct) = (centroid(from), centroid(to));
    let mut sxx = 0.0;
    let mut cov = Matrix2::<f64>::zeros();
    for (p, q) in from.iter().zip(to) {
        let a = Vector2::new(p.x, p.y) - cf;
        let b = Vector2::new(q.x, q.y) - ct;
        sxx += a.norm_squared();
        cov += b * a.transpose();
    }
    if sxx <= 1e-18 {
        return Err(CompensateError::Degenerate(
            "all nominal reference positions coincide".into(),
        ));
    }
    // In 2-D the optimal rotation angle is atan2(c10 - c01, c00 + c11).
    let theta = (cov[(1, 0)] - cov[(0, 1)]).atan2(cov[(0, 0)] + cov[(1, 1)]);
    let (s, c) = theta.sin_cos();
    let r = Matrix2::new(c, -s, s, c);
    let scale = if with_scale {
        (r.transpose() * cov).trace() / sxx
    } else {
        1.0
    };
    let a = r * scale;
    Ok(Transform2::from(a, ct - a * cf))
}

fn affine(from: &[PlanePoint], to: &[PlanePoint]) -> Result<Transform2, CompensateError> {
    let mut ata = Matrix3::<f64>::zeros();
    let mut atx = Vector3::<f64>::zeros();
    let mut aty = Vector3::<f64>::zeros();
    for (p, q) in from.iter().zip(to) {
        let r = Vector3::new(p.x, p.y, 1.0);
        ata += r * r.transpose();
        atx += r * q.x;
        aty += r * q.y;
    }
    let svd = ata.svd(false, false);
    let smax = svd.singular_values.max();
    let smin = svd.singular_values.min();
    if smin <= 1e-12 * smax.max(1.0) {
        return Err(CompensateError::Degenerate(
            "affine compensation needs three non-collinear reference holes".into(),
        ));
    }
    let lu = ata.lu();
    let (Some(x), Some(y)) = (lu.solve(&atx), lu.solve(&aty)) else {
        return Err(CompensateError::Degenerate(
            "the affine normal equations are singular".into(),
        ));
    };
    Ok(Transform2::from(
        Matrix2::new(x[0], x[1], y[0], y[1]),
        Vector2::new(x[2], y[2]),
    ))
}

/// A plane frame of the workpiece in 3-D world coordinates: an origin and two orthonormal axes.
/// Points go to the plane by projection and come back on the plane.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlaneFrame {
    /// Origin, world mm.
    pub origin: [f64; 3],
    /// First axis (unit).
    pub e1: [f64; 3],
    /// Second axis (unit, orthogonal to e1).
    pub e2: [f64; 3],
}

impl PlaneFrame {
    /// The best-fit plane (principal axes) of the given world points: three or more
    /// non-collinear points; with exactly two, the plane containing their line and the world
    /// axis least parallel to it.
    pub fn fit(points: &[[f64; 3]]) -> Result<Self, CompensateError> {
        if points.len() < 2 {
            return Err(CompensateError::TooFewHoles {
                model: "plane",
                needed: 2,
                got: points.len(),
            });
        }
        let n = points.len() as f64;
        let c = points
            .iter()
            .fold(Vector3::zeros(), |acc, p| acc + Vector3::from(*p))
            / n;
        let mut m = Matrix3::<f64>::zeros();
        for p in points {
            let d = Vector3::from(*p) - c;
            m += d * d.transpose();
        }
        let eig = m.symmetric_eigen();
        let mut idx = [0usize, 1, 2];
        idx.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        let e1: Vector3<f64> = eig.eigenvectors.column(idx[0]).into();
        if eig.eigenvalues[idx[0]] <= 1e-18 {
            return Err(CompensateError::Degenerate(
                "reference holes coincide".into(),
            ));
        }
        let e2: Vector3<f64> =
            if points.len() >= 3 && eig.eigenvalues[idx[1]] > 1e-9 * eig.eigenvalues[idx[0]] {
                eig.eigenvectors.column(idx[1]).into()
            } else {
                let axis = [Vector3::x(), Vector3::y(), Vector3::z()]
                    .into_iter()
                    .min_by(|a, b| a.dot(&e1).abs().total_cmp(&b.dot(&e1).abs()))
                    .expect("three axes");
                (axis - e1 * axis.dot(&e1)).normalize()
            };
        Ok(Self {
            origin: c.into(),
            e1: e1.into(),
            e2: e2.into(),
        })
    }

    /// World point -> plane coordinates.
    pub fn to_plane(&self, p: [f64; 3]) -> PlanePoint {
        let d = Vector3::from(p) - Vector3::from(self.origin);
        PlanePoint::new(
            d.dot(&Vector3::from(self.e1)),
            d.dot(&Vector3::from(self.e2)),
        )
    }

    /// In-plane displacement of the world point `p` to the plane point `q`, keeping `p`'s
    /// distance from the plane (the drill-axis component is not compensated).
    pub fn move_in_plane(&self, p: [f64; 3], q: PlanePoint) -> [f64; 3] {
        let here = self.to_plane(p);
        let d = q - here;
        (Vector3::from(p) + Vector3::from(self.e1) * d.x + Vector3::from(self.e2) * d.y).into()
    }
}

/// The compensation of a records file: the last record of each hole id is a reference hole;
/// its nominal and measured world positions are taken to the principal plane of the nominal
/// positions ([`PlaneFrame`]), the transform is [`fit`] there, and every hole to drill is
/// corrected in that plane.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordsCompensation {
    /// The plane frame of the reference holes.
    pub frame: PlaneFrame,
    /// The fitted transform and its residuals (reference holes in `references` order).
    pub compensation: Compensation,
    /// The reference holes used: id and name, in increasing id order.
    pub references: Vec<(u32, String)>,
    /// The holes to drill, as given.
    pub holes: Vec<HoleRow>,
    /// Their corrected positions, world mm.
    pub corrected: Vec<[f64; 3]>,
}

/// Compensates the holes to drill from the reference holes of a records file (see
/// [`RecordsCompensation`]).
pub fn compensate_records(
    records: &super::records::Records,
    holes: &[HoleRow],
    model: TransformModel,
    outlier_limit_mm: f64,
) -> Result<RecordsCompensation, CompensateError> {
    let mut last = std::collections::BTreeMap::new();
    for r in &records.records {
        last.insert(r.hole_id, r);
    }
    let refs: Vec<_> = last.values().collect();
    let nominal3: Vec<[f64; 3]> = refs.iter().map(|r| r.nominal.to_array()).collect();
    let frame = PlaneFrame::fit(&nominal3)?;
    let nominal: Vec<_> = nominal3.iter().map(|p| frame.to_plane(*p)).collect();
    let measured: Vec<_> = refs
        .iter()
        .map(|r| frame.to_plane(r.measured_world()))
        .collect();
    let compensation = fit(&nominal, &measured, model, outlier_limit_mm)?;
    let corrected = holes
        .iter()
        .map(|h| frame.move_in_plane(h.p, compensation.correct(frame.to_plane(h.p))))
        .collect();
    Ok(RecordsCompensation {
        frame,
        compensation,
        references: refs.iter().map(|r| (r.hole_id, r.name.clone())).collect(),
        holes: holes.to_vec(),
        corrected,
    })
}

impl RecordsCompensation {
    /// The corrected positions as CSV: a header `id,name,x_mm,y_mm,z_mm`, one line per hole.
    pub fn to_csv(&self) -> String {
        let mut csv = String::from("id,name,x_mm,y_mm,z_mm\n");
        for (h, c) in self.holes.iter().zip(&self.corrected) {
            csv.push_str(&format!("{},{},{},{},{}\n", h.id, h.name, c[0], c[1], c[2]));
        }
        csv
    }

    /// The JSON of `drillvision compensate --format json`.
    pub fn to_json(&self) -> serde_json::Value {
        let comp = &self.compensation;
        serde_json::json!({
            "model": comp.model.name(),
            "transform": comp.transform,
            "plane_frame": self.frame,
            "reference_holes": self.references.iter().zip(&comp.residuals_mm).map(|((id, name), res)| serde_json::json!({
                "id": id, "name": name, "residual_mm": res,
            })).collect::<Vec<_>>(),
            "rms_mm": comp.rms_mm,
            "outliers": comp.outliers.iter().map(|&i| self.references[i].0).collect::<Vec<_>>(),
            "holes": self.holes.iter().zip(&self.corrected).map(|(h, c)| serde_json::json!({
                "id": h.id, "name": h.name, "nominal_mm": h.p, "corrected_mm": c,
            })).collect::<Vec<_>>(),
        })
    }
}

/// One hole to drill, from the holes CSV.
#[derive(Clone, Debug, PartialEq)]
pub struct HoleRow {
    /// The id as written.
    pub id: String,
    /// The name as written.
    pub name: String,
    /// Nominal position, world mm.
    pub p: [f64; 3],
}

/// A malformed line of the holes CSV: `Display` gives `<line>: <message>`, so that a caller
/// prefixes the file name (`HOLES.csv:1: ...`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{line}: {message}")]
pub struct HolesCsvError {
    /// The 1-based line (0 when the file has no hole at all).
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

/// True when the fields are the column names `id,name,x,y,z` (any case; the coordinates may
/// carry a unit, as `x_mm` or `x (mm)`, and the id may be `hole_id` or `hole`).
fn is_holes_header(f: &[&str]) -> bool {
    let low: Vec<String> = f.iter().map(|s| s.to_ascii_lowercase()).collect();
    let coord = |s: &str, axis: &str| {
        s == axis
            || s.strip_prefix(axis)
                .is_some_and(|r| r.starts_with('_') || r.starts_with(' ') || r.starts_with('('))
    };
    low.len() == 5
        && matches!(low[0].as_str(), "id" | "hole_id" | "hole")
        && low[1] == "name"
        && coord(&low[2], "x")
        && coord(&low[3], "y")
        && coord(&low[4], "z")
}

/// Parses the holes CSV of `compensate`: one `id,name,x,y,z` line per hole (world mm), blank
/// lines and `#` comments skipped, an optional header recognised by its column names.
//= spec/compensation.md#holes-file
//# A header line of the holes file MUST be recognised by its column names only; any other line
//# that is not `id,name,x,y,z` with finite numbers, the first included, MUST be an error naming
//# the file and the line.
pub fn parse_holes_csv(text: &str) -> Result<Vec<HoleRow>, HolesCsvError> {
    let mut out = Vec::new();
    let mut first = true;
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        if std::mem::take(&mut first) && is_holes_header(&f) {
            continue;
        }
        let nums: Option<Vec<f64>> = f
            .get(2..5)
            .map(|s| s.iter().filter_map(|x| x.parse::<f64>().ok()).collect());
        match (f.len(), nums) {
            (5, Some(v)) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => out.push(HoleRow {
                id: f[0].to_string(),
                name: f[1].to_string(),
                p: [v[0], v[1], v[2]],
            }),
            _ => {
                return Err(HolesCsvError {
                    line: i + 1,
                    message: format!(
                        "expected id,name,x,y,z with finite numbers (or, on the first line, the \
                         header id,name,x,y,z), got {l:?}"
                    ),
                })
            }
        }
    }
    if out.is_empty() {
        return Err(HolesCsvError {
            line: 0,
            message: "no holes".into(),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sim(p: PlanePoint, th: f64, s: f64, t: (f64, f64)) -> PlanePoint {
        let (sn, c) = th.sin_cos();
        PlanePoint::new(
            s * (c * p.x - sn * p.y) + t.0,
            s * (sn * p.x + c * p.y) + t.1,
        )
    }

    //= spec/compensation.md#models
    //= type=test
    //# With two reference holes the compensation MUST be the exact similarity that maps both
    //# nominal positions onto the measured ones.
    #[test]
    fn two_holes_give_the_exact_similarity() {
        let nom = [PlanePoint::new(0.0, 0.0), PlanePoint::new(400.0, 100.0)];
        let act = nom.map(|p| sim(p, 0.002, 1.0003, (0.4, -0.3)));
        let c = fit(&nom, &act, TransformModel::Rigid, 0.1).unwrap();
        assert_eq!(c.model, TransformModel::Similarity);
        assert!(c.rms_mm < 1e-9);
        let q = PlanePoint::new(200.0, 300.0);
        assert!(
            c.correct(q)
                .distance(sim(q, 0.002, 1.0003, (0.4, -0.3)))
                .value()
                < 1e-9
        );
    }
}
