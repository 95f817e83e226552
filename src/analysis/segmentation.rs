//! Face classes from the signs of their edges' curvatures (method.md §6).
//!
//! Input: topology, a per-edge curvature and a threshold `τ ≥ 0`. Output: a class per face. An
//! edge counts `+` above `τ`, `−` below `−τ`, and nothing otherwise (undefined edges included).
//! This is the only stage a change of `τ` reruns.

use std::fmt;

use rayon::prelude::*;

use super::Scalars;
use crate::mesh::{FaceId, Topology};

/// The five face classes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Class {
    /// Only convex edges.
    Convex = 0,
    /// Only concave edges.
    Concave = 1,
    /// Both, at least as many convex as concave (`++−` on a triangle).
    SaddleConvex = 2,
    /// Both, more concave than convex (`+−−`).
    SaddleConcave = 3,
    /// No signed edge.
    Flat = 4,
}

impl Class {
    pub const ALL: [Class; 5] = [
        Class::Convex,
        Class::Concave,
        Class::SaddleConvex,
        Class::SaddleConcave,
        Class::Flat,
    ];

    /// The name used in the CLI, the CSVs and the JSON report.
    pub fn name(self) -> &'static str {
        match self {
            Class::Convex => "convex",
            Class::Concave => "concave",
            Class::SaddleConvex => "saddle_convex",
            Class::SaddleConcave => "saddle_concave",
            Class::Flat => "flat",
        }
    }

    /// The paper's colours (Fig. 9): blue, white, red, yellow; grey for flat.
    pub fn colour(self) -> [u8; 3] {
        match self {
            Class::Convex => [40, 90, 220],
            Class::Concave => [255, 255, 255],
            Class::SaddleConvex => [220, 40, 40],
            Class::SaddleConcave => [245, 215, 40],
            Class::Flat => [140, 140, 140],
        }
    }

    pub fn is_saddle(self) -> bool {
        matches!(self, Class::SaddleConvex | Class::SaddleConcave)
    }

    /// [`Class::from_signs`]'s rule for the class (method.md §6), for `p` convex and `n` concave
    /// edges.
    pub fn rule(self) -> &'static str {
        match self {
            Class::Convex => "p > 0, n = 0",
            Class::Concave => "n > 0, p = 0",
            Class::SaddleConvex => "p > 0, n > 0, p ≥ n",
            Class::SaddleConcave => "p > 0, n > 0, p < n",
            Class::Flat => "p = 0, n = 0",
        }
    }

    /// The class of a face with `plus` convex and `minus` concave edges.
    #[inline]
    pub fn from_signs(plus: u32, minus: u32) -> Class {
        match (plus > 0, minus > 0) {
            (true, false) => Class::Convex,
            (false, true) => Class::Concave,
            (true, true) if plus >= minus => Class::SaddleConvex,
            (true, true) => Class::SaddleConcave,
            (false, false) => Class::Flat,
        }
    }
}

impl fmt::Display for Class {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The class of every face for threshold `tau`.
pub fn classify(topo: &Topology, edge: &Scalars, tau: f64) -> Vec<Class> {
    (0..topo.face_count())
        .into_par_iter()
        .with_min_len(8192)
        .map(|f| {
            let (mut plus, mut minus) = (0, 0);
            for h in topo.face_halfedges(FaceId(f as u32)) {
                if let Some(k) = edge.get(topo.edge(h).idx()) {
                    if k > tau {
                        plus += 1;
                    } else if k < -tau {
                        minus += 1;
                    }
                }
            }
            Class::from_signs(plus, minus)
        })
        .collect()
}

/// Faces per class, in [`Class::ALL`] order.
pub fn class_counts(classes: &[Class]) -> [usize; 5] {
    let mut c = [0; 5];
    for &k in classes {
        c[k as usize] += 1;
    }
    c
}
