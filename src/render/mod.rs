//! The wgpu renderer, shared by the viewer and `meshseg render`: faces in class colours or a
//! colour map, flat / Gouraud / MVC-Phong shading, wireframe, a highlighted face, and a face-id
//! target for picking. It knows nothing of egui: it draws into its own offscreen targets
//! ([`Offscreen`]) or into any render pass with matching formats ([`Renderer::paint`]).

pub mod camera;
pub mod colormap;
pub mod gpu;
pub mod offscreen;
pub mod renderer;
pub mod scene;

use std::fmt;
use std::str::FromStr;

pub use camera::{Camera, UpAxis, ViewAngle};
pub use gpu::Gpu;
pub use offscreen::{Image, Offscreen, Shot};
pub use renderer::Renderer;
pub use scene::Scene;

use crate::analysis::{Analysis, Scalars};
use crate::mesh::FaceId;

/// How faces are lit (method.md §8).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Shading {
    /// One normal per face.
    Flat,
    /// Lighting at the vertices, interpolated.
    Gouraud,
    /// Per fragment, the normal interpolated with mean value coordinates over the face's own
    /// polygon (Phong shading on triangles).
    #[default]
    Phong,
}

/// What colours the faces.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum ColourMode {
    /// The segmentation class, in the paper's colours.
    #[default]
    Class = 0,
    /// Face curvature on the diverging map.
    FaceCurvature = 1,
    /// Vertex mean sectional curvature on the diverging map, interpolated across faces.
    VertexCurvature = 2,
    /// One material colour.
    Plain = 3,
    /// The HK baseline's classes (method.md §7), in the same colours: where it and the paper's
    /// method disagree.
    HkClass = 4,
    /// Each patch (connected faces of one class) in a colour of its own: how finely a
    /// threshold cuts the surface up.
    Patch = 5,
    /// The HK baseline's Gaussian curvature K per face on the diverging map.
    HkGaussian = 6,
    /// The HK baseline's mean curvature H per face on the diverging map.
    HkMean = 7,
}

impl ColourMode {
    /// The shader's colouring: HK classes are drawn as classes are, and HK's curvatures as
    /// face curvature is, from other face values.
    pub fn shader_mode(self) -> u32 {
        match self {
            ColourMode::HkClass => ColourMode::Class as u32,
            ColourMode::HkGaussian | ColourMode::HkMean => ColourMode::FaceCurvature as u32,
            m => m as u32,
        }
    }

    /// Whether faces are coloured on the diverging map (by [`ColourMode::values`]).
    pub fn is_map(self) -> bool {
        matches!(
            self,
            ColourMode::FaceCurvature
                | ColourMode::VertexCurvature
                | ColourMode::HkGaussian
                | ColourMode::HkMean
        )
    }

    /// The values a colour-map mode draws (`None` for the others).
    pub fn values(self, analysis: &Analysis) -> Option<&Scalars> {
        match self {
            ColourMode::FaceCurvature => Some(&analysis.face_curvature),
            ColourMode::VertexCurvature => Some(&analysis.sectional.paper.mean),
            ColourMode::HkGaussian => Some(&analysis.hk.face_gaussian),
            ColourMode::HkMean => Some(&analysis.hk.face_mean),
            _ => None,
        }
    }

    /// The power of a length that the drawn values' unit is the inverse of: 2 for Gaussian
    /// curvature, 1 for every other curvature. Values and range go to the GPU in scene units
    /// by it, which keeps them within f32's range whatever the mesh's scale.
    pub fn length_power(self) -> i32 {
        match self {
            ColourMode::HkGaussian => 2,
            _ => 1,
        }
    }
}

/// How the wireframe's edges are coloured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum EdgeColouring {
    /// All dark.
    #[default]
    Plain,
    /// By the sign of their cross curvature: blue convex, red concave, grey flat or undefined.
    Sign,
}

/// Blinn-Phong coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lighting {
    pub ambient: f32,
    pub diffuse: f32,
    pub specular: f32,
    pub shininess: f32,
}

impl Default for Lighting {
    fn default() -> Self {
        Lighting {
            ambient: 0.25,
            diffuse: 0.75,
            specular: 0.25,
            shininess: 48.0,
        }
    }
}

/// Everything about a frame that is not geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrawSettings {
    pub shading: Shading,
    pub colour: ColourMode,
    pub lighting: Lighting,
    /// Half-range of the colour map, in the mesh's curvature units (values at ±range reach the
    /// map's ends).
    pub range: f64,
    /// The classes' threshold τ: edges coloured by sign are flat within ±τ, as the classes and
    /// the inspector count them.
    pub tau: f64,
    pub plain_colour: [f32; 3],
    pub wireframe: bool,
    pub edge_colouring: EdgeColouring,
    pub highlight: Option<FaceId>,
    /// sRGB background.
    pub background: [f32; 3],
}

impl Default for DrawSettings {
    fn default() -> Self {
        DrawSettings {
            shading: Shading::Phong,
            colour: ColourMode::Class,
            lighting: Lighting::default(),
            range: 1.0,
            tau: 0.0,
            plain_colour: [0.8, 0.78, 0.72],
            wireframe: false,
            edge_colouring: EdgeColouring::Plain,
            highlight: None,
            background: [0.16, 0.17, 0.19],
        }
    }
}

/// Why nothing could be drawn.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RenderError {
    #[error(
        "no GPU adapter found ({0}); on Linux, Mesa's software renderers work: \
         install mesa-vulkan-drivers (lavapipe) or libegl-mesa0 (llvmpipe)"
    )]
    NoAdapter(String),
    #[error("the GPU device could not be created: {0}")]
    Device(String),
    #[error(
        "WGPU_BACKEND={asked}: '{unknown}' is no backend wgpu knows (vulkan, gl, metal, dx12, \
         webgpu, or a comma-separated list of them)"
    )]
    UnknownBackend { asked: String, unknown: String },
    #[error(
        "WGPU_BACKEND is set but empty, which leaves wgpu no backend: unset it, or name one \
         (vulkan, gl, metal, dx12, webgpu)"
    )]
    EmptyBackend,
    #[error("no GPU adapter found: WGPU_BACKEND={asked} names no backend this build has ({built})")]
    BackendNotBuilt { asked: String, built: String },
    #[error("reading the picture back from the GPU failed: {0}")]
    Readback(String),
    #[error("the picture size {0}x{1} is not between 1x1 and the adapter's limit {2}")]
    Size(u32, u32, u32),
    #[error(
        "{what} would take {bytes} bytes of GPU memory in one buffer, past the {limit} bytes \
         this device allows"
    )]
    TooLarge {
        what: &'static str,
        bytes: u64,
        limit: u64,
    },
    #[error("this GPU cannot draw meshes: {0}")]
    Unsupported(String),
    #[error(
        "{what} would take {bytes} bytes of GPU memory, more than this device could give: {reason}"
    )]
    OutOfMemory {
        what: &'static str,
        bytes: u64,
        reason: String,
    },
    #[error("{what} could not be made: {reason}")]
    Invalid { what: &'static str, reason: String },
    #[error(
        "the device gave back its {0}x{1} picture undrawn, as GL does with targets it could not \
         make: try a smaller picture"
    )]
    Undrawn(u32, u32),
    #[error("the picture takes {0} bytes of memory, more than this process could get")]
    PictureMemory(u64),
}

/// `make`'s result, or an error where the device could not give it the `bytes` it takes (wgpu's
/// answer to that is an error its default handler panics on).
pub(crate) fn held<T>(
    device: &wgpu::Device,
    what: &'static str,
    bytes: u64,
    make: impl FnOnce() -> T,
) -> Result<T, RenderError> {
    let memory = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    // Views of a texture that could not be made are invalid too; any other validation error
    // is told as it is.
    let views = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let made = make();
    let invalid = pollster::block_on(views.pop());
    match (pollster::block_on(memory.pop()), invalid) {
        (None, None) => Ok(made),
        (Some(e), _) => Err(RenderError::OutOfMemory {
            what,
            bytes,
            reason: e.to_string(),
        }),
        (None, Some(e)) => Err(RenderError::Invalid {
            what,
            reason: e.to_string(),
        }),
    }
}

macro_rules! named {
    ($t:ty, $what:literal, $($v:path => $n:literal),+) => {
        impl $t {
            pub fn name(self) -> &'static str {
                match self { $($v => $n),+ }
            }
        }
        impl fmt::Display for $t {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.name())
            }
        }
        impl FromStr for $t {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                $(if s == $n { return Ok($v); })+
                Err(format!(concat!("unknown ", $what, " '{}' ({})"), s, [$($n),+].join(", ")))
            }
        }
    };
}

named!(Shading, "shading", Shading::Flat => "flat", Shading::Gouraud => "gouraud", Shading::Phong => "phong");
named!(
    ColourMode,
    "colour mode",
    ColourMode::Class => "class",
    ColourMode::FaceCurvature => "face-curvature",
    ColourMode::VertexCurvature => "vertex-curvature",
    ColourMode::Plain => "plain",
    ColourMode::HkClass => "hk-class",
    ColourMode::Patch => "patch",
    ColourMode::HkGaussian => "hk-gaussian",
    ColourMode::HkMean => "hk-mean"
);
