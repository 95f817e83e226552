//! Helpers shared by the tests: unique temporary files, small glTF scenes and PLY
//! files, a grid, a sphere, a seeded generator.

// Each test crate that includes this module uses its own part of it.
#![allow(dead_code)]

use std::path::PathBuf;

use meshseg::mesh::Mesh;
use meshseg::shapes::{self, GenerateOptions, Shape};
use std::sync::atomic::{AtomicUsize, Ordering};

static COUNTER: AtomicUsize = AtomicUsize::new(0);

/// Writes `bytes` to a fresh file in the temporary folder whose name ends with `name` (the
/// extension picks the format) and returns its path.
pub fn temp_file(name: &str, bytes: &[u8]) -> PathBuf {
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("meshseg-io-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{n}-{name}"));
    std::fs::write(&path, bytes).unwrap();
    path
}

/// Positions of a unit square (two triangles, u16 indices) followed by the index bytes.
pub fn square_buffer() -> (Vec<u8>, usize) {
    let mut b = Vec::new();
    for v in [
        [0.0f32, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ] {
        for x in v {
            b.extend_from_slice(&x.to_le_bytes());
        }
    }
    let positions_len = b.len();
    for i in [0u16, 1, 2, 0, 2, 3] {
        b.extend_from_slice(&i.to_le_bytes());
    }
    (b, positions_len)
}

/// A glTF document: the square as an indexed primitive, the same positions as a non-indexed
/// triangle and as points (skipped), under a parent node (translation) and child (scale).
pub fn square_json(buffer_uri: Option<&str>, len: usize, positions_len: usize) -> String {
    let uri = buffer_uri.map_or(String::new(), |u| format!("\"uri\": \"{u}\", "));
    format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "scene": 0,
  "scenes": [{{"nodes": [0]}}],
  "nodes": [
    {{"translation": [10, 20, 30], "children": [1]}},
    {{"scale": [2, 3, 4], "mesh": 0}}
  ],
  "meshes": [{{"primitives": [
    {{"attributes": {{"POSITION": 0}}, "indices": 1}},
    {{"attributes": {{"POSITION": 2}}}},
    {{"attributes": {{"POSITION": 0}}, "mode": 0}}
  ]}}],
  "buffers": [{{{uri}"byteLength": {len}}}],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": {positions_len}}},
    {{"buffer": 0, "byteOffset": {positions_len}, "byteLength": 12}}
  ],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
      "min": [0, 0, 0], "max": [1, 1, 0]}},
    {{"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}},
    {{"bufferView": 0, "byteOffset": 12, "componentType": 5126, "count": 3, "type": "VEC3",
      "min": [0, 0, 0], "max": [1, 1, 0]}}
  ]
}}"#
    )
}

/// A GLB container around `json` and `bin`, each chunk padded to 4 bytes.
pub fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = b"glTF".to_vec();
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    out.extend_from_slice(&(b.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&b);
    out
}

/// A GLB whose two triangles' positions are sparse: the first replaces vertex 2 of the
/// square's positions (a buffer view underneath), the second has no buffer view (zeros
/// underneath) and replaces all three of its vertices.
pub fn sparse_glb(replaced: u8) -> Vec<u8> {
    let mut b = Vec::new();
    let f32s = |b: &mut Vec<u8>, v: &[f32]| v.iter().for_each(|x| b.extend(x.to_le_bytes()));
    f32s(&mut b, &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0]); // 0..36: base
    f32s(&mut b, &[1.0, 1.0, 5.0]); // 36..48: the replacement for vertex 2
    f32s(&mut b, &[0.0, 0.0, 1.0, 2.0, 0.0, 1.0, 0.0, 2.0, 1.0]); // 48..84: second triangle
    b.extend([replaced, 0, 0, 0]); // 84..88: sparse index (u8) and padding
    b.extend([0u16, 1, 2].iter().flat_map(|i| i.to_le_bytes())); // 88..94: sparse indices (u16)
    let json = format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0}}],
  "meshes": [{{"primitives": [
    {{"attributes": {{"POSITION": 0}}}},
    {{"attributes": {{"POSITION": 1}}}}
  ]}}],
  "buffers": [{{"byteLength": {}}}],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 36}},
    {{"buffer": 0, "byteOffset": 36, "byteLength": 48}},
    {{"buffer": 0, "byteOffset": 84, "byteLength": 10}}
  ],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
      "min": [0, 0, 0], "max": [1, 1, 5],
      "sparse": {{"count": 1, "indices": {{"bufferView": 2, "componentType": 5121}},
                 "values": {{"bufferView": 1}}}}}},
    {{"componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 1], "max": [2, 2, 1],
      "sparse": {{"count": 3, "indices": {{"bufferView": 2, "byteOffset": 4, "componentType": 5123}},
                 "values": {{"bufferView": 1, "byteOffset": 12}}}}}}
  ]
}}"#,
        b.len()
    );
    glb(&json, &b)
}

/// The unit cube's six faces as quads, outward, over its corners numbered `x + 2y + 4z`.
pub const CUBE_QUADS: [[u32; 4]; 6] = [
    [0, 2, 3, 1],
    [4, 5, 7, 6],
    [0, 1, 5, 4],
    [2, 6, 7, 3],
    [0, 4, 6, 2],
    [1, 3, 7, 5],
];

/// A binary PLY of `positions` and `faces` with properties around the ones read: vertices
/// `float x y z, uchar red, float nx` (z at `z`), faces `uchar flags, list uchar int
/// vertex_indices, float quality`. Returns the bytes and where the body starts.
pub fn binary_ply(
    positions: &[[f32; 3]],
    faces: &[Vec<i32>],
    big_endian: bool,
) -> (Vec<u8>, usize) {
    let mut b = format!(
        "ply\nformat binary_{}_endian 1.0\ncomment around the read properties\n\
         element vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
         property uchar red\nproperty float nx\nelement face {}\nproperty uchar flags\n\
         property list uchar int vertex_indices\nproperty float quality\nend_header\n",
        if big_endian { "big" } else { "little" },
        positions.len(),
        faces.len()
    )
    .into_bytes();
    let body = b.len();
    let f32s = |b: &mut Vec<u8>, x: f32| {
        b.extend_from_slice(&if big_endian {
            x.to_be_bytes()
        } else {
            x.to_le_bytes()
        })
    };
    for p in positions {
        for &x in p {
            f32s(&mut b, x);
        }
        b.push(7);
        f32s(&mut b, 0.5);
    }
    for f in faces {
        b.push(1);
        b.push(f.len() as u8);
        for &i in f {
            b.extend_from_slice(&if big_endian {
                i.to_be_bytes()
            } else {
                i.to_le_bytes()
            });
        }
        f32s(&mut b, 2.0);
    }
    (b, body)
}

/// A grid of `n × n` quads split into triangles, as positions and faces for [`binary_ply`].
pub fn grid_triangles(n: usize) -> (Vec<[f32; 3]>, Vec<Vec<i32>>) {
    let p = (0..=n)
        .flat_map(|j| (0..=n).map(move |i| [i as f32, j as f32, ((i * j) % 7) as f32 * 0.25]))
        .collect();
    let v = |i: usize, j: usize| (j * (n + 1) + i) as i32;
    let f = (0..n)
        .flat_map(|j| {
            (0..n).flat_map(move |i| {
                [
                    vec![v(i, j), v(i + 1, j), v(i + 1, j + 1)],
                    vec![v(i, j), v(i + 1, j + 1), v(i, j + 1)],
                ]
            })
        })
        .collect();
    (p, f)
}

/// A tiny deterministic generator, so that the fuzz cases are the same on every run.
pub struct XorShift(pub u64);

impl XorShift {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}

/// The generated unit sphere of about `faces` triangles.
pub fn sphere(faces: usize) -> Mesh {
    shapes::generate(
        Shape::Sphere,
        &GenerateOptions {
            faces,
            ..Default::default()
        },
    )
}

/// Writes `doc`'s report, JSON and four CSV tables, and panics on a number in them that is not
/// finite (undefined is `null` or empty), naming the line or field.
pub fn outputs_are_finite(doc: &meshseg::pipeline::Document) {
    use meshseg::tables;
    report_is_finite(&tables::text_report(doc));
    json_is_finite(&tables::json_summary(doc));
    let mut csv = Vec::new();
    tables::write_faces_csv(doc, &mut csv).expect("to memory");
    tables::write_edges_csv(doc, &mut csv).expect("to memory");
    tables::write_vertices_csv(doc, &mut csv).expect("to memory");
    tables::write_patches_csv(doc, &mut csv).expect("to memory");
    let csv = String::from_utf8(csv).expect("ASCII");
    if let Some(l) = csv.lines().find(|l| l.contains("NaN") || l.contains("inf")) {
        panic!("a number that is not finite in a CSV table: {l}");
    }
}

/// Panics on a token of the readable report that is not a finite number (`NaN`, `inf`, also
/// as a share, `NaN%`).
pub fn report_is_finite(report: &str) {
    let not_finite = |t: &str| ["NaN", "inf", "-inf"].contains(&t);
    if let Some(l) = report.lines().find(|l| {
        l.split(|c: char| c.is_whitespace() || ",;()%".contains(c))
            .any(not_finite)
    }) {
        panic!("a number that is not finite in the report: {l}");
    }
}

/// Panics on a `null` in the JSON summary that is not one of what may be undefined: a
/// statistic of no defined value, or a report field that is `None` or past f64's range by its
/// nature. The JSON writes a NaN as `null`, so a `null` anywhere else, however deep, is one.
pub fn json_is_finite(summary: &serde_json::Value) {
    use serde_json::Value;
    fn walk(path: &str, v: &Value) {
        match v {
            Value::Null => panic!("{path} is null"),
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    walk(&format!("{path}[{i}]"), x);
                }
            }
            Value::Object(m) => {
                for (k, x) in m {
                    walk(&format!("{path}.{k}"), x);
                }
            }
            _ => {}
        }
    }
    let Value::Object(fields) = summary else {
        panic!("the JSON summary is an object");
    };
    const MAY_BE_NULL: [&str; 4] = ["signed_volume", "genus", "boundary_loops", "surface_area"];
    for (key, value) in fields {
        match value {
            Value::Null => assert!(MAY_BE_NULL.contains(&key.as_str()), "{key} is null"),
            Value::Object(stats) if stats.contains_key("defined") => {
                let none_defined = stats["defined"] == 0;
                for (k, x) in stats {
                    if ["min", "max", "mean"].contains(&k.as_str()) {
                        assert_eq!(x.is_null(), none_defined, "{key}.{k}: {value}");
                    } else {
                        walk(&format!("{key}.{k}"), x);
                    }
                }
            }
            _ => walk(key, value),
        }
    }
}

/// Replaces the whitespace-delimited token of `bytes` around byte `at` by `word`.
pub fn swap_token(bytes: &mut Vec<u8>, at: usize, word: &[u8]) {
    let blank = |c: &u8| c.is_ascii_whitespace();
    let start = bytes[..at].iter().rposition(blank).map_or(0, |p| p + 1);
    let end = bytes[at..]
        .iter()
        .position(blank)
        .map_or(bytes.len(), |p| at + p);
    bytes.splice(start..end.max(start), word.iter().copied());
}

/// Panics unless each face's class is the one method.md §6's table gives the signs of its
/// edges' curvature `kappa` at `seg`'s threshold (counted here, not by the library's rule),
/// and the class counts are those of the classes.
pub fn classes_follow_edge_signs(
    topo: &meshseg::mesh::Topology,
    kappa: &meshseg::analysis::Scalars,
    seg: &meshseg::analysis::Segmentation,
) {
    use meshseg::analysis::Class;
    let mut counts = [0usize; 5];
    for (f, &got) in seg.classes.iter().enumerate() {
        let (mut plus, mut minus) = (0, 0);
        for h in topo.face_halfedges(meshseg::mesh::FaceId(f as u32)) {
            match kappa.get(topo.edge(h).idx()) {
                Some(k) if k > seg.tau => plus += 1,
                Some(k) if k < -seg.tau => minus += 1,
                _ => {}
            }
        }
        let class = match (plus, minus) {
            (0, 0) => Class::Flat,
            (_, 0) => Class::Convex,
            (0, _) => Class::Concave,
            (p, n) if p >= n => Class::SaddleConvex,
            _ => Class::SaddleConcave,
        };
        assert_eq!(got, class, "face {f}: {plus}+ {minus}- at τ = {}", seg.tau);
        counts[class as usize] += 1;
    }
    assert_eq!(seg.counts, counts);
}

/// `mesh`'s triangles as binary STL, corners as f32.
pub fn binary_stl(mesh: &Mesh) -> Vec<u8> {
    let tris: Vec<&[u32]> = mesh.faces().filter(|f| f.len() == 3).collect();
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        b.extend_from_slice(&[0u8; 12]);
        for &v in t {
            for x in mesh.positions()[v as usize].to_array() {
                b.extend_from_slice(&(x as f32).to_le_bytes());
            }
        }
        b.extend_from_slice(&[0, 0]);
    }
    b
}

/// `mesh`'s triangles as GLB: f32 positions and u32 indices under one node with a rotation.
pub fn mesh_glb(mesh: &Mesh) -> Vec<u8> {
    let mut bin = Vec::new();
    for p in mesh.positions() {
        for x in p.to_array() {
            bin.extend_from_slice(&(x as f32).to_le_bytes());
        }
    }
    let positions = bin.len();
    let tris: Vec<&[u32]> = mesh.faces().filter(|f| f.len() == 3).collect();
    for &v in tris.iter().copied().flatten() {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    let (lo, hi) = mesh.bounds();
    let (lo, hi) = (lo.as_vec3().to_array(), hi.as_vec3().to_array());
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "rotation": [0.0, 0.382_683_4, 0.0, 0.923_879_5]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": positions},
            {"buffer": 0, "byteOffset": positions, "byteLength": bin.len() - positions}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": mesh.vertex_count(),
             "type": "VEC3", "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5125, "count": 3 * tris.len(), "type": "SCALAR"}
        ]
    });
    glb(&json.to_string(), &bin)
}

/// `mesh`'s triangles as ASCII STL.
pub fn ascii_stl(mesh: &Mesh) -> Vec<u8> {
    let mut s = String::from("solid fuzz\n");
    for t in mesh.faces().filter(|f| f.len() == 3) {
        s += " facet normal 0 0 1\n  outer loop\n";
        for &v in t {
            let p = mesh.positions()[v as usize];
            s += &format!("   vertex {:.7e} {:.7e} {:.7e}\n", p.x, p.y, p.z);
        }
        s += "  endloop\n endfacet\n";
    }
    s += "endsolid fuzz\n";
    s.into_bytes()
}
