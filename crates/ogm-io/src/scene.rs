//! Reading the outer boundary of a *scene* file: the render-check tool's JSON description
//! of a grid of bicubic Bézier patches (`fixtures/synthetic/*.scene.json`; `points[r][c]`
//! with `r` along `v` downwards, `c` along `u`, patches row-major, PDF type-7 conventions).

use std::path::Path;

use kurbo::{CubicBez, Point};
use ogm_geom::{BezierSpline, CoonsPatch};
use serde_json::Value;

use crate::IoError;

/// Largest scene file read (a 4096 × 4096 grid of patches is far below it).
const MAX_BYTES: u64 = 1 << 30;

/// A scene's outer boundary as a Coons patch (top, right, bottom, left: the outer edges of
/// its border patches) and its grid `(cols, rows)`.
pub fn read_scene_boundary(path: impl AsRef<Path>) -> Result<(CoonsPatch, usize, usize), IoError> {
    scene_boundary(&crate::atomic::read_text_limited(path.as_ref(), MAX_BYTES)?)
}

/// [`read_scene_boundary`] from JSON text.
pub fn scene_boundary(text: &str) -> Result<(CoonsPatch, usize, usize), IoError> {
    let scene: Value = crate::json::parse_json(text)?;
    let dim = |k: &str| {
        scene["grid"][k]
            .as_u64()
            .filter(|&n| n > 0 && n <= 4096)
            .map(|n| n as usize)
            .ok_or_else(|| IoError::invalid(format!("grid.{k}"), "expected a positive integer"))
    };
    let (rows, cols) = (dim("rows")?, dim("cols")?);
    let patches = scene["patches"]
        .as_array()
        .ok_or_else(|| IoError::invalid("patches", "expected an array"))?;
    if patches.len() != rows * cols {
        return Err(IoError::invalid(
            "patches",
            format!(
                "a {cols}x{rows} grid has {} patches, found {}",
                rows * cols,
                patches.len()
            ),
        ));
    }
    let pt = |p: usize, r: usize, c: usize| -> Result<Point, IoError> {
        let v = &patches[p]["points"][r][c];
        match (v[0].as_f64(), v[1].as_f64()) {
            (Some(x), Some(y)) if x.is_finite() && y.is_finite() => Ok(Point::new(x, y)),
            _ => Err(IoError::invalid(
                format!("patches[{p}].points[{r}][{c}]"),
                "expected [x, y]",
            )),
        }
    };
    let curve = |p: usize, idx: [(usize, usize); 4]| -> Result<CubicBez, IoError> {
        Ok(CubicBez::new(
            pt(p, idx[0].0, idx[0].1)?,
            pt(p, idx[1].0, idx[1].1)?,
            pt(p, idx[2].0, idx[2].1)?,
            pt(p, idx[3].0, idx[3].1)?,
        ))
    };
    let row = |r: usize| [(r, 0), (r, 1), (r, 2), (r, 3)];
    let col = |c: usize| [(0, c), (1, c), (2, c), (3, c)];
    let top = (0..cols)
        .map(|c| curve(c, row(0)))
        .collect::<Result<Vec<_>, _>>()?;
    let bottom = (0..cols)
        .map(|c| curve((rows - 1) * cols + c, row(3)))
        .collect::<Result<Vec<_>, _>>()?;
    let left = (0..rows)
        .map(|r| curve(r * cols, col(0)))
        .collect::<Result<Vec<_>, _>>()?;
    let right = (0..rows)
        .map(|r| curve(r * cols + cols - 1, col(3)))
        .collect::<Result<Vec<_>, _>>()?;
    let spline = |name: &str, v: Vec<CubicBez>| {
        BezierSpline::try_new(v).map_err(|source| IoError::Geometry {
            context: name.to_string(),
            source,
        })
    };
    let coons = CoonsPatch::try_new(
        spline("top", top)?,
        spline("right", right)?,
        spline("bottom", bottom)?,
        spline("left", left)?,
        1e-6,
    )
    .map_err(|source| IoError::Geometry {
        context: "patches".into(),
        source,
    })?;
    Ok((coons, cols, rows))
}
