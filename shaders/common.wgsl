// The uniform block every pipeline shares; the renderer prepends this file to each shader.

struct Uniforms {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // ambient, diffuse, specular, shininess
    light: vec4<f32>,
    plain: vec4<f32>,
    undefined_colour: vec4<f32>,
    highlight_colour: vec4<f32>,
    // x: half-range of the colour map (values at ±x reach the ends), y + z: τ as a pair of
    // f32 (hi + lo), within which an edge coloured by sign is flat
    range: vec4<f32>,
    // x: colour mode (0 class, 1 face curvature, 2 vertex curvature, 3 plain, 5 patch),
    // y: highlighted face + 1 (0: none), z: edge colouring (0 plain wire, 1 by sign)
    mode: vec4<u32>,
    wire: vec4<f32>,
    palette: array<vec4<f32>, 5>,
};

@group(0) @binding(0) var<uniform> u: Uniforms;

// The bit pattern of an undefined value (a quiet NaN the CPU writes).
const UNDEFINED: u32 = 0x7fc00000u;
