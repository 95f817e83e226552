// Polygon edges as lines: the wireframe (the faces' own edges, not the triangulation's
// diagonals), optionally coloured by the sign of their cross curvature, and a highlighted face's
// edges.
// `common.wgsl` (the uniforms) is prepended by the renderer.

@group(0) @binding(1) var<storage, read> verts: array<f32>;
// Per edge: its two vertices and its cross curvature as two f32, hi + lo (their bits).
const EDGE: u32 = 4u;
@group(0) @binding(2) var<storage, read> edges: array<u32>;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) colour: vec4<f32>,
};

// Whether the pair x = (hi, lo) is above y = (hi, lo): by its hi, or by its lo where the two
// round to one f32 (the classes compare in f64).
fn above(x: vec2<f32>, y: vec2<f32>) -> bool {
    return x.x > y.x || (x.x == y.x && x.y > y.y);
}

// `by_sign`: 0 plain wire colour, 1 blue convex (κ > τ) / red concave (κ < −τ) / grey flat or
// undefined.
fn edge_colour(e: u32, by_sign: u32) -> vec4<f32> {
    if by_sign == 0u {
        return u.wire;
    }
    let bits = edges[EDGE * e + 2u];
    if bits == UNDEFINED {
        return u.undefined_colour;
    }
    let k = vec2<f32>(bitcast<f32>(bits), bitcast<f32>(edges[EDGE * e + 3u]));
    let tau = u.range.yz;
    if above(k, tau) {
        return u.palette[0];
    }
    if above(-tau, k) {
        return u.palette[2];
    }
    return u.palette[4];
}

fn pull(vi: u32, by_sign: u32) -> VsOut {
    let e = vi / 2u;
    let v = edges[EDGE * e + vi % 2u];
    let p = vec3<f32>(verts[7u * v], verts[7u * v + 1u], verts[7u * v + 2u]);
    var out: VsOut;
    out.clip = u.view_proj * vec4<f32>(p, 1.0);
    out.colour = edge_colour(e, by_sign);
    return out;
}

@vertex
fn vs_wire(@builtin(vertex_index) vi: u32) -> VsOut {
    return pull(vi, u.mode.z);
}

@vertex
fn vs_highlight(@builtin(vertex_index) vi: u32) -> VsOut {
    return pull(vi, 1u);
}

@fragment
fn fs_lines(in: VsOut) -> @location(0) vec4<f32> {
    return in.colour;
}
