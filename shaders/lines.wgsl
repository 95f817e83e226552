// Polygon edges as lines: the wireframe (the faces' own edges, not the triangulation's
// diagonals), optionally coloured by the sign of their cross curvature, and a highlighted face's
// edges.
// `common.wgsl` (the uniforms) is prepended by the renderer.

@group(0) @binding(1) var<storage, read> verts: array<f32>;
// Per edge: its two vertices and the f32 bits of its cross curvature.
@group(0) @binding(2) var<storage, read> edges: array<u32>;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) colour: vec4<f32>,
};

// `by_sign`: 0 plain wire colour, 1 blue convex (κ > τ) / red concave (κ < −τ) / grey flat or
// undefined.
fn edge_colour(bits: u32, by_sign: u32) -> vec4<f32> {
    if by_sign == 0u {
        return u.wire;
    }
    if bits == UNDEFINED {
        return u.undefined_colour;
    }
    let k = bitcast<f32>(bits);
    if k > u.range.y {
        return u.palette[0];
    }
    if k < -u.range.y {
        return u.palette[2];
    }
    return u.palette[4];
}

fn pull(vi: u32, by_sign: u32) -> VsOut {
    let e = vi / 2u;
    let v = edges[3u * e + vi % 2u];
    let p = vec3<f32>(verts[7u * v], verts[7u * v + 1u], verts[7u * v + 2u]);
    var out: VsOut;
    out.clip = u.view_proj * vec4<f32>(p, 1.0);
    out.colour = edge_colour(edges[3u * e + 2u], by_sign);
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
