//! meshseg: convex / concave / saddle segmentation of polygon meshes after Kim & Kim,
//! "Mesh Segmentation Based on Local Geometric Properties".
//!
//! The pipeline, one module per stage: [`io`] loads a [`mesh::Mesh`], [`mesh::Topology`] adds
//! connectivity, [`analysis`] measures normals and curvatures, and
//! [`analysis::segmentation`] classifies faces. [`shapes`] makes analytic test surfaces with
//! exact normals and curvatures, which [`validate`] scores the methods against.

pub mod analysis;
#[cfg(feature = "viewer")]
pub mod app;
pub mod cli;
pub mod io;
pub mod mesh;
pub mod numeric;
pub mod pipeline;
#[cfg(feature = "render")]
pub mod render;
pub mod shapes;
pub mod tables;
pub mod validate;
