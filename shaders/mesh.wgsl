// The mesh pipelines: one vertex stage that pulls triangles from storage buffers, and one
// fragment entry point per shading mode (flat, Gouraud, MVC-Phong) plus the face-id target.
// `common.wgsl` (the uniforms) is prepended by the renderer.

// Per vertex: position (3), normal (3), vertex value (1).
@group(0) @binding(1) var<storage, read> verts: array<f32>;
// Per triangle: three vertices and the face it belongs to.
@group(0) @binding(2) var<storage, read> tris: array<u32>;
// Per face: normal (3, f32 bits), first corner, corner count.
@group(0) @binding(3) var<storage, read> faces: array<u32>;
// Per face: class index or f32 bits of the face value (the only data a colour change uploads).
@group(0) @binding(4) var<storage, read> face_values: array<u32>;
// The faces' vertex lists, for MVC over the whole polygon.
@group(0) @binding(5) var<storage, read> corners: array<u32>;

const VERT: u32 = 7u;
const FACE: u32 = 5u;

fn position(v: u32) -> vec3<f32> {
    return vec3<f32>(verts[VERT * v], verts[VERT * v + 1u], verts[VERT * v + 2u]);
}

fn vertex_normal(v: u32) -> vec3<f32> {
    return vec3<f32>(verts[VERT * v + 3u], verts[VERT * v + 4u], verts[VERT * v + 5u]);
}

fn face_normal(f: u32) -> vec3<f32> {
    return vec3<f32>(
        bitcast<f32>(faces[FACE * f]),
        bitcast<f32>(faces[FACE * f + 1u]),
        bitcast<f32>(faces[FACE * f + 2u]),
    );
}

// The exact sRGB curve, as the CPU side uses it.
fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let lo = c / 12.92;
    let hi = pow((c + vec3<f32>(0.055)) / 1.055, vec3<f32>(2.4));
    return select(hi, lo, c <= vec3<f32>(0.04045));
}

// A diverging map, red (negative, concave) through near-white to blue (positive, convex), so
// that it agrees with the class colours; `t` in [-1, 1].
fn diverging(t: f32) -> vec3<f32> {
    let x = clamp(t, -1.0, 1.0) * 2.0 + 2.0;
    var stops = array<vec3<f32>, 5>(
        vec3<f32>(0.70, 0.09, 0.17),
        vec3<f32>(0.94, 0.55, 0.40),
        vec3<f32>(0.95, 0.95, 0.95),
        vec3<f32>(0.42, 0.66, 0.82),
        vec3<f32>(0.13, 0.35, 0.67),
    );
    let i = u32(min(floor(x), 3.0));
    return srgb_to_linear(mix(stops[i], stops[i + 1u], x - f32(i)));
}

fn albedo(face: u32, vertex_value: vec2<f32>) -> vec3<f32> {
    var c: vec3<f32>;
    switch u.mode.x {
        case 0u: {
            c = u.palette[min(face_values[face], 4u)].rgb;
        }
        case 1u: {
            let bits = face_values[face];
            if bits == UNDEFINED {
                c = u.undefined_colour.rgb;
            } else {
                c = diverging(bitcast<f32>(bits) / u.range.x);
            }
        }
        case 2u: {
            // (value × defined, defined), interpolated: undefined where a corner is.
            if vertex_value.y < 0.999 {
                c = u.undefined_colour.rgb;
            } else {
                c = diverging(vertex_value.x / vertex_value.y / u.range.x);
            }
        }
        case 5u: {
            // The patch's colour, sRGB bytes packed low to high.
            let w = face_values[face];
            let rgb = vec3<f32>(f32(w & 0xffu), f32((w >> 8u) & 0xffu), f32((w >> 16u) & 0xffu));
            c = srgb_to_linear(rgb / 255.0);
        }
        default: {
            c = u.plain.rgb;
        }
    }
    if u.mode.y == face + 1u {
        c = mix(c, u.highlight_colour.rgb, u.highlight_colour.a);
    }
    return c;
}

// Blinn-Phong with a headlight: light and view both from the eye, so the half vector is the view
// vector. Two-sided: a normal facing away from the eye is flipped. Without a normal (a face
// whose own is zero, as a bow tie's is, or a vertex without one) it is lit as if it faced the
// eye, with no highlight, which it has no normal to place: WGSL leaves the normalising of a
// zero vector undefined.
fn lighting(n_in: vec3<f32>, world: vec3<f32>) -> vec2<f32> {
    if dot(n_in, n_in) == 0.0 {
        return vec2<f32>(1.0, 0.0);
    }
    let v = normalize(u.eye.xyz - world);
    var n = normalize(n_in);
    if dot(n, v) < 0.0 {
        n = -n;
    }
    let ndv = max(dot(n, v), 0.0);
    return vec2<f32>(ndv, pow(ndv, u.light.w));
}

fn shade(base: vec3<f32>, terms: vec2<f32>) -> vec4<f32> {
    let c = base * (u.light.x + u.light.y * terms.x) + vec3<f32>(u.light.z * terms.y);
    return vec4<f32>(c, 1.0);
}

struct VsOut {
    // Invariant: MVC-Phong's pass after the depth pass tests for the very same depth.
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) @interpolate(flat) face: u32,
    @location(3) vertex_value: vec2<f32>,
    // Gouraud's lighting terms at the vertex.
    @location(4) light: vec2<f32>,
};

@vertex
fn vs_mesh(@builtin(vertex_index) vi: u32) -> VsOut {
    let t = vi / 3u;
    let v = tris[4u * t + vi % 3u];
    let p = position(v);
    let n = vertex_normal(v);
    let value = verts[VERT * v + 6u];
    var out: VsOut;
    out.clip = u.view_proj * vec4<f32>(p, 1.0);
    out.world = p;
    out.normal = n;
    out.face = tris[4u * t + 3u];
    if bitcast<u32>(value) == UNDEFINED {
        out.vertex_value = vec2<f32>(0.0, 0.0);
    } else {
        out.vertex_value = vec2<f32>(value, 1.0);
    }
    if dot(n, n) > 0.0 {
        out.light = lighting(n, p);
    } else {
        out.light = lighting(face_normal(out.face), p);
    }
    return out;
}

@fragment
fn fs_flat(in: VsOut) -> @location(0) vec4<f32> {
    return shade(albedo(in.face, in.vertex_value), lighting(face_normal(in.face), in.world));
}

@fragment
fn fs_gouraud(in: VsOut) -> @location(0) vec4<f32> {
    return shade(albedo(in.face, in.vertex_value), in.light);
}

// tan(α/2) of the angle at the fragment between corners a and b (relative vectors), signed by
// the face normal so that non-convex polygons work: |a×b| / (|a||b| + a·b). A face without a
// normal (a quad that crosses itself) takes method.md's unsigned |a×b|: signed by a zero
// normal, every weight was 0 and its vertex normals were lost.
fn tan_half(a: vec3<f32>, b: vec3<f32>, nf: vec3<f32>) -> f32 {
    let c = cross(a, b);
    let sine = select(length(c), dot(c, nf), dot(nf, nf) > 0.0);
    return sine / max(length(a) * length(b) + dot(a, b), 1e-30);
}

// The normal at `x` interpolated from the vertex normals with the mean value coordinates of
// `x` over the face's own polygon (method.md §8).
fn mvc_normal(face: u32, x: vec3<f32>) -> vec3<f32> {
    let nf = face_normal(face);
    let first = faces[FACE * face + 3u];
    let count = faces[FACE * face + 4u];
    let last = position(corners[first + count - 1u]) - x;
    var a = position(corners[first]) - x;
    var t_prev = tan_half(last, a, nf);
    var sum = vec3<f32>(0.0);
    for (var i = 0u; i < count; i++) {
        let vi = corners[first + i];
        let next = corners[first + (i + 1u) % count];
        let b = position(next) - x;
        let r = length(a);
        if r < 1e-7 {
            return vertex_normal(vi);
        }
        // On an edge the coordinates reduce to linear interpolation along it.
        let along = length(a) * length(b) + dot(a, b);
        if along < 1e-6 * length(a) * length(b) {
            let s = r / (r + length(b));
            return mix(vertex_normal(vi), vertex_normal(next), s);
        }
        let t = tan_half(a, b, nf);
        sum += (t_prev + t) / r * vertex_normal(vi);
        t_prev = t;
        a = b;
    }
    return sum;
}

// Mean value coordinates cost a pass over the polygon per fragment: past this many corners
// (a 20000-gon took minutes a frame on a software adapter) the normal is interpolated over
// the rasterised triangles instead, Phong's way.
const MVC_MAX_CORNERS: u32 = 256u;

@fragment
fn fs_phong(in: VsOut) -> @location(0) vec4<f32> {
    var n: vec3<f32>;
    let count = faces[FACE * in.face + 4u];
    if count == 3u || count > MVC_MAX_CORNERS {
        // On a triangle the mean value coordinates are the barycentric ones.
        n = in.normal;
    } else {
        n = mvc_normal(in.face, in.world);
    }
    if dot(n, n) <= 0.0 {
        n = face_normal(in.face);
    }
    return shade(albedo(in.face, in.vertex_value), lighting(n, in.world));
}

// The depth pass before MVC-Phong on polygons, whose colour is not written.
@fragment
fn fs_depth() -> @location(0) vec4<f32> {
    return vec4<f32>(0.0);
}

@fragment
fn fs_pick(in: VsOut) -> @location(0) u32 {
    return in.face + 1u;
}
