//! The glTF extensions that gltfpack and other optimisers write: quantized positions
//! (`KHR_mesh_quantization`), compressed buffer views (`EXT_meshopt_compression`), compressed
//! primitives (`KHR_draco_mesh_compression`), instances (`EXT_mesh_gpu_instancing`); and what
//! a file's required extensions make of it. Every file but one is written here, so the expected
//! positions are known exactly; that one is Google's Draco encoder's output.

mod common;

use common::{XorShift, glb, grid_triangles};
use glam::DVec3;
use meshseg::io::{Format, Loaded, load_bytes};
use serde_json::{Value, json};

fn load(doc: &Value, bin: &[u8]) -> Result<Loaded, String> {
    load_bytes(&glb(&doc.to_string(), bin), Format::Glb, "x.glb".as_ref())
        .map_err(|e| e.to_string())
}

fn ok(doc: &Value, bin: &[u8]) -> Loaded {
    load(doc, bin).unwrap_or_else(|e| panic!("{e}"))
}

fn faces(l: &Loaded) -> Vec<Vec<u32>> {
    l.mesh.faces().map(<[u32]>::to_vec).collect()
}

/// Whether two meshes have the same positions, bit for bit, and the same triangles in the same
/// order, each up to a rotation of its corners (meshopt's triangle codec rotates them).
fn same_mesh(a: &Loaded, b: &Loaded) -> bool {
    let rotated = |l: &Loaded| -> Vec<Vec<u32>> {
        faces(l)
            .into_iter()
            .map(|mut f| {
                let first = (0..f.len()).min_by_key(|&k| f[k]).unwrap_or(0);
                f.rotate_left(first);
                f
            })
            .collect()
    };
    a.mesh.positions() == b.mesh.positions() && rotated(a) == rotated(b)
}

/// One node (with `node`'s fields) holding one triangle primitive over `views` and
/// `accessors`, whose first is POSITION and second the indices.
fn document(node: Value, buffers: Value, views: Value, accessors: Value, used: &[&str]) -> Value {
    let mut node = node;
    node["mesh"] = json!(0);
    json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": used,
        "extensionsRequired": used,
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [node],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": buffers,
        "bufferViews": views,
        "accessors": accessors,
    })
}

/// A position accessor of `count` VEC3 elements of `component_type` in view 0.
fn positions(component_type: u32, normalized: bool, count: usize) -> Value {
    json!({"bufferView": 0, "componentType": component_type, "normalized": normalized,
           "count": count, "type": "VEC3", "min": [-1, -1, -1], "max": [1, 1, 1]})
}

/// A u16 index accessor of `count` in view 1.
fn indices(count: usize) -> Value {
    json!({"bufferView": 1, "componentType": 5123, "count": count, "type": "SCALAR"})
}

// Each component type KHR_mesh_quantization allows for positions, integer and normalized, in
// views whose stride pads each element to 4 bytes, as the extension requires: the values are
// the spec's (`c / 255`, `max(c / 127, -1)`, ...), and the node's transform applies after.
#[test]
fn quantized_positions_are_dequantized() {
    // Raw components of three vertices, and what each type makes of them.
    let raw: [[i32; 3]; 3] = [[0, 1, 2], [-3, 100, -128], [127, -127, 64]];
    let cases: [(u32, bool, usize, [[f64; 3]; 3]); 8] = [
        (
            5120,
            false,
            1,
            [
                [0.0, 1.0, 2.0],
                [-3.0, 100.0, -128.0],
                [127.0, -127.0, 64.0],
            ],
        ),
        (
            5120,
            true,
            1,
            [
                [0.0, 1.0 / 127.0, 2.0 / 127.0],
                [-3.0 / 127.0, 100.0 / 127.0, -1.0],
                [1.0, -1.0, 64.0 / 127.0],
            ],
        ),
        (
            5121,
            false,
            1,
            [[0.0, 1.0, 2.0], [253.0, 100.0, 128.0], [127.0, 129.0, 64.0]],
        ),
        (
            5121,
            true,
            1,
            [
                [0.0, 1.0 / 255.0, 2.0 / 255.0],
                [253.0 / 255.0, 100.0 / 255.0, 128.0 / 255.0],
                [127.0 / 255.0, 129.0 / 255.0, 64.0 / 255.0],
            ],
        ),
        (
            5122,
            false,
            2,
            [
                [0.0, 1.0, 2.0],
                [-3.0, 100.0, -128.0],
                [127.0, -127.0, 64.0],
            ],
        ),
        (
            5122,
            true,
            2,
            [
                [0.0, 1.0 / 32767.0, 2.0 / 32767.0],
                [-3.0 / 32767.0, 100.0 / 32767.0, -128.0 / 32767.0],
                [127.0 / 32767.0, -127.0 / 32767.0, 64.0 / 32767.0],
            ],
        ),
        (
            5123,
            false,
            2,
            [
                [0.0, 1.0, 2.0],
                [65533.0, 100.0, 65408.0],
                [127.0, 65409.0, 64.0],
            ],
        ),
        (
            5123,
            true,
            2,
            [
                [0.0, 1.0 / 65535.0, 2.0 / 65535.0],
                [65533.0 / 65535.0, 100.0 / 65535.0, 65408.0 / 65535.0],
                [127.0 / 65535.0, 65409.0 / 65535.0, 64.0 / 65535.0],
            ],
        ),
    ];
    for (component_type, normalized, width, expected) in cases {
        let stride = (3 * width).next_multiple_of(4);
        let mut bin = Vec::new();
        for v in raw {
            let start = bin.len();
            for c in v {
                bin.extend_from_slice(&c.to_le_bytes()[..width]);
            }
            bin.resize(start + stride, 0xee);
        }
        let positions_len = bin.len();
        bin.extend([0u16, 1, 2].iter().flat_map(|i| i.to_le_bytes()));
        let doc = document(
            json!({"translation": [10, 20, 30], "scale": [2, 2, 2]}),
            json!([{"byteLength": bin.len()}]),
            json!([
                {"buffer": 0, "byteLength": positions_len, "byteStride": stride},
                {"buffer": 0, "byteOffset": positions_len, "byteLength": 6}
            ]),
            json!([positions(component_type, normalized, 3), indices(3)]),
            &["KHR_mesh_quantization"],
        );
        let l = ok(&doc, &bin);
        let placed: Vec<DVec3> = expected
            .iter()
            .map(|&p| DVec3::new(10.0, 20.0, 30.0) + 2.0 * DVec3::from_array(p))
            .collect();
        assert_eq!(
            l.mesh.positions(),
            &placed[..],
            "component type {component_type}, normalized {normalized}"
        );
        assert_eq!(faces(&l), vec![vec![0, 1, 2]]);
    }

    let doc = document(
        json!({}),
        json!([{"byteLength": 48}]),
        json!([{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 12}]),
        json!([positions(5125, false, 3), indices(3)]),
        &[],
    );
    assert_eq!(
        load(&doc, &[0; 48]).unwrap_err(),
        "x.glb: mesh 0 primitive 0: accessor 0 (POSITION): is of unsigned ints, not floats, bytes \
         or shorts"
    );
}

/// The grid's positions as f32 bytes, its triangles as indices, and the mesh it makes when
/// stored uncompressed.
fn grid() -> (Vec<[f32; 3]>, Vec<u32>, Loaded) {
    let (p, f) = grid_triangles(12);
    let idx: Vec<u32> = f.iter().flatten().map(|&i| i as u32).collect();
    let mut bin: Vec<u8> = p.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
    let positions_len = bin.len();
    bin.extend(idx.iter().flat_map(|i| i.to_le_bytes()));
    let doc = document(
        json!({}),
        json!([{"byteLength": bin.len()}]),
        json!([
            {"buffer": 0, "byteLength": positions_len},
            {"buffer": 0, "byteOffset": positions_len, "byteLength": idx.len() * 4}
        ]),
        json!([
            positions(5126, false, p.len()),
            {"bufferView": 1, "componentType": 5125, "count": idx.len(), "type": "SCALAR"}
        ]),
        &[],
    );
    let plain = ok(&doc, &bin);
    (p, idx, plain)
}

/// A document whose two views are compressed into buffer 0 (`position_data` then
/// `index_data`, with the extension fields given) over the fallback buffer 1.
fn compressed(
    position_data: &[u8],
    position_ext: Value,
    index_data: &[u8],
    index_ext: Value,
    accessors: Value,
) -> (Value, Vec<u8>) {
    let mut bin = position_data.to_vec();
    bin.resize(bin.len().next_multiple_of(4), 0);
    let index_offset = bin.len();
    bin.extend_from_slice(index_data);
    let mut position_ext = position_ext;
    position_ext["buffer"] = json!(0);
    position_ext["byteLength"] = json!(position_data.len());
    let mut index_ext = index_ext;
    index_ext["buffer"] = json!(0);
    index_ext["byteOffset"] = json!(index_offset);
    index_ext["byteLength"] = json!(index_data.len());
    let doc = document(
        json!({}),
        json!([
            {"byteLength": bin.len()},
            {"byteLength": 1 << 20, "extensions": {"EXT_meshopt_compression": {"fallback": true}}}
        ]),
        json!([
            {"buffer": 1, "byteLength": 1 << 19,
             "extensions": {"EXT_meshopt_compression": position_ext}},
            {"buffer": 1, "byteOffset": 1 << 19, "byteLength": 1 << 19,
             "extensions": {"EXT_meshopt_compression": index_ext}}
        ]),
        accessors,
        &["EXT_meshopt_compression", "KHR_mesh_quantization"],
    );
    (doc, bin)
}

// The modes and the filter gltfpack writes, each decoded to the mesh the uncompressed file
// gives: float positions with 32-bit triangle indices, positions under the exponential filter
// with a 16-bit index sequence, quantized 16-bit positions (the node scales them back), and
// the KHR extension's newer vertex codec.
#[test]
fn meshopt_compressed_views_decode_to_the_uncompressed_mesh() {
    let (p, idx, plain) = grid();
    let n = p.len();
    let index_accessor = |component_type: u32| {
        json!({"bufferView": 1, "componentType": component_type, "count": idx.len(),
               "type": "SCALAR"})
    };

    let (floats, floats_bin) = compressed(
        &meshopt::encode_vertex_buffer(&p).unwrap(),
        json!({"byteStride": 12, "count": n, "mode": "ATTRIBUTES"}),
        &meshopt::encode_index_buffer(&idx, n).unwrap(),
        json!({"byteStride": 4, "count": idx.len(), "mode": "TRIANGLES"}),
        json!([positions(5126, false, n), index_accessor(5125)]),
    );
    assert!(
        same_mesh(&ok(&floats, &floats_bin), &plain),
        "float positions"
    );

    let exp = meshopt::encode_filter_exp(&p, 24, meshopt::EncodeExpMode::Separate);
    let (doc, bin) = compressed(
        &meshopt::encode_vertex_buffer(&exp).unwrap(),
        json!({"byteStride": 12, "count": n, "mode": "ATTRIBUTES", "filter": "EXPONENTIAL"}),
        &meshopt::encode_index_sequence(&idx, n).unwrap(),
        json!({"byteStride": 2, "count": idx.len(), "mode": "INDICES"}),
        json!([positions(5126, false, n), index_accessor(5123)]),
    );
    assert!(same_mesh(&ok(&doc, &bin), &plain), "exponential filter");

    // Quarter units as integers, padded to 8 bytes; the node's scale of 1/4 undoes it.
    let quantized: Vec<[u16; 4]> = p
        .iter()
        .map(|v| [v[0], v[1], v[2], 0.0].map(|c| (c * 4.0) as u16))
        .collect();
    let (mut doc, bin) = compressed(
        &meshopt::encode_vertex_buffer(&quantized).unwrap(),
        json!({"byteStride": 8, "count": n, "mode": "ATTRIBUTES"}),
        &meshopt::encode_index_buffer(&idx, n).unwrap(),
        json!({"byteStride": 4, "count": idx.len(), "mode": "TRIANGLES"}),
        json!([positions(5123, false, n), index_accessor(5125)]),
    );
    doc["bufferViews"][0]["byteStride"] = json!(8);
    doc["nodes"][0]["scale"] = json!([0.25, 0.25, 0.25]);
    assert!(same_mesh(&ok(&doc, &bin), &plain), "quantized positions");

    // Khronos's successor of the extension, with version 1 of the vertex codec it brought.
    let v1 = meshopt::encode_vertex_buffer_level(&p, 3, Some(1)).unwrap();
    assert_eq!(v1[0], 0xa1, "the header of version 1");
    let (doc, bin) = compressed(
        &v1,
        json!({"byteStride": 12, "count": n, "mode": "ATTRIBUTES"}),
        &meshopt::encode_index_buffer(&idx, n).unwrap(),
        json!({"byteStride": 4, "count": idx.len(), "mode": "TRIANGLES"}),
        json!([positions(5126, false, n), index_accessor(5125)]),
    );
    let khr = doc
        .to_string()
        .replace("EXT_meshopt_compression", "KHR_meshopt_compression");
    assert!(
        same_mesh(&ok(&serde_json::from_str(&khr).unwrap(), &bin), &plain),
        "KHR"
    );

    // The float positions' file as a .gltf, its data in a data URI, beside a fallback buffer
    // without one.
    use base64::Engine;
    let mut doc = floats;
    doc["buffers"][0]["uri"] = json!(format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&floats_bin)
    ));
    let text = load_bytes(doc.to_string().as_bytes(), Format::Gltf, "x.gltf".as_ref())
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(same_mesh(&text, &plain), "a .gltf");
}

// A compressed view that does not decode is an error that says which primitive and why, never
// a panic or garbage: corrupt bytes, a count the stream cannot hold, a stride the codec cannot
// have, a filter positions never use, a triangle list that is not whole, data outside its
// buffer.
#[test]
fn meshopt_views_that_do_not_decode_are_errors() {
    let (p, idx, _) = grid();
    let n = p.len();
    let vertices = meshopt::encode_vertex_buffer(&p).unwrap();
    let triangles = meshopt::encode_index_buffer(&idx, n).unwrap();
    let accessors = json!([positions(5126, false, n),
        {"bufferView": 1, "componentType": 5125, "count": idx.len(), "type": "SCALAR"}]);
    let attributes = json!({"byteStride": 12, "count": n, "mode": "ATTRIBUTES"});
    let tris = json!({"byteStride": 4, "count": idx.len(), "mode": "TRIANGLES"});
    let fails = |v: &[u8], v_ext: &Value, i: &[u8], i_ext: &Value| {
        let (doc, bin) = compressed(v, v_ext.clone(), i, i_ext.clone(), accessors.clone());
        load(&doc, &bin).unwrap_err()
    };
    // Each error names the accessor whose view does not decode.
    let at = "x.glb: mesh 0 primitive 0: accessor 0 (POSITION): ";
    let at_indices = "x.glb: mesh 0 primitive 0: accessor 1 (indices): ";

    let mut corrupt = vertices.clone();
    corrupt[0] = 0x7f;
    assert_eq!(
        fails(&corrupt, &attributes, &triangles, &tris),
        format!(
            "{at}EXT_meshopt_compression: the compressed data does not decode: its header is \
             not one of a version this decoder reads"
        )
    );
    assert_eq!(
        fails(
            &vertices[..vertices.len() / 2],
            &attributes,
            &triangles,
            &tris
        ),
        format!(
            "{at}EXT_meshopt_compression: the compressed data does not decode: it is truncated \
             or corrupt"
        )
    );
    // Counts far beyond what the stream holds fail at once, without taking the memory.
    let mut huge = attributes.clone();
    huge["count"] = json!(1u64 << 26);
    let mut many = tris.clone();
    many["count"] = json!(3u64 << 40);
    // An index sequence of 2^64 - 1, whose least size the decoder's first check adds 5 to.
    let endless = json!({"byteStride": 4, "count": u64::MAX, "mode": "INDICES"});
    for (v, i, at) in [
        (&huge, &tris, at),
        (&attributes, &many, at_indices),
        (&attributes, &endless, at_indices),
    ] {
        assert_eq!(
            fails(&vertices, v, &triangles, i),
            format!(
                "{at}EXT_meshopt_compression: the compressed data does not decode: it is \
                 truncated or corrupt"
            )
        );
    }
    let mut odd = attributes.clone();
    odd["byteStride"] = json!(6);
    assert_eq!(
        fails(&vertices, &odd, &triangles, &tris),
        format!(
            "{at}EXT_meshopt_compression: byte stride 6 of an attribute stream is not \
             a multiple of 4 from 4 to 256"
        )
    );
    let mut octahedral = attributes.clone();
    octahedral["filter"] = json!("OCTAHEDRAL");
    assert_eq!(
        fails(&vertices, &octahedral, &triangles, &tris),
        format!("{at}EXT_meshopt_compression: the OCTAHEDRAL filter is not one positions use")
    );
    let mut partial = tris.clone();
    partial["count"] = json!(idx.len() - 1);
    assert_eq!(
        fails(&vertices, &attributes, &triangles, &partial),
        format!(
            "{at_indices}EXT_meshopt_compression: {} triangle indices is not a multiple of 3",
            idx.len() - 1
        )
    );
    let (mut doc, bin) = compressed(&vertices, attributes, &triangles, tris, accessors);
    doc["bufferViews"][0]["extensions"]["EXT_meshopt_compression"]["byteLength"] = json!(1 << 20);
    assert_eq!(
        load(&doc, &bin).unwrap_err(),
        format!("{at}EXT_meshopt_compression: the compressed data lies outside its buffer")
    );
}

/// The f32 positions of the triangle (0, 0, 0), (1, 0, 0), (0, 1, 0).
fn triangle() -> Vec<u8> {
    vec3s(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
}

/// `VEC3` f32 values as a buffer holds them.
fn vec3s(v: &[[f32; 3]]) -> Vec<u8> {
    v.iter().flatten().flat_map(|x| x.to_le_bytes()).collect()
}

/// A triangle, uncompressed, with these required extensions.
fn triangle_requiring(required: &[&str]) -> Result<Loaded, String> {
    let mut bin = triangle();
    bin.extend([0u16, 1, 2].iter().flat_map(|i| i.to_le_bytes()));
    let doc = document(
        json!({}),
        json!([{"byteLength": 42}]),
        json!([{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}]),
        json!([positions(5126, false, 3), indices(3)]),
        required,
    );
    load(&doc, &bin)
}

// An index past the primitive's vertices is named with its place in its accessor, and an
// attribute's missing accessor with its name and number: the messages said neither.
#[test]
fn gltf_bad_references_say_where() {
    let mut bin = triangle();
    bin.extend([0u16, 1, 2, 0, 2, 3].iter().flat_map(|i| i.to_le_bytes()));
    let views =
        json!([{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 12}]);
    let doc = document(
        json!({}),
        json!([{"byteLength": 48}]),
        views.clone(),
        json!([positions(5126, false, 3), indices(6)]),
        &[],
    );
    assert_eq!(
        load(&doc, &bin).map(|_| ()).unwrap_err(),
        "x.glb: mesh 0 primitive 0: index 3 (element 5 of accessor 1) is out of range: the \
         primitive has 3 vertices"
    );
    let mut doc = document(
        json!({}),
        json!([{"byteLength": 48}]),
        views,
        json!([positions(5126, false, 3), indices(3)]),
        &[],
    );
    doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(7);
    assert_eq!(
        load(&doc, &bin).map(|_| ()).unwrap_err(),
        "x.glb: invalid glTF: mesh 0 primitive 0: attribute POSITION refers to accessor 7, but \
         the file has 2 accessors"
    );
}

// Extensions that change only how a surface looks (or moves) are ignored, however many a file
// requires;
// any other that the reader does not implement is an error naming it.
#[test]
fn required_extensions_are_read_ignored_or_named() {
    let looks = [
        "KHR_materials_unlit",
        "KHR_materials_variants",
        "KHR_texture_basisu",
        "KHR_texture_transform",
        "EXT_texture_webp",
        "MSFT_texture_dds",
        "KHR_lights_punctual",
        // Animations are not read, and the scene at rest does not depend on it.
        "KHR_animation_pointer",
    ];
    let l = triangle_requiring(&looks).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(faces(&l), vec![vec![0, 1, 2]]);
    assert_eq!(
        triangle_requiring(&["KHR_materials_unlit", "ACME_geometry"]).unwrap_err(),
        "x.glb: the file requires the extension ACME_geometry, which meshseg does not read"
    );
    assert_eq!(
        triangle_requiring(&["ACME_a", "KHR_texture_basisu", "ACME_b"]).unwrap_err(),
        "x.glb: the file requires the extensions ACME_a, ACME_b, which meshseg does not read"
    );
    assert_eq!(
        triangle_requiring(&["KHR_draco_mesh_compression", "ACME_a"]).unwrap_err(),
        "x.glb: the file requires the extension ACME_a, which meshseg does not read"
    );
}

// Each instance of a node with EXT_mesh_gpu_instancing is the mesh placed by the instance's
// translation, rotation (here normalized shorts, as gltfpack writes them) and scale, after the
// node's own transform; an instance's vertices follow the previous instance's.
#[test]
fn gpu_instancing_places_each_instance() {
    let mut bin = triangle();
    bin.extend([0u16, 1, 2, 0].iter().flat_map(|i| i.to_le_bytes()));
    // Two instances: in place, and turned a quarter about z, doubled and moved by (5, 0, 0).
    let t_at = bin.len();
    bin.extend(vec3s(&[[0.0, 0.0, 0.0], [5.0, 0.0, 0.0]]));
    let r_at = bin.len();
    bin.extend(
        [[0i16, 0, 0, 32767], [0, 0, 32767, 32767]]
            .iter()
            .flatten()
            .flat_map(|x| x.to_le_bytes()),
    );
    let s_at = bin.len();
    bin.extend(vec3s(&[[1.0, 1.0, 1.0], [2.0, 2.0, 2.0]]));
    let doc = |counts: [usize; 3]| {
        document(
            json!({"translation": [0, 0, 10],
                   "extensions": {"EXT_mesh_gpu_instancing": {"attributes":
                       {"TRANSLATION": 2, "ROTATION": 3, "SCALE": 4}}}}),
            json!([{"byteLength": bin.len()}]),
            json!([
                {"buffer": 0, "byteLength": 36},
                {"buffer": 0, "byteOffset": 36, "byteLength": 8},
                {"buffer": 0, "byteOffset": t_at, "byteLength": 24},
                {"buffer": 0, "byteOffset": r_at, "byteLength": 16},
                {"buffer": 0, "byteOffset": s_at, "byteLength": 24}
            ]),
            json!([
                positions(5126, false, 3),
                indices(3),
                {"bufferView": 2, "componentType": 5126, "count": counts[0], "type": "VEC3"},
                {"bufferView": 3, "componentType": 5122, "normalized": true, "count": counts[1],
                 "type": "VEC4"},
                {"bufferView": 4, "componentType": 5126, "count": counts[2], "type": "VEC3"}
            ]),
            &["EXT_mesh_gpu_instancing"],
        )
    };
    let l = ok(&doc([2, 2, 2]), &bin);
    let expected = [
        DVec3::new(0.0, 0.0, 10.0),
        DVec3::new(1.0, 0.0, 10.0),
        DVec3::new(0.0, 1.0, 10.0),
        DVec3::new(5.0, 0.0, 10.0),
        DVec3::new(5.0, 2.0, 10.0),
        DVec3::new(3.0, 0.0, 10.0),
    ];
    assert_eq!(l.mesh.positions().len(), expected.len());
    for (got, want) in l.mesh.positions().iter().zip(expected) {
        assert!((*got - want).length() < 1e-12, "{got} against {want}");
    }
    assert_eq!(faces(&l), vec![vec![0, 1, 2], vec![3, 4, 5]]);
    assert_eq!(
        load(&doc([2, 1, 2]), &bin).unwrap_err(),
        "x.glb: node 0: EXT_mesh_gpu_instancing: its attributes have different counts"
    );
}

// Nodes place their meshes in node order, a mesh as often as nodes name it: three nodes placing
// mesh 0 (a triangle list), mesh 1 (the same vertices as a fan, reversed) and mesh 0 again,
// moved by 10 and 20 along x, give the three triangles in that order.
#[test]
fn nodes_place_shared_meshes_in_order() {
    let mut bin = triangle();
    bin.extend([0u16, 1, 2, 0].iter().flat_map(|i| i.to_le_bytes()));
    bin.extend([2u16, 1, 0, 0].iter().flat_map(|i| i.to_le_bytes()));
    let at = |x: f64| json!({"mesh": 0, "translation": [x, 0, 0]});
    let doc = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 2]}],
        "nodes": [at(0.0), {"mesh": 1, "translation": [10, 0, 0]}, at(20.0)],
        "meshes": [
            {"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]},
            {"primitives": [{"attributes": {"POSITION": 0}, "indices": 2, "mode": 6}]}
        ],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 6},
            {"buffer": 0, "byteOffset": 44, "byteLength": 6}
        ],
        "accessors": [
            positions(5126, false, 3),
            indices(3),
            {"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"}
        ],
    });
    let l = ok(&doc, &bin);
    let corner = |x: f64| {
        [
            DVec3::new(x, 0.0, 0.0),
            DVec3::new(x + 1.0, 0.0, 0.0),
            DVec3::new(x, 1.0, 0.0),
        ]
    };
    let expected: Vec<DVec3> = [0.0, 10.0, 20.0].into_iter().flat_map(corner).collect();
    assert_eq!(l.mesh.positions(), &expected[..]);
    assert_eq!(faces(&l), vec![vec![0, 1, 2], vec![5, 4, 3], vec![6, 7, 8]]);
}

// What the spec allows and the glTF crate refuses reads: a scene without `nodes` (Blender
// writes such scenes), `extras` of any type, not only objects. A skinned mesh is read in its
// bind pose, as stored: its node's transform is ignored, as the spec has it (joints place it).
#[test]
fn scenes_without_nodes_extras_of_any_type_and_skinned_meshes() {
    let bin = [
        triangle(),
        [0u16, 1, 2, 0]
            .iter()
            .flat_map(|i| i.to_le_bytes())
            .collect(),
    ]
    .concat();
    let doc = |extras: Value, skinned: bool| {
        let mut node = json!({"mesh": 0, "translation": [100, 0, 0], "extras": extras});
        let mut doc = json!({
            "asset": {"version": "2.0"},
            "scene": 1,
            "scenes": [{"name": "empty"}, {"nodes": [0], "extras": extras}],
            "nodes": [node.clone(), {"translation": [0, 5, 0], "extras": extras}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1,
                                         "extras": extras}], "extras": extras}],
            "buffers": [{"byteLength": bin.len()}],
            "bufferViews": [
                {"buffer": 0, "byteLength": 36},
                {"buffer": 0, "byteOffset": 36, "byteLength": 6}
            ],
            "accessors": [positions(5126, false, 3), indices(3)],
            "extras": extras,
        });
        if skinned {
            node["skin"] = json!(0);
            doc["nodes"][0] = node;
            doc["skins"] = json!([{"joints": [1]}]);
        }
        doc
    };
    let moved: Vec<DVec3> = [[100.0, 0.0, 0.0], [101.0, 0.0, 0.0], [100.0, 1.0, 0.0]]
        .map(DVec3::from_array)
        .to_vec();
    for extras in [
        json!({"a": 1}),
        json!("hello"),
        json!(3),
        json!(null),
        json!([1, 2]),
    ] {
        let l = ok(&doc(extras.clone(), false), &bin);
        assert_eq!(l.mesh.positions(), &moved[..], "extras {extras}");
        assert_eq!(faces(&l), vec![vec![0, 1, 2]]);
    }
    let l = ok(&doc(json!({}), true), &bin);
    let stored: Vec<DVec3> = moved
        .iter()
        .map(|p| *p - DVec3::new(100.0, 0.0, 0.0))
        .collect();
    assert_eq!(l.mesh.positions(), &stored[..]);
    // What no mending reads is still an error. Where the file's first fault is past mending,
    // it is named where it is; where the first was mended, the next is named from the mended
    // text, without a line and column, which would not be the file's (not as the scene's
    // missing `nodes`, which is read now).
    let mut bad = doc(json!({}), false);
    bad["nodes"] = json!(7);
    let e = load(&bad, &bin).expect_err("nodes must be a list");
    assert!(
        e.starts_with(
            "x.glb: invalid glTF: invalid type: integer `7`, expected a sequence at line 1 column "
        ),
        "{e}"
    );
    let mut bad = doc(json!({}), false);
    // After the scenes in the file's order of keys.
    bad["skins"] = json!([{"joints": "all"}]);
    let e = load(&bad, &bin).expect_err("joints must be a list");
    assert_eq!(
        e,
        "x.glb: invalid glTF: invalid type: string \"all\", expected a sequence"
    );
}

// A node whose world transform mirrors (a negative determinant) makes the file's clockwise
// triangles the front ones, as the glTF spec says, so they are reversed to keep each face's
// normal on its front, the side its transform takes the unplaced front to. Node 0 mirrors x;
// node 2 mirrors twice (through its parent's y and its own z: a half turn about x, so its front
// is -z) and is not reversed; node 3 mirrors mesh 1, a fan wound the other way (its front -z).
// An instance's transform counts with its node's (its second instance welds two corners to the
// first).
#[test]
fn mirroring_transforms_keep_the_front_face() {
    let mut bin = triangle();
    bin.extend([0u16, 1, 2, 0].iter().flat_map(|i| i.to_le_bytes()));
    bin.extend([2u16, 1, 0, 0].iter().flat_map(|i| i.to_le_bytes()));
    let scale_at = bin.len();
    bin.extend(vec3s(&[[1.0, 1.0, 1.0], [-1.0, 1.0, 1.0]]));
    let doc = json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["EXT_mesh_gpu_instancing"],
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 3, 4]}],
        "nodes": [
            {"mesh": 0, "scale": [-1, 1, 1]},
            {"scale": [1, -1, 1], "children": [2]},
            {"mesh": 0, "scale": [1, 1, -1], "translation": [5, 0, 0]},
            {"mesh": 1, "scale": [-1, 1, 1], "translation": [10, 0, 0]},
            {"mesh": 0, "translation": [0, 0, 7],
             "extensions": {"EXT_mesh_gpu_instancing": {"attributes": {"SCALE": 3}}}}
        ],
        "meshes": [
            {"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]},
            {"primitives": [{"attributes": {"POSITION": 0}, "indices": 2, "mode": 6}]}
        ],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 6},
            {"buffer": 0, "byteOffset": 44, "byteLength": 6},
            {"buffer": 0, "byteOffset": scale_at, "byteLength": 24}
        ],
        "accessors": [
            positions(5126, false, 3),
            indices(3),
            {"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"},
            {"bufferView": 3, "componentType": 5126, "count": 2, "type": "VEC3"}
        ],
    });
    let l = ok(&doc, &bin);
    assert_eq!(
        faces(&l),
        vec![
            vec![0, 2, 1],
            vec![3, 4, 5],
            vec![8, 6, 7],
            vec![9, 10, 11],
            vec![9, 11, 12]
        ]
    );
    let p = l.mesh.positions();
    for (f, front) in faces(&l).into_iter().zip([1.0, -1.0, -1.0, 1.0, 1.0]) {
        let [a, b, c] = [0, 1, 2].map(|k| p[f[k] as usize]);
        let n = (b - a).cross(c - a);
        assert_eq!(n, DVec3::new(0.0, 0.0, front), "face {f:?}");
    }
    // A mirroring scale too small for its determinant in f64 mirrors too: four nested scales
    // of 1e−30 (glTF's are f32), whose determinant, −1e−360, is −0, left the triangle unturned.
    let mut tiny = doc.clone();
    tiny["scenes"] = json!([{"nodes": [0]}]);
    tiny["nodes"] = json!([
        {"scale": [-1e-30, 1e-30, 1e-30], "children": [1]},
        {"scale": [1e-30, 1e-30, 1e-30], "children": [2]},
        {"scale": [1e-30, 1e-30, 1e-30], "children": [3]},
        {"mesh": 0, "scale": [1e-30, 1e-30, 1e-30]}
    ]);
    assert_eq!(faces(&ok(&tiny, &bin)), vec![vec![0, 2, 1]]);
    // Nor does a parent's mirroring scale of 1e±180 over a rotated child, whose axes' entries
    // then differ by 1e360: the axes made unit had a determinant of 0 (the rows' is −1).
    let turn = [
        0.0,
        0.0,
        std::f64::consts::FRAC_1_SQRT_2,
        std::f64::consts::FRAC_1_SQRT_2,
    ];
    let mut chain: Vec<serde_json::Value> = (0..6)
        .map(|k| {
            let x = if k == 0 { -1e30 } else { 1e30 };
            json!({"scale": [x, 1e-30, 1], "children": [k + 1]})
        })
        .collect();
    chain.push(json!({"mesh": 0, "rotation": turn}));
    tiny["nodes"] = json!(chain);
    assert_eq!(faces(&ok(&tiny, &bin)), vec![vec![0, 2, 1]]);
}

// A triangle list whose corners do not make whole triangles is truncated data.
#[test]
fn a_triangle_list_of_a_partial_triangle_is_an_error() {
    let mut bin = triangle();
    bin.extend([0u16, 1, 2, 0].iter().flat_map(|i| i.to_le_bytes()));
    let doc = document(
        json!({}),
        json!([{"byteLength": 44}]),
        json!([{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 8}]),
        json!([positions(5126, false, 3), indices(4)]),
        &[],
    );
    assert_eq!(
        load(&doc, &bin).unwrap_err(),
        "x.glb: mesh 0 primitive 0: a triangle list of 4 corners: not a multiple of 3"
    );
}

// A triangle that welding collapses is named in its primitive, its mesh and the node (and
// instance) that placed it, not by its number among the whole scene's triangles. Node 1 flattens
// mesh 1's triangle onto a line (scale 0 in y); node 2's second instance flattens mesh 0's.
#[test]
fn a_collapsed_triangle_is_named_where_it_was_placed() {
    let mut bin = triangle();
    bin.extend([0u16, 1, 2, 0].iter().flat_map(|i| i.to_le_bytes()));
    let scale_at = bin.len();
    bin.extend(vec3s(&[[1.0, 1.0, 1.0], [1.0, 0.0, 1.0]]));
    let doc = |flat: Value| {
        json!({
            "asset": {"version": "2.0"},
            "extensionsUsed": ["EXT_mesh_gpu_instancing"],
            "scene": 0,
            "scenes": [{"nodes": [0, 1, 2]}],
            "nodes": [
                {"mesh": 0},
                {"mesh": 1, "translation": [10, 0, 0], "scale": flat},
                {"mesh": 0, "translation": [20, 0, 0],
                 "extensions": {"EXT_mesh_gpu_instancing": {"attributes": {"SCALE": 2}}}}
            ],
            "meshes": [
                {"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]},
                {"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}
            ],
            "buffers": [{"byteLength": bin.len()}],
            "bufferViews": [
                {"buffer": 0, "byteLength": 36},
                {"buffer": 0, "byteOffset": 36, "byteLength": 6},
                {"buffer": 0, "byteOffset": scale_at, "byteLength": 24}
            ],
            "accessors": [
                positions(5126, false, 3),
                indices(3),
                {"bufferView": 2, "componentType": 5126, "count": 2, "type": "VEC3"}
            ],
        })
    };
    let says = |flat: Value| load(&doc(flat), &bin).unwrap_err();
    let tail = "has two corners at the same position (a zero-area sliver), so welding leaves it \
                fewer than 3 distinct vertices";
    // The singular transform is named, since it, not the data, collapsed the triangle.
    let flattens = "whose transform flattens it: it is singular or nearly so";
    assert_eq!(
        says(json!([1, 0, 1])),
        format!("x.glb: triangle 0 (0-based) of mesh 1 primitive 0 (node 1, {flattens}) {tail}")
    );
    assert_eq!(
        says(json!([1, 1, 1])),
        format!(
            "x.glb: triangle 0 (0-based) of mesh 0 primitive 0 (node 2, instance 1, {flattens}) \
             {tail}"
        )
    );
}

// A strip's or fan's triangle that collapses is named by its number in the strip or fan, with
// its corners: the triangles that restart a strip were left out of the numbering (the strip's
// triangle 7 was named as its triangle 3).
#[test]
fn a_collapsed_strip_triangle_is_named_by_its_number_in_the_strip() {
    let p = [
        [0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [5.0, 0.0, 0.0],
        [5.0, 1.0, 0.0],
        [6.0, 0.0, 0.0],
        [6.0, 0.0, 0.0],
    ];
    let says = |mode: u32, idx: &[u16]| {
        let mut bin = vec3s(&p);
        let at = bin.len();
        bin.extend(idx.iter().flat_map(|i| i.to_le_bytes()));
        let mut doc = document(
            json!({}),
            json!([{"byteLength": bin.len()}]),
            json!([
                {"buffer": 0, "byteLength": at},
                {"buffer": 0, "byteOffset": at, "byteLength": 2 * idx.len()}
            ]),
            json!([positions(5126, false, p.len()), indices(idx.len())]),
            &[],
        );
        doc["meshes"][0]["primitives"][0]["mode"] = json!(mode);
        load(&doc, &bin).unwrap_err()
    };
    let tail = "of mesh 0 primitive 0 (node 0) has two corners at the same position";
    let strip = says(5, &[0, 1, 2, 3, 3, 4, 4, 5, 6, 7]);
    assert!(
        strip.starts_with(&format!(
            "x.glb: triangle 7 (0-based, corners 7 to 9 of the strip) {tail}"
        )),
        "{strip}"
    );
    let fan = says(6, &[0, 1, 1, 2, 6, 7]);
    assert!(
        fan.starts_with(&format!(
            "x.glb: triangle 3 (0-based, corners 0, 4 and 5 of the fan) {tail}"
        )),
        "{fan}"
    );
}

// A file of meshes that no node places (a library, which the spec allows) says so: it was told
// it had no triangle primitives.
#[test]
fn meshes_that_no_node_places_are_named() {
    let mut bin = triangle();
    bin.extend([0u16, 1, 2, 0].iter().flat_map(|i| i.to_le_bytes()));
    let primitives = json!({"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]});
    let doc = json!({
        "asset": {"version": "2.0"},
        "meshes": [primitives, primitives],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 6}
        ],
        "accessors": [positions(5126, false, 3), indices(3)],
    });
    assert_eq!(
        load(&doc, &bin).unwrap_err(),
        "x.glb: no faces: no node of the glTF scene places a mesh (the file has 2 meshes)"
    );
}

// The decoders take any bytes: damaged compressed streams (which may decode to indices out of
// range, or to positions that are not numbers) load or fail, never panic. Seeded, so every run
// tries the same damage.
#[test]
fn damaged_compressed_streams_load_or_fail() {
    let (p, idx, _) = grid();
    let n = p.len();
    let (doc, bin) = compressed(
        &meshopt::encode_vertex_buffer(&meshopt::encode_filter_exp(
            &p,
            24,
            meshopt::EncodeExpMode::Separate,
        ))
        .unwrap(),
        json!({"byteStride": 12, "count": n, "mode": "ATTRIBUTES", "filter": "EXPONENTIAL"}),
        &meshopt::encode_index_buffer(&idx, n).unwrap(),
        json!({"byteStride": 4, "count": idx.len(), "mode": "TRIANGLES"}),
        json!([positions(5126, false, n),
            {"bufferView": 1, "componentType": 5125, "count": idx.len(), "type": "SCALAR"}]),
    );
    let mut rng = XorShift(0x2545_f491_4f6c_dd1d);
    let (loaded, failed) = load_damaged(&doc, &bin, 400, &mut rng);
    // Both outcomes occur, so the damage reaches the decoders and the checks after them.
    assert!(loaded > 0 && failed > 0, "{loaded} loaded, {failed} failed");
}

/// Loads `doc` over `times` copies of `bin`, each with 1 to 4 random bytes replaced: how many
/// loaded and how many failed (a panic fails the test, as does an output of what loads that is
/// not finite).
fn load_damaged(doc: &Value, bin: &[u8], times: usize, rng: &mut XorShift) -> (usize, usize) {
    let mut next = move || rng.next() as usize;
    let (mut loaded, mut failed) = (0, 0);
    for _ in 0..times {
        let mut damaged = bin.to_vec();
        for _ in 0..1 + next() % 4 {
            let i = next() % damaged.len();
            damaged[i] = next() as u8;
        }
        match load(doc, &damaged) {
            Ok(l) => {
                let settings = meshseg::analysis::Settings::default();
                let analysed =
                    meshseg::pipeline::Document::from_loaded("x.glb".as_ref(), l, settings, 0.0);
                common::outputs_are_finite(&analysed);
                loaded += 1;
            }
            Err(_) => failed += 1,
        }
    }
    (loaded, failed)
}

/// A Draco stream of the triangles `idx` over the points `p`, written by draco-core's encoder at
/// compression `level` (0 to 10; 10 - level is Draco's speed), positions quantized to `bits`
/// or (`None`) kept as floats, with the encoding `method` forced where given (0 sequential,
/// 1 EdgeBreaker).
fn draco_stream(
    p: &[[f32; 3]],
    idx: &[u32],
    level: i32,
    bits: Option<i32>,
    method: Option<i32>,
) -> Vec<u8> {
    let bytes: Vec<u8> = p.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
    let f32 = draco_core::DataType::Float32;
    draco_stream_of(f32, &bytes, p.len(), idx, level, bits, method)
}

/// [`draco_stream`] of positions stored as `n` elements of `data_type`, in `bytes`.
fn draco_stream_of(
    data_type: draco_core::DataType,
    bytes: &[u8],
    n: usize,
    idx: &[u32],
    level: i32,
    bits: Option<i32>,
    method: Option<i32>,
) -> Vec<u8> {
    use draco_core::{
        EncoderBuffer, EncoderOptions, FaceIndex, GeometryAttributeType, Mesh, MeshEncoder,
        PointAttribute, PointIndex,
    };
    let mut position = PointAttribute::new();
    position.init(GeometryAttributeType::Position, 3, data_type, false, n);
    position.buffer_mut().write(0, bytes);
    let mut mesh = Mesh::new();
    assert_eq!(
        mesh.add_attribute(position),
        0,
        "POSITION's id in the stream"
    );
    mesh.set_num_faces(idx.len() / 3);
    for (f, t) in idx.chunks_exact(3).enumerate() {
        mesh.set_face(
            FaceIndex(f as u32),
            [PointIndex(t[0]), PointIndex(t[1]), PointIndex(t[2])],
        );
    }
    let mut options = EncoderOptions::new();
    options.set_compression_level(level);
    if let Some(bits) = bits {
        options.set_attribute_quantization(0, bits);
    }
    if let Some(method) = method {
        options.set_encoding_method(method);
    }
    let mut encoder = MeshEncoder::new();
    encoder.set_mesh(mesh);
    let mut out = EncoderBuffer::new();
    encoder.encode(&options, &mut out).unwrap();
    out.data().to_vec()
}

/// One primitive compressed by Draco (`stream` in view 0), required, over accessors with no
/// data: POSITION (`count` floats) and indices (`corners`).
fn draco_document(stream: &[u8], count: usize, corners: usize) -> Value {
    json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_draco_mesh_compression"],
        "extensionsRequired": ["KHR_draco_mesh_compression"],
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{
            "attributes": {"POSITION": 0}, "indices": 1, "mode": 4,
            "extensions": {"KHR_draco_mesh_compression":
                {"bufferView": 0, "attributes": {"POSITION": 0}}}
        }]}],
        "buffers": [{"byteLength": stream.len()}],
        "bufferViews": [{"buffer": 0, "byteLength": stream.len()}],
        "accessors": [
            {"componentType": 5126, "count": count, "type": "VEC3",
             "min": [-1, -1, -1], "max": [1, 1, 1]},
            {"componentType": 5125, "count": corners, "type": "SCALAR"}
        ],
    })
}

/// The loaded mesh's triangles in terms of the points `p`: each position is matched to the
/// nearest of them, which must lie within `tol`, and each triangle rotated to start at its
/// least index; sorted. This is the mesh whatever the order of its vertices and faces, which
/// EdgeBreaker changes.
fn triangles_on(l: &Loaded, p: &[[f32; 3]], tol: f64) -> Vec<[u32; 3]> {
    let p: Vec<DVec3> = p.iter().map(|v| DVec3::from(v.map(f64::from))).collect();
    let nearest: Vec<u32> = l
        .mesh
        .positions()
        .iter()
        .map(|q| {
            let (k, d) = p
                .iter()
                .map(|v| v.distance(*q))
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            assert!(d <= tol, "{q} is {d} from the nearest point, {}", p[k]);
            k as u32
        })
        .collect();
    canonical(
        faces(l)
            .iter()
            .map(|f| [f[0], f[1], f[2]].map(|v| nearest[v as usize])),
    )
}

/// Triangles each rotated to start at its least index, sorted.
fn canonical(triangles: impl Iterator<Item = [u32; 3]>) -> Vec<[u32; 3]> {
    let mut out: Vec<[u32; 3]> = triangles
        .map(|mut t| {
            let first = (0..3).min_by_key(|&k| t[k]).unwrap();
            t.rotate_left(first);
            t
        })
        .collect();
    out.sort_unstable();
    out
}

// Draco streams of each kind decode to the mesh they compress: float positions exactly, by the
// sequential and the EdgeBreaker connectivity codecs and by EdgeBreaker's valence traversal
// (the highest compression levels, on meshes of 1000 faces or more); quantized positions to
// within half a quantization step.
#[test]
fn draco_primitives_decode_to_the_mesh_they_compress() {
    let (p, idx, plain) = grid();
    let expected = canonical(idx.chunks_exact(3).map(|t| [t[0], t[1], t[2]]));
    assert_eq!(
        triangles_on(&plain, &p, 0.0),
        expected,
        "the uncompressed grid"
    );
    let (big_p, big_f) = grid_triangles(24);
    let big_idx: Vec<u32> = big_f.iter().flatten().map(|&i| i as u32).collect();
    let big_expected = canonical(big_idx.chunks_exact(3).map(|t| [t[0], t[1], t[2]]));
    // The header's method (0 sequential, 1 EdgeBreaker) and EdgeBreaker's traversal (0
    // standard, 2 valence) say which codec each stream exercises.
    for (name, level, method, traversal, p, idx, expected) in [
        ("sequential", 7, 0, None, &p, &idx, &expected),
        ("EdgeBreaker", 7, 1, Some(0), &p, &idx, &expected),
        ("valence", 10, 1, Some(2), &big_p, &big_idx, &big_expected),
    ] {
        let stream = draco_stream(p, idx, level, None, Some(method));
        assert_eq!(stream[8], method as u8, "{name}: the method");
        if let Some(traversal) = traversal {
            assert_eq!(stream[11], traversal, "{name}: the traversal");
        }
        let l = ok(&draco_document(&stream, p.len(), idx.len()), &stream);
        assert_eq!(l.mesh.vertex_count(), p.len(), "{name}");
        assert_eq!(triangles_on(&l, p, 0.0), *expected, "{name}");
    }
    // 11 bits over the grid's extent of 12: a step of 12 / 2047 along each axis.
    let stream = draco_stream(&p, &idx, 7, Some(11), None);
    let l = ok(&draco_document(&stream, p.len(), idx.len()), &stream);
    let half_step = 0.5 * 12.0 / 2047.0 * 3f64.sqrt();
    assert_eq!(triangles_on(&l, &p, half_step), expected, "11 bits");
    let unmoved = l
        .mesh
        .positions()
        .iter()
        .filter(|q| p.iter().any(|v| DVec3::from(v.map(f64::from)) == **q))
        .count();
    assert!(unmoved < p.len(), "quantization moves positions");

    // Quantized glTF compressed by Draco: positions stored as shorts, in quarter units taken
    // as integers (the node's scale undoes them), or as normalized shorts (x / 32767).
    let quarters: Vec<u8> = p
        .iter()
        .flatten()
        .flat_map(|&c| ((c * 4.0) as i16).to_le_bytes())
        .collect();
    let int16 = draco_core::DataType::Int16;
    let stream = draco_stream_of(int16, &quarters, p.len(), &idx, 7, None, None);
    let mut doc = draco_document(&stream, p.len(), idx.len());
    doc["accessors"][0]["componentType"] = json!(5122);
    doc["nodes"][0]["scale"] = json!([0.25, 0.25, 0.25]);
    assert_eq!(
        triangles_on(&ok(&doc, &stream), &p, 0.0),
        expected,
        "shorts"
    );
    doc["accessors"][0]["normalized"] = json!(true);
    doc["nodes"][0]["scale"] = json!([32767.0 / 4.0, 32767.0 / 4.0, 32767.0 / 4.0]);
    assert_eq!(
        triangles_on(&ok(&doc, &stream), &p, 1e-12),
        expected,
        "normalized shorts"
    );
}

// A file from Google's encoder (draco3d, through `gltf-transform draco`): the 200-face torus
// of `meshseg generate torus --faces 200`, its positions quantized to 14 bits over the
// torus's extent of 2.8, classified as the uncompressed torus is.
#[test]
fn a_draco_file_from_googles_encoder_decodes() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/torus-200-draco.glb"
    );
    let l = meshseg::io::load(path.as_ref()).unwrap_or_else(|e| panic!("{e}"));
    let torus = meshseg::shapes::generate(
        meshseg::shapes::Shape::Torus,
        &meshseg::shapes::GenerateOptions {
            faces: 200,
            ..Default::default()
        },
    );
    let p: Vec<[f32; 3]> = torus
        .positions()
        .iter()
        .map(|v| v.to_array().map(|c| c as f32))
        .collect();
    let half_step = 0.5 * 2.8 / 16383.0 * 3f64.sqrt() + 1e-7;
    let expected = canonical(torus.faces().map(|f| [f[0], f[1], f[2]]));
    assert_eq!(l.mesh.vertex_count(), p.len());
    assert_eq!(triangles_on(&l, &p, half_step), expected);
    let classes = |mesh: &meshseg::mesh::Mesh| {
        let topo = meshseg::mesh::Topology::build(mesh);
        meshseg::analysis::run(mesh, &topo, Default::default())
            .segment(&topo, 0.0)
            .counts
    };
    assert_eq!(classes(&l.mesh), classes(&torus));
}

// A scene's streams are decoded side by side: two nodes, each with a compressed primitive of
// its own, give both meshes where their nodes place them, and a stream that does not decode
// is still named by its primitive.
#[test]
fn several_draco_primitives_decode() {
    let (p, idx, _) = grid();
    let stream = draco_stream(&p, &idx, 7, None, None);
    let two = |second: &[u8]| {
        let mut bin = stream.clone();
        bin.resize(bin.len().next_multiple_of(4), 0);
        let at = bin.len();
        bin.extend_from_slice(second);
        let mut doc = draco_document(&stream, p.len(), idx.len());
        let mut mesh = doc["meshes"][0].clone();
        mesh["primitives"][0]["extensions"]["KHR_draco_mesh_compression"]["bufferView"] = json!(1);
        doc["meshes"] = json!([doc["meshes"][0], mesh]);
        doc["nodes"] = json!([{"mesh": 0}, {"mesh": 1, "translation": [100, 0, 0]}]);
        doc["scenes"] = json!([{"nodes": [0, 1]}]);
        doc["buffers"][0]["byteLength"] = json!(bin.len());
        doc["bufferViews"] = json!([
            {"buffer": 0, "byteLength": stream.len()},
            {"buffer": 0, "byteOffset": at, "byteLength": second.len()}
        ]);
        load(&doc, &bin)
    };
    let l = two(&stream).unwrap_or_else(|e| panic!("{e}"));
    let n = p.len() as u32;
    let both: Vec<[f32; 3]> = p
        .iter()
        .copied()
        .chain(p.iter().map(|v| [v[0] + 100.0, v[1], v[2]]))
        .collect();
    let expected = canonical(
        idx.chunks_exact(3)
            .flat_map(|t| [[t[0], t[1], t[2]], [t[0] + n, t[1] + n, t[2] + n]]),
    );
    assert_eq!(triangles_on(&l, &both, 0.0), expected);
    assert!(two(&[7; 64]).unwrap_err().starts_with(
        "x.glb: mesh 1 primitive 0: KHR_draco_mesh_compression: the stream does not decode: "
    ));
}

// Where the extension is used but not required, the accessors keep their own data (the
// fall-back for readers without Draco); the stream is read, and gives the same mesh.
#[test]
fn a_draco_primitive_with_uncompressed_data_reads_the_stream() {
    let (p, idx, plain) = grid();
    let stream = draco_stream(&p, &idx, 7, None, Some(0));
    let mut doc = draco_document(&stream, p.len(), idx.len());
    let mut bin = stream.clone();
    bin.resize(bin.len().next_multiple_of(4), 0);
    let positions_at = bin.len();
    bin.extend(p.iter().flatten().flat_map(|x| x.to_le_bytes()));
    let indices_at = bin.len();
    bin.extend(idx.iter().flat_map(|i| i.to_le_bytes()));
    doc["extensionsRequired"] = json!([]);
    doc["buffers"][0]["byteLength"] = json!(bin.len());
    doc["bufferViews"] = json!([
        {"buffer": 0, "byteLength": stream.len()},
        {"buffer": 0, "byteOffset": positions_at, "byteLength": indices_at - positions_at},
        {"buffer": 0, "byteOffset": indices_at, "byteLength": bin.len() - indices_at}
    ]);
    doc["accessors"][0]["bufferView"] = json!(1);
    doc["accessors"][1]["bufferView"] = json!(2);
    let l = ok(&doc, &bin);
    assert_eq!(triangles_on(&l, &p, 0.0), triangles_on(&plain, &p, 0.0));

    // The stream is what is read: damaged, it is an error although the data beside it is whole.
    let mut damaged = bin.clone();
    damaged[..5].copy_from_slice(b"DRACX");
    assert!(load(&doc, &damaged).unwrap_err().starts_with(
        "x.glb: mesh 0 primitive 0: KHR_draco_mesh_compression: the stream does not decode: "
    ));
}

// What can be wrong with a compressed primitive is an error that names the primitive and says
// what: no stream, a stream that is not Draco or is a point cloud, no POSITION among the
// compressed attributes or none with its id, a mode other than a triangle list, a missing view.
#[test]
fn draco_primitives_that_cannot_be_read_are_errors() {
    let (p, idx, _) = grid();
    let stream = draco_stream(&p, &idx, 7, None, None);
    let doc = draco_document(&stream, p.len(), idx.len());
    let at = "x.glb: mesh 0 primitive 0: KHR_draco_mesh_compression: ";
    let prim = "/meshes/0/primitives/0";
    let with = |pointer: &str, value: Value| {
        let mut d = doc.clone();
        *d.pointer_mut(pointer).unwrap() = value;
        d
    };
    let ext = format!("{prim}/extensions/KHR_draco_mesh_compression");

    let garbage = vec![7u8; stream.len()];
    assert!(
        load(&doc, &garbage)
            .unwrap_err()
            .starts_with(&format!("{at}the stream does not decode: "))
    );
    // Truncated, with the buffer and its view as long as what is left (a buffer shorter than
    // it says is refused before the stream is read).
    let half = &stream[..stream.len() / 2];
    assert!(
        load(&draco_document(half, p.len(), idx.len()), half)
            .unwrap_err()
            .starts_with(&format!("{at}the stream does not decode: ")),
        "truncated"
    );
    let mut cloud = stream.clone();
    cloud[7] = 0;
    assert_eq!(
        load(&doc, &cloud).unwrap_err(),
        format!("{at}the stream is a point cloud, not a triangle mesh")
    );
    assert_eq!(
        load(
            &with(&format!("{ext}/attributes"), json!({"NORMAL": 1})),
            &stream
        )
        .unwrap_err(),
        format!("{at}the compressed attributes have no POSITION")
    );
    assert_eq!(
        load(
            &with(&format!("{ext}/attributes/POSITION"), json!(3)),
            &stream
        )
        .unwrap_err(),
        format!("{at}the stream has no attribute with id 3 (POSITION)")
    );
    assert_eq!(
        load(&with(&format!("{ext}/bufferView"), json!(4)), &stream).unwrap_err(),
        format!("{at}refers to buffer view 4, which is missing")
    );
    assert!(
        load(&with(&format!("{ext}/bufferView"), json!("zero")), &stream)
            .unwrap_err()
            .starts_with(at),
        "a bufferView that is not a number"
    );
    assert_eq!(
        load(&with(&format!("{prim}/mode"), json!(5)), &stream).unwrap_err(),
        format!("{at}a compressed primitive in mode TriangleStrip; only triangle lists are read")
    );
    // Points are skipped, as they are uncompressed, without decoding their stream.
    let points = load(&with(&format!("{prim}/mode"), json!(0)), &garbage).unwrap_err();
    assert_eq!(
        points,
        "x.glb: no faces: the glTF scene has no triangle primitives"
    );
}

// Damaged Draco streams load or fail, never panic, and what loads is analysed with every output
// finite or undefined. Seeded, so every run tries the same damage.
#[test]
fn damaged_draco_streams_load_or_fail() {
    let (p, idx, _) = grid();
    let mut rng = XorShift(0x9e37_79b9_7f4a_7c15);
    let (mut loaded, mut failed) = (0, 0);
    for (level, bits) in [(0, Some(11)), (7, Some(11)), (10, Some(14)), (7, None)] {
        let stream = draco_stream(&p, &idx, level, bits, None);
        let doc = draco_document(&stream, p.len(), idx.len());
        let (l, f) = load_damaged(&doc, &stream, 100, &mut rng);
        (loaded, failed) = (loaded + l, failed + f);
    }
    assert!(loaded > 0 && failed > 0, "{loaded} loaded, {failed} failed");
}
