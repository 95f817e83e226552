//! meshseg: convex / concave / saddle segmentation of polygon meshes after Kim & Kim,
//! "Mesh Segmentation Based on Local Geometric Properties".
//!
//! The pipeline, one module per stage: [`io`] loads a [`mesh::Mesh`], [`mesh::Topology`] adds
//! connectivity, [`analysis`] measures normals and curvatures, and
//! [`analysis::segmentation`] classifies faces.

pub mod io;
pub mod mesh;
pub mod shapes;
