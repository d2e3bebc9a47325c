//! Objects to initial meshes (paper Sec. 4.3, `docs/init.md`): an object's boundary traced,
//! smoothed, split into four sides and fitted with Bézier splines ([`boundary`]), the Coons
//! patch they bound divided into a mesh and coloured from the foreground estimate
//! ([`initial_object_with`]), and several objects in paint order from masks or a label
//! image ([`initial_objects`], [`masks_from_labels`]).

pub mod boundary;
mod guides;
mod options;
mod regions;
mod several;
mod single;
pub mod split;

pub use self::guides::{Click, Guides, LineKind};
pub use self::options::{
    InitOptions, InitWarning, Initial, ObjectSource, Part, MAX_GRID_SIDE, MINOR_FOLD,
    MINOR_SIDE_ERROR,
};
pub use self::regions::{
    contrast_gain, region_masks, Detail, RegionMasks, RegionOptions, CONTRAST_RANGE,
    MAX_CONTRAST_GAIN,
};
pub use self::several::{initial_objects, masks_from_labels};
pub(crate) use self::several::{initial_objects_from, LabelMap, PlacedMask, OBJECT_MARGIN};
pub(crate) use self::single::grid_for_extent;
pub use self::single::{
    initial_mesh, initial_object, initial_object_with, polygon_mask, CORNER_ZONE,
};
pub(crate) use self::split::initial_parts;
