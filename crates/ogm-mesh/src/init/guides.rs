//! [`Guides`]: what a user draws over the image to steer the initial mesh (paper Sec. 4.2,
//! 4.3): four boundary corners, clicks that add mesh lines, vector lines and a boundary.
//!
//! This module holds the data and its validation ([`Guides::check`]); reading guide files
//! (SVG drawn in Inkscape, or the same content as JSON) is `ogm-io`'s job
//! (`ogm_io::read_guides`, `ogm_io::guides_from_str`).

use glam::DVec2;
use ogm_geom::BezierSpline;

use crate::MeshError;

/// Which mesh lines a click adds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineKind {
    /// A line in the `u` direction: `v` fixed at the click's `v`.
    U,
    /// A line in the `v` direction: `u` fixed at the click's `u`.
    V,
    /// Both.
    UV,
}

/// A click: a point in the object through which mesh lines are added; its `(u, v)` is found
/// by inverting the Coons patch (Sec. 4.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Click {
    /// The point, in image pixels.
    pub at: DVec2,
    /// The lines to add.
    pub kind: LineKind,
}

/// User guidance for one object.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Guides {
    /// The four boundary corners (any order: they are put in boundary order, the one with
    /// the smallest `x + y` becoming top-left), or `None` for the automatic rule.
    pub corners: Option<[DVec2; 4]>,
    /// Mesh-line clicks.
    pub clicks: Vec<Click>,
    /// Vector lines for the `u` direction (Sec. 4.2), for the fit's `E''` term.
    pub u_lines: Vec<BezierSpline>,
    /// Vector lines for the `v` direction.
    pub v_lines: Vec<BezierSpline>,
    /// The object's boundary as a closed polygon (flattened to 0.1 px), instead of a mask.
    pub boundary: Option<Vec<DVec2>>,
}

impl Guides {
    /// Checks what every reader of guides must ensure: every coordinate is finite and a
    /// boundary encloses area (`|signed area| ≥ 1e-9` px²).
    pub fn check(&self) -> Result<(), MeshError> {
        let finite = self.corners.iter().flatten().all(|p| p.is_finite())
            && self.clicks.iter().all(|c| c.at.is_finite())
            && self.boundary.iter().flatten().all(|p| p.is_finite());
        if !finite {
            return Err(MeshError::Guides("a coordinate is not finite".into()));
        }
        if let Some(b) = &self.boundary {
            if crate::signed_area(b).abs() < 1e-9 {
                return Err(MeshError::Guides(
                    "the boundary encloses no area (or crosses itself so that its parts \
                     cancel, as a figure eight's do: draw it without crossing)"
                        .into(),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_refuses_non_finite_points_and_flat_boundaries() {
        assert!(Guides::default().check().is_ok());
        let g = Guides {
            clicks: vec![Click {
                at: DVec2::new(f64::NAN, 1.0),
                kind: LineKind::U,
            }],
            ..Guides::default()
        };
        assert!(matches!(g.check(), Err(MeshError::Guides(m)) if m.contains("not finite")));
        let flat = Guides {
            boundary: Some(vec![DVec2::ZERO, DVec2::X, DVec2::new(2.0, 0.0)]),
            ..Guides::default()
        };
        assert!(matches!(flat.check(), Err(MeshError::Guides(m)) if m.contains("no area")));
        let square = Guides {
            boundary: Some(vec![DVec2::ZERO, DVec2::X, DVec2::ONE, DVec2::Y]),
            ..Guides::default()
        };
        assert!(square.check().is_ok());
    }
}
