//! The gradient mesh model (paper Sec. 3.1): control points, the mesh of Ferguson
//! patches they define, its construction from a surface with monotone colour derivatives,
//! exact mesh-line insertion, a mesh with its boundary ([`MeshObject`]) and several meshes
//! on a canvas ([`Artwork`]).

mod artwork;
mod construct;
mod insert;
mod interpolate;
mod mesh;
mod monotone;
mod object;
mod point;

pub use self::artwork::Artwork;
pub use self::interpolate::{check_topology, interpolate, interpolate_artwork, TopologyMismatch};
pub use self::mesh::GradientMesh;
pub use self::monotone::monotone_slopes;
pub use self::object::MeshObject;
pub use self::point::ControlPoint;
