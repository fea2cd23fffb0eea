//! `drillvision.detect`: the reference-hole detector of the `drillvision` crate on numpy
//! arrays and image files.

use crate::{existing_path, package_error, value_error};
use drillvision::detect::{self, DetectError, DetectorConfig, DetectorParams, Method, Region};
use drillvision::image::{BitDepth, DecodeLimits, GreyImage, ImageError};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::PathBuf;

/// A grey image from a 2-D `uint8` / `uint16` numpy array or an image file path; the path
/// when it was one.
pub(crate) fn image_arg(obj: &Bound<'_, PyAny>) -> PyResult<(GreyImage, Option<PathBuf>)> {
    let is_path = obj.is_instance_of::<PyString>() || obj.hasattr("__fspath__")?;
    if is_path {
        let p = existing_path(obj)?;
        let img = GreyImage::load_with(&p, &DecodeLimits::default()).map_err(|e| match e {
            ImageError::Read { .. } => crate::os_error(&p, e),
            other => value_error(other.to_string()),
        })?;
        return Ok((img, Some(p)));
    }
    let arr = obj.cast::<PyUntypedArray>().map_err(|_| {
        let ty = obj
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_default();
        value_error(format!(
            "image must be a 2-D numpy array of uint8 or uint16, or a path to an image file; got {ty}"
        ))
    })?;
    if arr.ndim() != 2 {
        return Err(value_error(format!(
            "image must be a 2-D array (rows, columns) of grey levels; got {} dimensions, shape {:?}",
            arr.ndim(),
            arr.shape()
        )));
    }
    let (h, w) = (arr.shape()[0], arr.shape()[1]);
    let built = if let Ok(a) = obj.cast::<PyArray2<u8>>() {
        let ro = a.readonly();
        // A C-contiguous array converts as one slice (vectorised); others element by element.
        let data: Vec<u16> = match ro.as_slice() {
            Ok(s) => s.iter().map(|&v| u16::from(v)).collect(),
            Err(_) => ro.as_array().iter().map(|&v| u16::from(v)).collect(),
        };
        GreyImage::new(w, h, BitDepth::Eight, data)
    } else if let Ok(a) = obj.cast::<PyArray2<u16>>() {
        let ro = a.readonly();
        let data: Vec<u16> = match ro.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => ro.as_array().iter().copied().collect(),
        };
        GreyImage::new(w, h, BitDepth::Sixteen, data)
    } else {
        let dtype = arr.dtype().str().map(|s| s.to_string()).unwrap_or_default();
        return Err(value_error(format!(
            "image must have dtype uint8 or uint16; got {dtype} (convert with .astype(numpy.uint16))"
        )));
    };
    Ok((built.map_err(|e| value_error(e.to_string()))?, None))
}

/// The detector configuration from the JSON text of the keyword arguments.
pub(crate) fn config_arg(config_json: &str) -> PyResult<DetectorConfig> {
    let p: DetectorParams = serde_json::from_str(config_json)
        .map_err(|e| value_error(format!("invalid detector configuration: {e}")))?;
    DetectorConfig::new(p).map_err(|e| value_error(e.to_string()))
}

/// The method from its CLI name.
pub(crate) fn method_arg(name: &str) -> PyResult<Method> {
    name.parse::<Method>().map_err(value_error)
}

/// A detector error as the package's exception: `ValueError` for bad input, a
/// `DetectionError` subclass (with `reason`) when no hole was found.
pub(crate) fn detect_error(py: Python<'_>, e: DetectError) -> PyErr {
    let msg = e.to_string();
    let (class, reason) = match e {
        DetectError::InvalidConfig { .. } | DetectError::BadRegion { .. } => {
            return value_error(msg)
        }
        DetectError::EmptyImage { .. } => ("EmptyImageError", "empty_image"),
        DetectError::Saturated { .. } => ("SaturatedImageError", "saturated"),
        DetectError::NoHole { .. } => ("NoHoleError", "no_hole"),
        DetectError::RimHidden { .. } => ("NoHoleError", "rim_hidden"),
        DetectError::CutByBorder { .. } => ("HoleCutByBorderError", "cut_by_border"),
        DetectError::SeveralCandidates { .. } => ("SeveralHolesError", "several_candidates"),
        DetectError::Fit { .. } => ("FitError", "fit"),
    };
    package_error(py, class, &[&msg, reason])
}

/// A detected hole: the fitted image ellipse (full-image pixels, no perspective correction)
/// and its quality measures.
#[pyclass(name = "Detection", module = "drillvision", frozen)]
pub struct Detection {
    d: detect::HoleDetection,
}

#[pymethods]
impl Detection {
    /// Centre (u, v) of the image ellipse, px: u along the columns, v down the rows, pixel
    /// (0, 0) the centre of the top-left pixel.
    #[getter]
    fn center_px(&self) -> (f64, f64) {
        (self.d.center.u, self.d.center.v)
    }
    /// Semi-axes (a, b) of the ellipse, a >= b, px.
    #[getter]
    fn semi_axes_px(&self) -> (f64, f64) {
        (self.d.semi_major.0, self.d.semi_minor.0)
    }
    /// Angle of the major axis from +u towards +v, rad, in (-pi/2, pi/2].
    #[getter]
    fn angle_rad(&self) -> f64 {
        self.d.angle.0
    }
    /// RMS distance of the fitted (inlier) edge points from the ellipse, px.
    #[getter]
    fn rms_px(&self) -> f64 {
        self.d.rms_px.0
    }
    /// Fraction of the fitted points that are inliers.
    #[getter]
    fn inlier_fraction(&self) -> f64 {
        self.d.inlier_fraction
    }
    /// The method that produced it (`saliency-snake-subpixel`, ...).
    #[getter]
    fn method(&self) -> &'static str {
        self.d.method.name()
    }
    /// Covariance of the centre, px^2, from the sub-pixel method's robust fit
    /// (spec/detector.md, "Per-detection uncertainty"); `None` for the other methods.
    #[getter]
    fn covariance(&self) -> Option<[[f64; 2]; 2]> {
        self.d.center_cov_px2
    }
    /// The detection as a dict with the keys of the CLI's JSON line (`method`, `center_px`,
    /// `semi_axes_px`, `angle_rad`, `rms_px`) plus `inlier_fraction` and `covariance`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("method", self.method())?;
        d.set_item("center_px", [self.d.center.u, self.d.center.v])?;
        d.set_item("semi_axes_px", [self.d.semi_major.0, self.d.semi_minor.0])?;
        d.set_item("angle_rad", self.d.angle.0)?;
        d.set_item("rms_px", self.d.rms_px.0)?;
        d.set_item("inlier_fraction", self.d.inlier_fraction)?;
        d.set_item("covariance", self.d.center_cov_px2)?;
        Ok(d)
    }
    fn __repr__(&self) -> String {
        format!(
            "Detection(method='{}', center_px=({:.4}, {:.4}), semi_axes_px=({:.3}, {:.3}), angle_rad={:.4}, rms_px={:.4})",
            self.method(),
            self.d.center.u,
            self.d.center.v,
            self.d.semi_major.0,
            self.d.semi_minor.0,
            self.d.angle.0,
            self.d.rms_px.0
        )
    }
}

/// Detects the one reference hole of `image` (native; use `drillvision.detect`).
#[pyfunction]
#[pyo3(signature = (image, method, config_json, region=None))]
fn _detect(
    py: Python<'_>,
    image: &Bound<'_, PyAny>,
    method: &str,
    config_json: &str,
    region: Option<(usize, usize, usize, usize)>,
) -> PyResult<Detection> {
    let method = method_arg(method)?;
    let cfg = config_arg(config_json)?;
    let (img, _) = image_arg(image)?;
    // The detection runs without the GIL: other Python threads go on meanwhile.
    let r = py.detach(|| match region {
        None => detect::detect(&img, method, &cfg),
        Some((u0, v0, width, height)) => detect::detect_in_region(
            &img,
            Region {
                u0,
                v0,
                width,
                height,
            },
            method,
            &cfg,
        ),
    });
    r.map(|d| Detection { d }).map_err(|e| detect_error(py, e))
}

/// The hole-like regions of `image` (native; use `drillvision.find_hole_regions`).
#[pyfunction]
fn _find_hole_regions<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    config_json: &str,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let cfg = config_arg(config_json)?;
    let (img, _) = image_arg(image)?;
    let found = py
        .detach(|| detect::find_hole_regions(&img, &cfg))
        .map_err(|e| detect_error(py, e))?;
    found
        .iter()
        .map(|c| {
            let d = PyDict::new(py);
            d.set_item(
                "region",
                (c.region.u0, c.region.v0, c.region.width, c.region.height),
            )?;
            d.set_item("approx_center_px", (c.approx_center.u, c.approx_center.v))?;
            d.set_item("approx_radius_px", c.approx_radius.0)?;
            Ok(d)
        })
        .collect()
}

/// Decodes an image file (PNG, TIFF, PGM; colour converted to grey) into a 2-D array: `uint8`
/// for 8-bit images, `uint16` otherwise.
#[pyfunction]
fn load_image<'py>(path: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let py = path.py();
    let (img, _) = image_arg(path)?;
    let (w, h) = (img.width(), img.height());
    Ok(match img.bit_depth() {
        BitDepth::Eight => {
            let v: Vec<u8> = img.pixels().iter().map(|&p| p as u8).collect();
            Array2::from_shape_vec((h, w), v)
                .expect("h x w")
                .into_pyarray(py)
                .into_any()
        }
        BitDepth::Sixteen => Array2::from_shape_vec((h, w), img.into_pixels())
            .expect("h x w")
            .into_pyarray(py)
            .into_any(),
    })
}

/// The detector's default parameters as JSON (native).
#[pyfunction]
fn _default_detector_params() -> String {
    serde_json::to_string(&DetectorParams::default()).expect("the defaults serialise")
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Detection>()?;
    m.add_function(wrap_pyfunction!(_detect, m)?)?;
    m.add_function(wrap_pyfunction!(_find_hole_regions, m)?)?;
    m.add_function(wrap_pyfunction!(_default_detector_params, m)?)?;
    m.add_function(wrap_pyfunction!(load_image, m)?)?;
    Ok(())
}
