//! Known answers for each format on small files written by the tests themselves.

mod common;

use base64::Engine;
use common::{binary_ply, glb, grid_triangles, sparse_glb, square_buffer, square_json, temp_file};
use glam::DVec3;
use meshseg::analysis::Class;
use meshseg::io::{
    Format, LoadOptions, Loaded, Location, load, load_bytes, load_bytes_with, weld_exact,
    write_obj, write_off, write_segmented_ply,
};
use meshseg::mesh::Mesh;
use serde_json::json;

fn ok(name: &str, bytes: &[u8]) -> Loaded {
    let path = temp_file(name, bytes);
    load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn faces(m: &Mesh) -> Vec<Vec<u32>> {
    m.faces().map(<[u32]>::to_vec).collect()
}

#[test]
fn obj_texture_and_normal_fields_in_each_form_are_passed_over() {
    // Empty fields and signs, as other readers take them.
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1/-1/+1 2// 3/1/\nf 2/+3 4//-2 3\n";
    let l = ok("fields.obj", text.as_bytes());
    assert_eq!(faces(&l.mesh), vec![vec![0, 1, 2], vec![1, 3, 2]]);
}

#[test]
fn obj_statements_forms_and_order() {
    let text = "# a comment\r\n\
        mtllib x.mtl\n\
        o first\n\
        v 0 0 0\n\
        v 1.5 0 0 1.0\n\
        v 0 2 0 0.1 0.2 0.3\n\
        v 0 0 -3e2 1 0.1 0.2 0.3\n\
        vt 0 0\n\
        vn 0 0 1\n\
        usemtl red\n\
        s off\n\
        f 1/1/1 2/1/1 3/1/1\n\
        g second\n\
        v 1 1 \\\n  1\n\
        f 4//1 -1//1 \\\n -3\n\
        f 1/1 2/2 3/3 4/4 # quad\n\
        l 1 2\n\
        bzp 1 2 3 4\n\
        res 4 4\n\
        # exported from D:\\models\\\n\
        v 2 2 2\n\
        f 1 2 6#triangle\n\
        f 1 2 \\\n  5 # from C:\\\n\
        f 2 5\\\n 6\n\
        usemtl wood # D:\\models\\\n\
        f 6 5 4\n\
        f 2/2/2 5/1 6/1/1#c 4\n\
        f 6/1 5/1\\\n 4/1\n\
        \n";
    let l = ok("forms.obj", text.as_bytes());
    assert_eq!(l.format, Format::Obj);
    assert_eq!(l.welded_vertices, 0);
    let m = &l.mesh;
    assert_eq!(
        m.positions(),
        &[
            DVec3::ZERO,
            DVec3::new(1.5, 0.0, 0.0),
            DVec3::new(0.0, 2.0, 0.0),
            DVec3::new(0.0, 0.0, -300.0),
            DVec3::ONE,
            DVec3::splat(2.0),
        ]
    );
    assert_eq!(
        faces(m),
        vec![
            vec![0, 1, 2],
            vec![3, 4, 2],
            vec![0, 1, 2, 3],
            vec![0, 1, 5],
            vec![0, 1, 4],
            vec![1, 4, 5],
            vec![5, 4, 3],
            vec![1, 4, 5],
            vec![5, 4, 3]
        ]
    );
    // Before `\r\r\n` (a CR LF line end, as a file converted twice has it), spaced or against
    // an index, a continuation continues; and an index may have a `+`, as tobj reads it.
    let twice =
        "v 0 0 0\r\r\nv 1 0 0\r\r\nv 0 1 0\r\r\nf 1 \\\r\r\n2\\\r\r\n+3\r\r\nf +1 2 -1\r\r\n";
    let twice = ok("twice.obj", twice.as_bytes()).mesh;
    assert_eq!(faces(&twice), vec![vec![0, 1, 2]; 2]);
    // A continuation at the file's very end continues into nothing: the statement ends there.
    for (name, text) in [
        ("spaced.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 \\"),
        ("against.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\\"),
        ("cr.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 \\\r"),
    ] {
        assert_eq!(
            faces(&ok(name, text.as_bytes()).mesh),
            vec![vec![0, 1, 2]],
            "{name}"
        );
    }
    // DOS's end-of-file mark (Ctrl-Z) ends the text; with a statement after it, it is named.
    let dos = ok("dos.obj", format!("{text}\x1a\r\n").as_bytes());
    assert_eq!(
        (dos.mesh.positions(), faces(&dos.mesh)),
        (m.positions(), faces(m))
    );
    let after = format!("{text}\x1a\nv 0 0 0\n");
    let e = load_bytes(after.as_bytes(), Format::Obj, "a.obj".as_ref()).unwrap_err();
    let line = text.lines().count() + 1;
    assert_eq!(
        e.to_string(),
        format!("a.obj: line {line}: '\\u{{1a}}' is not an OBJ statement")
    );
}

#[test]
fn obj_groups_become_one_mesh_with_shared_vertices() {
    let text = "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\no b\nv 1 1 0\nf 2 4 3\ng c\nf -4 -3 -1\n";
    let m = ok("groups.obj", text.as_bytes()).mesh;
    assert_eq!(m.vertex_count(), 4);
    assert_eq!(faces(&m), vec![vec![0, 1, 2], vec![1, 3, 2], vec![0, 1, 3]]);
}

#[test]
fn obj_large_file_parsed_in_pieces_matches() {
    // Big enough to be split and parsed in parallel, with relative indices across pieces.
    let n = 60_000;
    let mut text = String::new();
    let mut expected = Vec::new();
    for i in 0..n {
        text.push_str(&format!("v {i} {} 0.25\n", i % 7));
        expected.push(DVec3::new(i as f64, (i % 7) as f64, 0.25));
        if i >= 2 {
            text.push_str("f -3 -2 -1\n");
            text.push_str(&format!("f {} {} {}\n", i + 1, i, i - 1));
        }
    }
    assert!(text.len() > 2 << 20);
    let m = ok("big.obj", text.as_bytes()).mesh;
    assert_eq!(m.positions(), expected.as_slice());
    assert_eq!(m.face_count(), 2 * (n - 2));
    for (k, f) in m.faces().enumerate() {
        let i = (k / 2 + 2) as u32;
        let want = if k % 2 == 0 {
            [i - 2, i - 1, i]
        } else {
            [i, i - 1, i - 2]
        };
        assert_eq!(f, want);
    }
}

#[test]
fn off_variants() {
    let text = "# leading comment\nOFF 5 2 0 # counts on the keyword's line\n\
        0 0 0\n1 0 0 # vertex comment\n1 1 0\n0 1 0\n0.5 0.5 1\n\
        4 0 1 2 3 255 0 0\n3 0 1 4\n";
    let m = ok("variants.off", text.as_bytes()).mesh;
    assert_eq!(m.vertex_count(), 5);
    assert_eq!(
        m.position(meshseg::mesh::VertexId(4)),
        DVec3::new(0.5, 0.5, 1.0)
    );
    assert_eq!(faces(&m), vec![vec![0, 1, 2, 3], vec![0, 1, 4]]);

    let coff = "COFF\n3 1\n0 0 0 1 0 0 1\n1 0 0 0 1 0 1\n0 1 0 0 0 1 1\n3 0 1 2\n";
    let c = ok("colours.off", coff.as_bytes()).mesh;
    assert_eq!(c.positions()[1], DVec3::X);
    assert_eq!(c.face_count(), 1);

    let noff = "NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n";
    assert_eq!(ok("normals.off", noff.as_bytes()).mesh, c);

    // ModelNet's files run the vertex count into the keyword; errors keep their lines.
    let glued = "OFF3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    assert_eq!(ok("modelnet.off", glued.as_bytes()).mesh, c);
    let glued = "COFF3 1\n0 0 0 1 0 0 1\n1 0 0 0 1 0 1\n0 1 0 0 0 1 1\n3 0 1 2\n";
    assert_eq!(ok("modelnet-colours.off", glued.as_bytes()).mesh, c);
    // The edge count alone on the line after the counts (as it is when each count has a line
    // of its own) is not the first vertex's x.
    for counts in ["3 1\n0", "3\n1\n0", "3 1\n# edges:\n\n  0  "] {
        let text = format!("OFF\n{counts}\n5 6 7\n1 0 0\n0 1 0\n3 0 1 2\n");
        let m = ok("edges-line.off", text.as_bytes()).mesh;
        assert_eq!(m.positions()[0], DVec3::new(5.0, 6.0, 7.0), "{text:?}");
        assert_eq!(m.positions()[1..], c.positions()[1..]);
    }
    // A vertex written a coordinate or two to a line is still read as one.
    let spread = "OFF\n3 1\n5\n6 7\n1 0 0\n0 1 0\n3 0 1 2\n";
    let m = ok("spread.off", spread.as_bytes()).mesh;
    assert_eq!(m.positions()[0], DVec3::new(5.0, 6.0, 7.0));
    // nOFF gives the vertices' dimension first, which may be 3, in text and in binary.
    for text in [
        "nOFF\n3\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
        "nOFF3 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
    ] {
        assert_eq!(ok("n.off", text.as_bytes()).mesh, c, "{text:?}");
    }
    let mut binary = b"nOFF BINARY\n".to_vec();
    for n in [3i32, 3, 1, 0] {
        binary.extend(n.to_be_bytes());
    }
    for x in [0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        binary.extend(x.to_be_bytes());
    }
    for n in [3i32, 0, 1, 2, 0] {
        binary.extend(n.to_be_bytes());
    }
    assert_eq!(ok("nb.off", &binary).mesh, c);
    // Geomview's keyword is optional: the counts may come first.
    let bare = "# no keyword\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    assert_eq!(ok("bare.off", bare.as_bytes()).mesh, c);
    let err = |text: &str| match load_bytes(text.as_bytes(), Format::Off, "m.off".as_ref()) {
        Ok(_) => panic!("{text:?} loaded"),
        Err(e) => e.to_string(),
    };
    assert_eq!(
        err("OFF3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"),
        "m.off: line 5: face refers to vertex 7 (0-based), but there are only 3 vertices"
    );
    assert_eq!(
        err("OFF3\n"),
        "m.off: line 1: expected the face count in the OFF header, found the end of the file"
    );
    assert_eq!(
        err("OFF3x 1 0\n"),
        "m.off: line 1: expected an OFF header ([ST][C][N]OFF), found 'OFF3x'"
    );
    // Free-format records, as Geomview's OFF allows: vertices that share a line, a face over
    // two, with or without normals after each position; errors name the line of their record.
    // A line each was all that was read: the records ran out early, or were misread.
    for text in [
        "OFF\n3 1 0\n0 0 0 1 0 0\n0 1 0\n3 0\n1 2\n",
        "NOFF\n3 1 0\n0 0 0 0 0 1 1 0 0\n0 0 1\n0 1 0 0 0 1 3 0 1 2\n",
    ] {
        assert_eq!(ok("free.off", text.as_bytes()).mesh, c, "{text:?}");
    }
    assert_eq!(
        err("OFF\n3 2 0\n0 0 0 1 0 0 0 1 0\n3 0 1 2\n3 0 1 9\n"),
        "m.off: line 5: face refers to vertex 9 (0-based), but there are only 3 vertices"
    );
    // A face of fewer than 3 vertices in such a file is named at its line, or left out on
    // request, as in a file of a record a line; and where a record a line reads the file
    // only by leaving faces out, and some line holds no one record, the stream that fills it
    // is read instead.
    let drop = LoadOptions {
        drop_collapsed: true,
        ..Default::default()
    };
    let short = "OFF\n4 3 0\n0 0 0 1 0 0\n0 1 0 0 0 1\n3 0 1 2 2 0 1 3 0 2 3\n";
    assert_eq!(
        err(short),
        "m.off: line 5: face has fewer than 3 distinct vertices"
    );
    let dropped = load_bytes_with(short.as_bytes(), Format::Off, "m.off".as_ref(), drop)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(faces(&dropped.mesh), [[0, 1, 2], [0, 2, 3]]);
    assert_eq!(dropped.dropped_facets, 1);
    let loaded = |text: &str| {
        load_bytes_with(text.as_bytes(), Format::Off, "m.off".as_ref(), drop)
            .unwrap_or_else(|e| panic!("{e}"))
    };
    let split = "OFF\n4 3 0\n0 0\n0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2 3\n0\n2 3 3 0 3 1\n";
    let l = loaded(split);
    assert_eq!(faces(&l.mesh), [[0, 1, 2], [0, 2, 3], [0, 3, 1]]);
    assert_eq!(l.dropped_facets, 0);
    // A line each, the values after a face's indices are its colour, even where they would
    // fill the records as a stream (here a 6-gon): its collapsed face is left out.
    let coloured = "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 1 6 0 1\n3 1 2 3\n";
    let l = loaded(coloured);
    assert_eq!(faces(&l.mesh), [[1, 2, 3]]);
    assert_eq!(l.dropped_facets, 1);
    // Colours, of 3 or 4 values ended by their line, leave the values no stream of records:
    // such a file is read a record a line, and fails where that leaves it.
    assert!(err("OFF\n3 1 0\n0 0 0 1 0 0\n0 1 0\n3 0 1 2 255 0 0\n").contains("ends early"));
    let coff = "COFF\n3 1 0\n0 0 0 1 0 0 1 1 0 0 0 1\n0 1 0 0 0 1 1\n3 0 1 2\n";
    assert!(err(coff).contains("ends early"), "{coff:?}");
}

#[test]
fn off_binary() {
    let b = binary_off(
        &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        &[[0, 1, 2]],
    );
    let m = ok("binary.off", &b).mesh;
    assert_eq!(m.positions(), &[DVec3::ZERO, DVec3::X, DVec3::Y]);
    assert_eq!(faces(&m), vec![vec![0, 1, 2]]);
}

/// A binary OFF (big-endian, as the format is) of these triangles, each with no colour.
fn binary_off(positions: &[[f32; 3]], triangles: &[[i32; 3]]) -> Vec<u8> {
    let mut b = b"OFF BINARY\n".to_vec();
    let counts = [positions.len() as i32, triangles.len() as i32, 0];
    b.extend(counts.iter().flat_map(|x| x.to_be_bytes()));
    b.extend(positions.iter().flatten().flat_map(|x| x.to_be_bytes()));
    for t in triangles {
        b.extend(
            [3, t[0], t[1], t[2], 0]
                .iter()
                .flat_map(|x| x.to_be_bytes()),
        );
    }
    b
}

/// A PLY with extra vertex properties (one of them a list), an extra face property, a face
/// list of unusual types and an extra element, in the given encoding.
fn ply(encoding: &str) -> Vec<u8> {
    let header = format!(
        "ply\nformat {encoding} 1.0\ncomment test\n\
         element vertex 4\nproperty uchar red\nproperty float x\nproperty double y\n\
         property list uchar short extra\nproperty int z\n\
         element edge 1\nproperty int a\nproperty int b\n\
         element face 2\nproperty int flags\nproperty list int uint vertex_indices\n\
         end_header\n"
    );
    let vertices: [(u8, f32, f64, &[i16], i32); 4] = [
        (1, 0.0, 0.0, &[], 0),
        (2, 1.5, 0.0, &[7, 8], 0),
        (3, 1.5, 2.25, &[9], -1),
        (4, 0.0, 2.25, &[], 5),
    ];
    let faces: [(i32, &[u32]); 2] = [(0, &[0, 1, 2, 3]), (9, &[0, 2, 3])];
    let mut out = header.into_bytes();
    if encoding == "ascii" {
        for (r, x, y, e, z) in vertices {
            let extra: Vec<String> = e.iter().map(i16::to_string).collect();
            out.extend(format!("{r} {x} {y} {} {} {z}\n", e.len(), extra.join(" ")).bytes());
        }
        out.extend(b"0 1\n");
        for (flags, f) in faces {
            let idx: Vec<String> = f.iter().map(u32::to_string).collect();
            out.extend(format!("{flags} {} {}\n", f.len(), idx.join(" ")).bytes());
        }
        return out;
    }
    let big = encoding == "binary_big_endian";
    macro_rules! put {
        ($v:expr) => {
            out.extend_from_slice(&if big {
                $v.to_be_bytes()
            } else {
                $v.to_le_bytes()
            })
        };
    }
    for (r, x, y, e, z) in vertices {
        put!(r);
        put!(x);
        put!(y);
        put!(e.len() as u8);
        for &v in e {
            put!(v);
        }
        put!(z);
    }
    put!(0i32);
    put!(1i32);
    for (flags, f) in faces {
        put!(flags);
        put!(f.len() as i32);
        for &v in f {
            put!(v);
        }
    }
    out
}

#[test]
fn ply_encodings_give_the_same_mesh() {
    let ascii = ok("a.ply", &ply("ascii")).mesh;
    let little = ok("l.ply", &ply("binary_little_endian")).mesh;
    let big = ok("b.ply", &ply("binary_big_endian")).mesh;
    assert_eq!(
        ascii.positions(),
        &[
            DVec3::ZERO,
            DVec3::new(1.5, 0.0, 0.0),
            DVec3::new(1.5, 2.25, -1.0),
            DVec3::new(0.0, 2.25, 5.0)
        ]
    );
    assert_eq!(faces(&ascii), vec![vec![0, 1, 2, 3], vec![0, 2, 3]]);
    assert_eq!(ascii, little);
    assert_eq!(ascii, big);
}

// Many records of one size are decoded in parallel, a face of another size sends the faces
// through the value-by-value reader: the same mesh either way, in both byte orders.
#[test]
fn binary_ply_fixed_and_mixed_records() {
    let (p, mut f) = grid_triangles(80);
    let check = |name: &str, f: &[Vec<i32>], big: bool| {
        let m = ok(name, &binary_ply(&p, f, big).0).mesh;
        let expected: Vec<DVec3> = p.iter().map(|q| DVec3::from(q.map(f64::from))).collect();
        assert_eq!(m.positions(), expected.as_slice(), "{name}");
        let want: Vec<Vec<u32>> = f
            .iter()
            .map(|f| f.iter().map(|&i| i as u32).collect())
            .collect();
        assert_eq!(faces(&m), want, "{name}");
    };
    check("fixed-le.ply", &f, false);
    check("fixed-be.ply", &f, true);
    let (a, b) = (f.remove(1000), f.remove(1000));
    f.insert(1000, vec![a[0], a[1], a[2], b[2]]);
    check("mixed-le.ply", &f, false);
    check("mixed-be.ply", &f, true);
}

// A text file with a record per line is read in parallel; the same numbers with one record
// over two lines go through the sequential reader: the same mesh either way.
#[test]
fn text_records_per_line_or_not_give_the_same_mesh() {
    let (p, f) = grid_triangles(200);
    let vertices: Vec<String> = p
        .iter()
        .map(|q| format!("{} {} {}", q[0], q[1], q[2]))
        .collect();
    let face_lines: Vec<String> = f
        .iter()
        .map(|f| {
            let ids: Vec<String> = f.iter().map(i32::to_string).collect();
            format!("{} {}", f.len(), ids.join(" "))
        })
        .collect();
    let off = |split: bool| {
        let mut s = format!("OFF\n# a comment\n{} {} 0\n", p.len(), f.len());
        for v in &vertices {
            s.push_str(&format!("{v}  # position\n\n"));
        }
        for (k, face) in face_lines.iter().enumerate() {
            let face = if split && k == 30_000 {
                face.replacen(' ', "\n", 2)
            } else {
                face.clone()
            };
            s.push_str(&format!("{face} 255 0 0\r\n"));
        }
        s
    };
    let ply = |split: bool| {
        let mut s = format!(
            "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
             property float z\nproperty uchar red\nelement face {}\n\
             property list uchar int vertex_indices\nproperty float quality\nend_header\n",
            p.len(),
            f.len()
        );
        for v in &vertices {
            s.push_str(&format!("{v} 200\n"));
        }
        for (k, face) in face_lines.iter().enumerate() {
            let face = if split && k == 30_000 {
                face.replacen(' ', "\n", 2)
            } else {
                face.clone()
            };
            s.push_str(&format!("{face} 0.5\n"));
        }
        s
    };
    let expected: Vec<DVec3> = p.iter().map(|q| DVec3::from(q.map(f64::from))).collect();
    let want: Vec<Vec<u32>> = f
        .iter()
        .map(|f| f.iter().map(|&i| i as u32).collect())
        .collect();
    for (name, text) in [
        ("lines.off", off(false)),
        ("split.off", off(true)),
        ("lines.ply", ply(false)),
        ("split.ply", ply(true)),
    ] {
        assert!(text.len() > 1 << 20, "several pieces");
        let m = ok(name, text.as_bytes()).mesh;
        assert_eq!(m.positions(), expected.as_slice(), "{name}");
        assert_eq!(faces(&m), want, "{name}");
        // Over a mebibyte, the file was mapped; the viewer's copy reads the same mesh.
        let copy = LoadOptions {
            copy: true,
            ..Default::default()
        };
        let path = temp_file(name, text.as_bytes());
        let copied = meshseg::io::load_with(&path, copy).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(copied.mesh, m, "{name}");
    }
}

/// Every face element is read, and counted: an empty one first made the file a point cloud.
#[test]
fn ply_face_elements_after_an_empty_one() {
    let text = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
        property float z\nelement face 0\nproperty list uchar int vertex_indices\n\
        element face 2\nproperty list uchar int vertex_indices\nend_header\n\
        0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 2 3\n";
    let m = ok("two-face-elements.ply", text.as_bytes()).mesh;
    assert_eq!(faces(&m), vec![vec![0, 1, 2], vec![0, 2, 3]]);
    // An empty one needs no list of indices: it used to fail the file.
    let bare = text.replacen(
        "element face 0\nproperty list uchar int vertex_indices\n",
        "element face 0\n",
        1,
    );
    assert_ne!(bare, text);
    let m = ok("bare-empty-face-element.ply", bare.as_bytes()).mesh;
    assert_eq!(faces(&m), vec![vec![0, 1, 2], vec![0, 2, 3]]);
}

#[test]
fn ply_uchar_int_lists_and_vertex_index_name() {
    let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n\
        property double z\nproperty double nx\nelement face 1\n\
        property list uchar uchar vertex_index\nproperty uchar red\nend_header\n\
        0 0 0 1\n1 0 0 1\n0 1 0 1\n3 0 1 2 200\n";
    let m = ok("uchar.ply", text.as_bytes()).mesh;
    assert_eq!(m.positions(), &[DVec3::ZERO, DVec3::X, DVec3::Y]);
    assert_eq!(faces(&m), vec![vec![0, 1, 2]]);
    // Behind a byte order mark, as an editor on Windows saves it.
    let bom = [&b"\xef\xbb\xbf"[..], text.as_bytes()].concat();
    assert_eq!(ok("bom.ply", &bom).mesh, m);
    // A value no one reads may be a NaN as C runtimes print it (MSVC's `-nan(ind)` and
    // `-1.#IND00`, C99's `nan(…)`), as an unused normal's is; a coordinate so is not finite.
    for nan in ["-nan(ind)", "-1.#IND00", "nan(0x8)", "1.#INF00"] {
        let text = text.replacen("0 0 0 1", &format!("0 0 0 {nan}"), 1);
        assert_eq!(ok("nan.ply", text.as_bytes()).mesh, m, "{nan}");
        let text = text.replacen("1 0 0 1", &format!("1 {nan} 0 1"), 1);
        let e = load_bytes(text.as_bytes(), Format::Ply, "nan.ply".as_ref()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "nan.ply: line 13: vertex has a coordinate that is not a finite number"
        );
    }
}

/// An element with no properties takes no bytes: one whose header counts 2^63 - 1 of them,
/// between the vertices and the faces, is passed over, in text and in binary. (Its records
/// are no longer looped over one by one: that loop read nothing, so the optimiser removed it
/// in a release build, but a debug build ran it for ever.)
#[test]
fn ply_elements_without_properties() {
    let header = |format: &str| {
        format!(
            "ply\nformat {format} 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
             property float z\nelement nothing 9223372036854775807\nelement face 1\n\
             property list uchar int vertex_indices\nend_header\n"
        )
    };
    let ascii = header("ascii") + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    let mut binary = header("binary_little_endian").into_bytes();
    for p in [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        binary.extend(p.iter().flat_map(|x| x.to_le_bytes()));
    }
    binary.push(3);
    binary.extend([0i32, 1, 2].iter().flat_map(|i| i.to_le_bytes()));
    for (name, bytes) in [
        ("none.ply", ascii.into_bytes()),
        ("none-binary.ply", binary),
    ] {
        let m = ok(name, &bytes).mesh;
        assert_eq!(m.positions(), &[DVec3::ZERO, DVec3::X, DVec3::Y], "{name}");
        assert_eq!(faces(&m), vec![vec![0, 1, 2]], "{name}");
    }
}

/// A PLY of seven points in a row of squares, one face and two records of triangle strips
/// (`tristrips`, indices with a scalar after them), the strips' element first or last.
fn ply_strips(encoding: &str, strips_first: bool) -> Vec<u8> {
    let face = "element face 1\nproperty list uchar int vertex_indices\n";
    let strips =
        "element tristrips 2\nproperty list int int vertex_indices\nproperty uchar flags\n";
    let (a, b) = if strips_first {
        (strips, face)
    } else {
        (face, strips)
    };
    let mut out = format!(
        "ply\nformat {encoding} 1.0\nelement vertex 7\nproperty float x\nproperty float y\n\
         property float z\n{a}{b}end_header\n"
    )
    .into_bytes();
    let points = [[0, 0], [0, 1], [1, 0], [1, 1], [2, 0], [2, 1], [3, 0]];
    let face: &[i32] = &[4, 6, 5];
    // Two strips, and one whose repeated vertex joins its two triangles.
    let records: [&[i32]; 2] = [&[0, 1, 2, 3, -1, 2, 3, 4, 5], &[0, 1, 2, 2, 3, 4]];
    if encoding == "ascii" {
        for [x, y] in points {
            out.extend(format!("{x} {y} 0\n").bytes());
        }
        let list = |l: &[i32]| {
            let items: Vec<String> = l.iter().map(i32::to_string).collect();
            format!("{} {}", l.len(), items.join(" "))
        };
        let face = format!("{}\n", list(face));
        let strips: String = records.iter().map(|r| format!("{} 7\n", list(r))).collect();
        let (a, b) = if strips_first {
            (strips, face)
        } else {
            (face, strips)
        };
        out.extend(format!("{a}{b}").bytes());
        return out;
    }
    for [x, y] in points {
        for c in [x as f32, y as f32, 0.0] {
            out.extend(c.to_le_bytes());
        }
    }
    let mut face_bytes = vec![face.len() as u8];
    face_bytes.extend(face.iter().flat_map(|i| i.to_le_bytes()));
    let mut strip_bytes = Vec::new();
    for r in records {
        strip_bytes.extend((r.len() as i32).to_le_bytes());
        strip_bytes.extend(r.iter().flat_map(|i| i.to_le_bytes()));
        strip_bytes.push(7);
    }
    let (a, b) = if strips_first {
        (strip_bytes, face_bytes)
    } else {
        (face_bytes, strip_bytes)
    };
    out.extend(a);
    out.extend(b);
    out
}

// Triangle strips: each strip's triangles in order, every other one reversed so that the
// strip keeps one orientation; `-1` starts a new strip; a triangle with a repeated vertex only
// joins two and is left out (its turn still counts); a face element before or after the strips.
#[test]
fn ply_triangle_strips() {
    let strips = [
        vec![0, 1, 2],
        vec![2, 1, 3],
        vec![2, 3, 4],
        vec![4, 3, 5],
        vec![0, 1, 2],
        vec![3, 2, 4],
    ];
    for encoding in ["ascii", "binary_little_endian"] {
        for strips_first in [false, true] {
            let name = format!("{encoding}-{strips_first}.ply");
            let m = ok(&name, &ply_strips(encoding, strips_first)).mesh;
            let mut expected = strips.to_vec();
            match strips_first {
                false => expected.insert(0, vec![4, 6, 5]),
                true => expected.push(vec![4, 6, 5]),
            }
            assert_eq!(faces(&m), expected, "{name}");
            assert_eq!(m.positions()[5], DVec3::new(2.0, 1.0, 0.0), "{name}");
        }
    }
    // Indices of type uint: the -1 between strips is 2^32 - 1 there.
    let unsigned: Vec<u8> = {
        let b = ply_strips("binary_little_endian", false);
        let from = b"property list int int vertex_indices";
        let at = b
            .windows(from.len())
            .position(|w| w == from)
            .expect("the strips' list");
        [
            &b[..at],
            b"property list int uint vertex_indices",
            &b[at + from.len()..],
        ]
        .concat()
    };
    let signed = ok("signed.ply", &ply_strips("binary_little_endian", false)).mesh;
    assert_eq!(ok("unsigned.ply", &unsigned).mesh, signed);
    // An index below -1 is named at its line: the header's 12, the 7 points, the face, then
    // the first strip's record.
    let bad = String::from_utf8(ply_strips("ascii", false))
        .unwrap()
        .replace("-1 2 3", "-2 2 3");
    let err = load_bytes(bad.as_bytes(), Format::Ply, "s.ply".as_ref()).unwrap_err();
    assert_eq!(
        err.to_string(),
        "s.ply: line 21: vertex index -2 is out of range"
    );
}

const TRIANGLES: [[[f32; 3]; 3]; 2] = [
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
    [[1.0, 0.0, 0.0], [1.0, 1.0, -0.0], [0.0, 1.0, 0.0]],
];

fn stl_binary(header: &[u8]) -> Vec<u8> {
    stl_binary_of(header, &TRIANGLES)
}

/// A binary STL of `triangles` (zero normals) behind an 80-byte `header`.
fn stl_binary_of(header: &[u8], triangles: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut b = header.to_vec();
    b.resize(80, b' ');
    b.extend_from_slice(&(triangles.len() as u32).to_le_bytes());
    for t in triangles {
        b.extend(std::iter::repeat_n(0u8, 12));
        for v in t.iter().flatten() {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.extend_from_slice(&[0, 0]);
    }
    b
}

/// An ASCII STL of [`TRIANGLES`] with these normals, its keywords upper-case if `caps`.
fn stl_ascii(normals: [&str; 2], caps: bool) -> String {
    let kw = |w: &str| {
        if caps {
            w.to_uppercase()
        } else {
            w.to_string()
        }
    };
    let mut text = format!("{} test\n", kw("solid"));
    for (t, normal) in TRIANGLES.iter().zip(normals) {
        text += &format!(
            "  {} {normal}\n    {}\n",
            kw("facet normal"),
            kw("outer loop")
        );
        for v in t {
            text += &format!("      {} {} {} {}\n", kw("vertex"), v[0], v[1], v[2]);
        }
        text += &format!("    {}\n  {}\n", kw("endloop"), kw("endfacet"));
    }
    text + &format!("{} test\n", kw("endsolid"))
}

#[test]
fn stl_ascii_and_binary_agree_and_weld() {
    let text = stl_ascii(["0 0 1"; 2], false);
    let ascii = ok("a.stl", text.as_bytes());
    let binary = ok("b.stl", &stl_binary(b"binary"));
    // A binary file whose header starts with "solid": told apart by its size.
    let tricky = ok("c.stl", &stl_binary(b"solid but binary"));
    assert_eq!(ascii.format, Format::Stl);
    assert_eq!(ascii.welded_vertices, 2);
    assert_eq!(binary.welded_vertices, 2);
    assert_eq!(
        ascii.mesh.positions(),
        &[DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)]
    );
    assert_eq!(faces(&ascii.mesh), vec![vec![0, 1, 2], vec![1, 3, 2]]);
    assert_eq!(ascii.mesh, binary.mesh);
    assert_eq!(tricky.mesh, binary.mesh);
}

/// What exporters write beside the plain forms reads as the same mesh: a binary count of 0
/// (written before the triangles were counted), bytes after the last record (behind a "solid"
/// header too), "SOLID" and "FACET NORMAL" in capitals, normals that are NaN (`nan`, MSVC's
/// `-1.#IND00e+000` and `-nan(ind)`, C99's `nan(…)`) or infinite, which are not used, a byte
/// order mark before the text, zeros or DOS's end-of-file mark (Ctrl-Z) after it, the whole
/// text on one line, and several solids with lines ended by CR alone or on one line.
#[test]
fn stl_as_exporters_write_it() {
    let binary = ok("plain.stl", &stl_binary(b"binary")).mesh;
    let mut zero = stl_binary(b"streamed");
    zero[80..84].copy_from_slice(&0u32.to_le_bytes());
    let mut trailing = stl_binary(b"binary");
    trailing.extend([0u8; 17]);
    let mut solid_trailing = stl_binary(b"solid but binary");
    solid_trailing.extend(b"\nextra");
    let caps = stl_ascii(
        ["nan nan nan", "-1.#IND00e+000 -1.#IND00e+000 1.#QNAN"],
        true,
    );
    let bom = [&b"\xef\xbb\xbf"[..], caps.as_bytes()].concat();
    // As MSVC's C runtime prints NaN since 2015, and C99's NaN with a payload.
    let c99 = stl_ascii(
        [
            "-nan(ind) -nan(ind) nan(snan)",
            "-inf 1.#INF00e+000 NaN(0x7_f)",
        ],
        false,
    );
    // Text padded with zeros to a block's size.
    let mut padded = stl_ascii(["0 0 1"; 2], false).into_bytes();
    padded.resize(4096 + 100, 0);
    // A name in UTF-8 (the test for zeros' text took it for binary).
    let named = stl_ascii(["0 0 1"; 2], false).replace(" test", " Würfel");
    let dos = stl_ascii(["0 0 1"; 2], false).replace('\n', "\r\n") + "\x1a";
    // All on one line: the solid's name ends at its first facet (it used to take the line).
    let one_line = stl_ascii(["0 0 1"; 2], true).replace('\n', " ");
    // A solid named "facet" is still a name, and so is one named with the words that start a
    // facet, but not followed by a facet's normal.
    let named_facet = stl_ascii(["0 0 1"; 2], false).replacen(" test\n", " facet\n", 1);
    let named_facet_normal =
        stl_ascii(["0 0 1"; 2], false).replacen(" test\n", " part facet normal v2\n", 1);
    // Two solids of a facet each, with lines ended by CR alone: the second used to be lost
    // (the line after the first's `endsolid` ran to the file's end).
    let two_solids = stl_ascii(["0 0 1"; 2], false).replacen(
        "endfacet\n",
        "endfacet\nendsolid test\nsolid second\n",
        1,
    );
    let two_solids_cr = two_solids.replace('\n', "\r");
    // And on one line (the second solid was taken for the first's end's name).
    let two_solids_one_line = two_solids.replace('\n', " ");
    // A solid named "solid" keeps its name at its end.
    let named_solid = stl_ascii(["0 0 1"; 2], false).replace(" test\n", " solid\n");
    let mut dos_padded = (stl_ascii(["0 0 1"; 2], false) + "\x1a\r\n\x1a").into_bytes();
    dos_padded.resize(4096 + 100, 0);
    // Zeros after text longer than the 4 KiB looked at for them first (they were read as text).
    let mut long_padded = stl_ascii(["0 0 1"; 2], false)
        .replace('\n', &format!("\n{}", " ".repeat(1000)))
        .into_bytes();
    long_padded.extend([0; 100]);
    for (name, bytes) in [
        ("dos.stl", dos.into_bytes()),
        ("one-line.stl", one_line.into_bytes()),
        ("named-facet.stl", named_facet.into_bytes()),
        ("named-facet-normal.stl", named_facet_normal.into_bytes()),
        ("two-solids.stl", two_solids.into_bytes()),
        ("two-solids-cr.stl", two_solids_cr.into_bytes()),
        ("two-solids-one-line.stl", two_solids_one_line.into_bytes()),
        ("named-solid.stl", named_solid.into_bytes()),
        ("dos-padded.stl", dos_padded),
        ("named.stl", named.into_bytes()),
        ("padded.stl", padded),
        ("long-padded.stl", long_padded),
        ("c99.stl", c99.into_bytes()),
        ("zero.stl", zero),
        ("trailing.stl", trailing),
        ("solid-trailing.stl", solid_trailing),
        ("caps.stl", caps.into_bytes()),
        ("bom.stl", bom),
    ] {
        assert_eq!(ok(name, &bytes).mesh, binary, "{name}");
    }
    // Text after the mark is still read, and named.
    let after = stl_ascii(["0 0 1"; 2], false) + "\x1a\nsolid b\n";
    let e = load_bytes(after.as_bytes(), Format::Stl, "a.stl".as_ref()).unwrap_err();
    // The mark stands on the line after the text's last.
    let line = stl_ascii(["0 0 1"; 2], false).lines().count() + 1;
    assert_eq!(
        e.to_string(),
        format!("a.stl: line {line}: expected 'solid', found '\\u{{1a}}'")
    );
    // A count of 0 over bytes that are not whole records is still an error.
    let mut ragged = stl_binary(b"binary");
    ragged[80..84].copy_from_slice(&0u32.to_le_bytes());
    ragged.pop();
    let e = load_bytes(&ragged, Format::Stl, "r.stl".as_ref()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "r.stl: byte 84: binary STL declares 0 triangles (84 bytes) but the file has 183 bytes"
    );
}

/// A glTF (data URI) of `positions` and the triangles `indices`.
fn gltf_triangles(positions: &[[f32; 3]], indices: &[u16]) -> Vec<u8> {
    let mut buffer: Vec<u8> = positions
        .iter()
        .flatten()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let positions_len = buffer.len();
    buffer.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    let uri = base64::engine::general_purpose::STANDARD.encode(&buffer);
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1}}]}}],
  "buffers": [{{"uri": "data:application/octet-stream;base64,{uri}", "byteLength": {}}}],
  "bufferViews": [{{"buffer": 0, "byteLength": {positions_len}}},
    {{"buffer": 0, "byteOffset": {positions_len}, "byteLength": {}}}],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": {}, "type": "VEC3",
      "min": [0, 0, 0], "max": [1, 1, 1]}},
    {{"bufferView": 1, "componentType": 5123, "count": {}, "type": "SCALAR"}}]}}"#,
        buffer.len(),
        buffer.len() - positions_len,
        positions.len(),
        indices.len()
    )
    .into_bytes()
}

// A facet with two corners at one position (a sliver some exporters write) collapses when STL
// and glTF are welded: an error that says so and where, unless dropping was asked for; then
// the other facets keep their order and the count says how many went.
#[test]
fn collapsed_facets_fail_or_are_dropped_on_request() {
    let path = std::path::Path::new("sliver");
    let drop = LoadOptions {
        drop_collapsed: true,
        ..Default::default()
    };
    // A tetrahedron, with a sliver as the third of five facets.
    let [a, b, c, d] = [
        [0.0f32, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let facets = [[a, c, b], [a, b, d], [b, b, c], [a, d, c], [b, c, d]];
    let stl = stl_binary_of(b"", &facets);
    let e = match load_bytes(&stl, Format::Stl, path) {
        Ok(_) => panic!("a collapsed facet loaded"),
        Err(e) => e,
    };
    assert!(e.collapsed_facet, "{e}");
    assert_eq!(e.location, Some(Location::Byte(84 + 2 * 50)));
    assert!(e.reason.contains("two corners at the same position"), "{e}");
    let l = load_bytes_with(&stl, Format::Stl, path, drop).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(l.dropped_facets, 1);
    assert_eq!(l.welded_vertices, 15 - 4);
    assert_eq!(
        faces(&l.mesh),
        vec![vec![0, 1, 2], vec![0, 2, 3], vec![0, 3, 1], vec![2, 1, 3]]
    );
    // Without a sliver, dropping changes nothing.
    let clean = stl_binary_of(b"", &[facets[0], facets[1], facets[3], facets[4]]);
    let with = load_bytes_with(&clean, Format::Stl, path, drop).unwrap_or_else(|e| panic!("{e}"));
    let without = load_bytes(&clean, Format::Stl, path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((with.mesh, with.dropped_facets), (without.mesh, 0));

    // glTF: vertex 3 sits where vertex 1 does, so triangle 1 collapses once they are welded.
    let gltf = gltf_triangles(&[a, b, c, b, d], &[0, 2, 1, 1, 3, 2, 0, 1, 4]);
    let e = match load_bytes(&gltf, Format::Gltf, path) {
        Ok(_) => panic!("a collapsed triangle loaded"),
        Err(e) => e,
    };
    assert!(e.collapsed_facet, "{e}");
    assert_eq!(e.location, None);
    assert!(
        e.reason
            .starts_with("triangle 1 (0-based) of mesh 0 primitive 0 (node 0) has two corners"),
        "{e}"
    );
    let l = load_bytes_with(&gltf, Format::Gltf, path, drop).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((l.dropped_facets, l.welded_vertices), (1, 1));
    assert_eq!(faces(&l.mesh), vec![vec![0, 2, 1], vec![0, 1, 3]]);

    // Every facet collapsed: nothing is left to analyse.
    let only = gltf_triangles(&[a, b, b], &[0, 1, 2]);
    let e = match load_bytes_with(&only, Format::Gltf, path, drop) {
        Ok(_) => panic!("an empty mesh loaded"),
        Err(e) => e,
    };
    assert!(e.reason.contains("no faces"), "{e}");
    // Indexed formats' faces that list a vertex twice, left with two distinct ones: an error
    // that dropping gets past, and on request left out and counted, the rest in order.
    let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 1 2\nf 1 2 4\n".to_vec();
    let off = b"OFF\n4 3 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 0 1\n3 0 1 3\n".to_vec();
    // Faces in two lines each: the value-by-value reader, not the line-per-record one.
    let off_split =
        b"OFF\n4 3 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1\n2\n3 0 0\n1\n3 0\n1 3\n".to_vec();
    let off_binary = binary_off(
        &[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ],
        &[[0, 1, 2], [0, 0, 1], [0, 1, 3]],
    );
    let ply = b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
        property float z\nelement face 3\nproperty list uchar int vertex_indices\nend_header\n\
        0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 0 1\n3 0 1 3\n"
        .to_vec();
    for (format, bytes, at) in [
        (Format::Obj, obj, "line 6"),
        (Format::Off, off, "line 8"),
        (Format::Off, off_split, "line 9"),
        (Format::Off, off_binary, "byte 91"),
        (Format::Ply, ply, "line 15"),
    ] {
        let e = match load_bytes_with(&bytes, format, path, LoadOptions::default()) {
            Ok(_) => panic!("{format:?}: a face naming a vertex twice loaded"),
            Err(e) => e,
        };
        assert!(e.collapsed_facet, "{format:?}");
        assert_eq!(
            e.to_string(),
            format!("sliver: {at}: face has fewer than 3 distinct vertices")
        );
        let l = load_bytes_with(&bytes, format, path, drop).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            faces(&l.mesh),
            vec![vec![0, 1, 2], vec![0, 1, 3]],
            "{format:?}"
        );
        assert_eq!((l.dropped_facets, l.welded_vertices), (1, 0), "{format:?}");
    }

    // An ASCII STL quad facet with two corners at one position still has three vertices: it is
    // the triangle it draws, with or without dropping, and counted as collapsed, not dropped.
    let quad = "solid q\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n\
                vertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid q\n";
    for options in [LoadOptions::default(), drop] {
        let l = load_bytes_with(quad.as_bytes(), Format::Stl, path, options)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(faces(&l.mesh), vec![vec![0, 1, 2]], "{options:?}");
        assert_eq!((l.mesh.collapsed_faces(), l.dropped_facets), (1, 0));
    }
}

#[test]
fn weld_exact_merges_signed_zero_and_keeps_order() {
    let p = [
        DVec3::X,
        DVec3::new(-0.0, 0.0, 0.0),
        DVec3::X,
        DVec3::ZERO,
        DVec3::Y,
    ];
    let mut idx = vec![0, 1, 2, 3, 4, 9];
    let (unique, merged) = weld_exact(&p, &mut idx);
    assert_eq!(unique, vec![DVec3::X, DVec3::ZERO, DVec3::Y]);
    assert!(unique[1].x.is_sign_positive());
    assert_eq!(merged, 2);
    assert_eq!(idx, vec![0, 1, 0, 1, 2, u32::MAX]);

    // Binary STL welds its f32 bits as read, with the same rule.
    let (o, x, y) = ([0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
    let stl = stl_binary_of(b"", &[[o, x, y], [[-0.0, 0.0, -0.0], y, [-1.0, 0.0, 0.0]]]);
    let l = ok("z.stl", &stl);
    assert_eq!(l.welded_vertices, 2);
    assert_eq!(faces(&l.mesh), vec![vec![0, 1, 2], vec![0, 2, 3]]);
    assert!(
        l.mesh.positions()[0].x.is_sign_positive() && l.mesh.positions()[0].z.is_sign_positive()
    );
}

// Over a hundred partitions on any number of threads: the same answer as one map in file order,
// for coordinates that are f32 values (compact keys) and for others.
#[test]
fn weld_exact_matches_a_sequential_weld_at_scale() {
    weld_at_scale(0.25);
    weld_at_scale(0.1);
}

fn weld_at_scale(step: f64) {
    // 300k corners over 40k distinct points, in a scrambled order, some written as -0.0.
    let mut s: u64 = 0x2545f4914f6cdd1d;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    let corners: Vec<DVec3> = (0..300_000)
        .map(|_| {
            let k = next() % 40_000;
            let mut c = |v: u64| {
                if v == 0 && next() % 2 == 0 {
                    -0.0
                } else {
                    v as f64 * step
                }
            };
            DVec3::new(c(k % 37), c(k / 37 % 41), c(k / (37 * 41)))
        })
        .collect();
    let indices: Vec<u32> = (0..300_000u32).rev().chain([300_000, u32::MAX]).collect();
    // The reference: the first occurrence of each key in order, numbered as met.
    let mut first = std::collections::HashMap::new();
    let mut unique = Vec::new();
    let remap: Vec<u32> = corners
        .iter()
        .map(|p| {
            let key = (*p + DVec3::ZERO).to_array().map(f64::to_bits);
            *first.entry(key).or_insert_with(|| {
                unique.push(*p + DVec3::ZERO);
                unique.len() as u32 - 1
            })
        })
        .collect();
    let expected: Vec<u32> = indices
        .iter()
        .map(|&i| remap.get(i as usize).copied().unwrap_or(u32::MAX))
        .collect();
    assert!(unique.len() > 30_000 && unique.len() <= 40_000);
    for threads in [1, 2, 5] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a thread pool");
        let mut idx = indices.clone();
        let (welded, merged) = pool.install(|| weld_exact(&corners, &mut idx));
        assert_eq!(welded.len(), unique.len(), "{threads} threads");
        assert!(
            welded
                .iter()
                .zip(&unique)
                .all(|(a, b)| a.to_array().map(f64::to_bits) == b.to_array().map(f64::to_bits)),
            "{threads} threads: positions or their order differ"
        );
        assert_eq!(merged, corners.len() - unique.len());
        assert_eq!(idx, expected, "{threads} threads");
    }
}

fn check_square(l: &Loaded) {
    let t = |x: f64, y: f64| DVec3::new(10.0 + 2.0 * x, 20.0 + 3.0 * y, 30.0);
    assert_eq!(
        l.mesh.positions(),
        &[t(0.0, 0.0), t(1.0, 0.0), t(1.0, 1.0), t(0.0, 1.0)]
    );
    assert_eq!(
        faces(&l.mesh),
        vec![vec![0, 1, 2], vec![0, 2, 3], vec![1, 2, 3]]
    );
    assert_eq!(l.welded_vertices, 3);
}

#[test]
fn gltf_with_data_uri_and_node_transforms() {
    let (buffer, positions_len) = square_buffer();
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&buffer)
    );
    let json = square_json(Some(&uri), buffer.len(), positions_len);
    let l = ok("square.gltf", json.as_bytes());
    assert_eq!(l.format, Format::Gltf);
    check_square(&l);
    // Behind a byte order mark, as an editor on Windows saves the JSON.
    let bom = [&b"\xef\xbb\xbf"[..], json.as_bytes()].concat();
    check_square(&ok("marked.gltf", &bom));
}

#[test]
fn gltf_with_external_buffer() {
    let (buffer, positions_len) = square_buffer();
    let bin = temp_file("square data.bin", &buffer);
    let name = bin
        .file_name()
        .unwrap()
        .to_str()
        .unwrap()
        .replace(' ', "%20");
    let json = square_json(Some(&name), buffer.len(), positions_len);
    let gltf = bin.with_file_name("external.gltf");
    std::fs::write(&gltf, json).unwrap();
    check_square(&load(&gltf).unwrap_or_else(|e| panic!("{e}")));
}

#[test]
fn glb_binary_chunk() {
    let (buffer, positions_len) = square_buffer();
    let json = square_json(None, buffer.len(), positions_len);
    let l = ok("square.glb", &glb(&json, &buffer));
    assert_eq!(l.format, Format::Glb);
    check_square(&l);
}

/// `glb` with a chunk of `kind` after its last, its declared length grown to match.
fn with_chunk(mut glb: Vec<u8>, kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
    glb.extend_from_slice(&(data.len() as u32).to_le_bytes());
    glb.extend_from_slice(kind);
    glb.extend_from_slice(data);
    let length = glb.len() as u32;
    glb[8..12].copy_from_slice(&length.to_le_bytes());
    glb
}

/// Chunks of types other than JSON and BIN are passed over, as the spec has readers do (they
/// were refused as "unknown chunk type"), after the BIN chunk or with none (the buffer in a
/// `data:` URI); bytes past the header's length are left, but for a BIN chunk after the JSON.
#[test]
fn glb_chunks_of_other_types_are_passed_over() {
    let (buffer, positions_len) = square_buffer();
    let json = square_json(None, buffer.len(), positions_len);
    let square = glb(&json, &buffer);
    check_square(&ok(
        "extra.glb",
        &with_chunk(square.clone(), b"XTRA", &[7; 16]),
    ));
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&buffer)
    );
    let json_only = {
        let full = glb(&square_json(Some(&uri), buffer.len(), positions_len), &[]);
        let mut g = full[..full.len() - 8].to_vec();
        let length = g.len() as u32;
        g[8..12].copy_from_slice(&length.to_le_bytes());
        g
    };
    check_square(&ok("json-only.glb", &json_only));
    check_square(&ok(
        "json-extra.glb",
        &with_chunk(json_only, b"XTRA", &[0; 8]),
    ));
    check_square(&ok("trailing.glb", &[&square[..], &[0; 8]].concat()));
    // A header that counts the JSON chunk only, as some writers did: the BIN chunk after it is
    // read, as the gltf crate read it.
    let mut short_header = square.clone();
    let json_end = 20 + u32::from_le_bytes(square[12..16].try_into().unwrap());
    short_header[8..12].copy_from_slice(&json_end.to_le_bytes());
    check_square(&ok("short-header.glb", &short_header));

    let cut = |g: &[u8]| {
        load_bytes(g, Format::Glb, "cut.glb".as_ref())
            .unwrap_err()
            .reason
    };
    let mut long = with_chunk(square.clone(), b"XTRA", &[7; 16]);
    let at = square.len();
    long[at..at + 4].copy_from_slice(&17u32.to_le_bytes());
    assert_eq!(
        cut(&long),
        format!(
            "invalid glTF: the GLB chunk at byte {at} declares 17 bytes, past the end of the \
             file at byte {}",
            long.len()
        )
    );
    let mut first = square.clone();
    first[16..20].copy_from_slice(b"XTRA");
    assert_eq!(
        cut(&first),
        "invalid glTF: the GLB's first chunk is 'XTRA', not JSON"
    );
    let mut short = square.clone();
    short[8..12].copy_from_slice(&(square.len() as u32 + 4).to_le_bytes());
    assert_eq!(
        cut(&short),
        format!(
            "invalid glTF: the GLB header declares a length of {} bytes, but the file has {}",
            square.len() + 4,
            square.len()
        )
    );
}

// Interleaved vertices (a stride over the positions) are read element by element, packed ones
// in one copy: the same square either way.
#[test]
fn gltf_strided_positions() {
    let (packed, positions_len) = square_buffer();
    let mut buffer = Vec::new();
    for v in packed[..positions_len].chunks(12) {
        buffer.extend_from_slice(v);
        buffer.extend_from_slice(&[0xab; 4]);
    }
    let strided_len = buffer.len();
    buffer.extend_from_slice(&packed[positions_len..]);
    let json = square_json(None, buffer.len(), strided_len)
        .replace(
            &format!(r#""byteOffset": 0, "byteLength": {strided_len}}}"#),
            &format!(r#""byteOffset": 0, "byteLength": {strided_len}, "byteStride": 16}}"#),
        )
        .replace(
            r#""byteOffset": 12, "componentType""#,
            r#""byteOffset": 16, "componentType""#,
        );
    assert!(json.contains("byteStride"));
    check_square(&ok("strided.glb", &glb(&json, &buffer)));
}

#[test]
fn gltf_sparse_accessors_replace_their_elements() {
    let l = ok("sparse.glb", &sparse_glb(2));
    let p = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
    assert_eq!(
        l.mesh.positions(),
        &[
            p(0.0, 0.0, 0.0),
            p(1.0, 0.0, 0.0),
            p(1.0, 1.0, 5.0),
            p(0.0, 0.0, 1.0),
            p(2.0, 0.0, 1.0),
            p(0.0, 2.0, 1.0)
        ]
    );
    assert_eq!(faces(&l.mesh), vec![vec![0, 1, 2], vec![3, 4, 5]]);
    let e = load_bytes(&sparse_glb(7), Format::Glb, "bad.glb".as_ref()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "bad.glb: mesh 0 primitive 0: accessor 0 (POSITION): sparse index 7 is out of range: the \
         accessor has 3 elements"
    );
}

/// A tetrahedron as glTF JSON (data URI): positions, one morph target that moves vertex 3 by
/// +2 in z, a second that moves every vertex, and the indices; `edit` changes the document.
fn morphed_tetrahedron(edit: impl FnOnce(&mut serde_json::Value)) -> Vec<u8> {
    let floats =
        |v: &[[f32; 3]]| -> Vec<u8> { v.iter().flatten().flat_map(|x| x.to_le_bytes()).collect() };
    let base = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let up = [
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 2.0],
    ];
    let all = [[9.0, 9.0, 9.0]; 4];
    let indices: [u16; 12] = [0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2];
    let mut buffer = [floats(&base), floats(&up), floats(&all)].concat();
    buffer.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    let uri = base64::engine::general_purpose::STANDARD.encode(&buffer);
    let vec3 = |view: usize| {
        json!({"bufferView": view, "componentType": 5126, "count": 4,
            "type": "VEC3", "min": [0, 0, 0], "max": [9, 9, 9]})
    };
    let view = |k: usize, len: usize| json!({"buffer": 0, "byteOffset": 48 * k, "byteLength": len});
    let mut doc = json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 3,
            "targets": [{"POSITION": 1}, {"POSITION": 2}]}]}],
        "buffers": [{"uri": format!("data:application/octet-stream;base64,{uri}"),
            "byteLength": buffer.len()}],
        "bufferViews": [view(0, 48), view(1, 48), view(2, 48), view(3, 24)],
        "accessors": [vec3(0), vec3(1), vec3(2),
            {"bufferView": 3, "componentType": 5123, "count": 12, "type": "SCALAR"}]
    });
    edit(&mut doc);
    doc.to_string().into_bytes()
}

// glTF's default geometry is its base positions moved by each morph target at the mesh's
// weights, or its node's where the node has its own (missing weights are 0): the targets were
// passed over, so a morphed mesh was read in its base shape.
#[test]
fn gltf_morph_targets_move_positions_by_their_weights() {
    let z3 = |l: &Loaded| l.mesh.positions()[3].z;
    let base = ok("base.gltf", &morphed_tetrahedron(|_| {}));
    assert_eq!(z3(&base), 1.0);
    let mesh_weights = morphed_tetrahedron(|d| d["meshes"][0]["weights"] = json!([0.5]));
    let l = ok("morphed.gltf", &mesh_weights);
    assert_eq!(l.mesh.positions()[..3], base.mesh.positions()[..3]);
    assert_eq!(z3(&l), 2.0);
    // Three nodes of the mesh, the second with weights of its own, each moved apart (the
    // positions would be welded).
    let two = morphed_tetrahedron(|d| {
        d["meshes"][0]["weights"] = json!([0.5, 0.0]);
        d["nodes"] = json!([{"mesh": 0}, {"mesh": 0, "weights": [1.0, 0.25],
            "translation": [5, 0, 0]}, {"mesh": 0, "translation": [0, 10, 0]}]);
        d["scenes"][0]["nodes"] = json!([0, 1, 2]);
    });
    let l = ok("two.gltf", &two);
    let p = l.mesh.positions();
    assert_eq!(p.len(), 12);
    assert_eq!((p[3].z, p[11].z), (2.0, 2.0), "the mesh's weights");
    assert_eq!(p[4], DVec3::new(5.0 + 2.25, 2.25, 2.25), "the node's own");
    assert_eq!(p[7].z, 1.0 + 2.0 + 2.25);
    // Targets that name one accessor (read once, at the sum of their weights) move by each,
    // and ones whose weights cancel not at all, though the third names a broken accessor.
    let shared = |weights: serde_json::Value| {
        morphed_tetrahedron(|d| {
            d["meshes"][0]["weights"] = weights;
            d["meshes"][0]["primitives"][0]["targets"] =
                json!([{"POSITION": 1}, {"POSITION": 1}, {"POSITION": 3}, {"POSITION": 3}]);
        })
    };
    assert_eq!(z3(&ok("shared.gltf", &shared(json!([0.25, 0.5])))), 2.5);
    // Accessors alike over one view are read once too, and ones at another offset of it are
    // not theirs: 4 and 6 read the base positions, 5 the first target's.
    let aliased = morphed_tetrahedron(|d| {
        d["meshes"][0]["weights"] = json!([0.5, 0.25, 0.5]);
        d["meshes"][0]["primitives"][0]["targets"] =
            json!([{"POSITION": 4}, {"POSITION": 5}, {"POSITION": 6}]);
        d["bufferViews"]
            .as_array_mut()
            .expect("views")
            .push(json!({"buffer": 0, "byteLength": 96}));
        let over = |offset: usize| {
            json!({"bufferView": 4, "byteOffset": offset, "componentType": 5126, "count": 4,
                "type": "VEC3", "min": [0, 0, 0], "max": [9, 9, 9]})
        };
        let accessors = d["accessors"].as_array_mut().expect("accessors");
        accessors.extend([over(0), over(48), over(0)]);
    });
    let p = ok("aliased.gltf", &aliased).mesh.positions().to_vec();
    assert_eq!((p[1], p[3]), (DVec3::X * 2.0, DVec3::Z * 2.5));
    let cancelled = ok("cancelled.gltf", &shared(json!([0.25, 0.5, 1.0, -1.0])));
    assert_eq!(cancelled.mesh.positions(), {
        let mut p = base.mesh.positions().to_vec();
        p[3].z = 2.5;
        p
    });
}

// A node of scale 0 or a zero matrix, the usual ways to hide an object, places nothing (its
// triangles all collapsed, an error); a primitive without POSITION is passed over, as the
// spec has it (it was an error); a GLB's JSON chunk may start with a byte order mark, as a
// `.gltf` may; a data URI's scheme and `base64` are read in any case (RFC 2397).
#[test]
fn gltf_hidden_nodes_and_primitives_without_positions_are_passed_over() {
    let base = ok("plain.gltf", &morphed_tetrahedron(|_| {}));
    let hidden = morphed_tetrahedron(|d| {
        d["nodes"] = json!([{"mesh": 0}, {"mesh": 0, "scale": [0, 0, 0]},
            {"mesh": 0, "matrix": [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 5, 0, 0, 1]}]);
        d["scenes"][0]["nodes"] = json!([0, 1, 2]);
        d["meshes"][0]["primitives"]
            .as_array_mut()
            .expect("primitives")
            .push(json!({"attributes": {"NORMAL": 0}, "indices": 3}));
    });
    let l = ok("hidden.gltf", &hidden);
    assert_eq!(l.mesh.positions(), base.mesh.positions());
    assert_eq!((l.mesh.face_count(), l.welded_vertices), (4, 0));
    let text = String::from_utf8(morphed_tetrahedron(|_| {})).expect("UTF-8");
    let upper = text.replace(
        "data:application/octet-stream;base64,",
        "DATA:application/octet-stream;BASE64,",
    );
    assert_ne!(upper, text);
    assert_eq!(
        ok("upper.gltf", upper.as_bytes()).mesh.positions(),
        base.mesh.positions()
    );
    let marked = glb(&format!("\u{feff}{text}"), &[]);
    assert_eq!(
        ok("marked.glb", &marked).mesh.positions(),
        base.mesh.positions()
    );
}

// Attributes an application names with `_` (`_BATCHID` of 3D Tiles), textures whose image
// only an extension gives (KHR_texture_basisu) and animations are passed over, as the spec
// allows: each made the file invalid. A `.gltf` buffer without a `uri` is told so, not a GLB's missing chunk.
#[test]
fn gltf_application_attributes_and_extension_textures_are_passed_over() {
    let batch = morphed_tetrahedron(|d| {
        d["meshes"][0]["primitives"][0]["attributes"]["_BATCHID"] = json!(0);
    });
    assert_eq!(ok("batch.gltf", &batch).mesh.face_count(), 4);
    let basisu = morphed_tetrahedron(|d| {
        d["extensionsUsed"] = json!(["KHR_texture_basisu"]);
        d["extensionsRequired"] = json!(["KHR_texture_basisu"]);
        d["images"] = json!([{"uri": "t.ktx2"}]);
        d["textures"] = json!([{"extensions": {"KHR_texture_basisu": {"source": 0}}}]);
    });
    assert_eq!(ok("basisu.gltf", &basisu).mesh.face_count(), 4);
    // Animations, which change no default geometry, with a channel aimed past the nodes
    // (KHR_animation_pointer's have no `node`, which the crate requires), and POSITION without
    // its bounds, which exporters leave out and nothing reads: each made the file invalid.
    let pointer = morphed_tetrahedron(|d| {
        d["extensionsUsed"] = json!(["KHR_animation_pointer"]);
        d["animations"] = json!([{"samplers": [{"input": 3, "output": 2}],
            "channels": [{"sampler": 0, "target": {"path": "pointer", "extensions":
                {"KHR_animation_pointer": {"pointer": "/nodes/0/translation"}}}}]}]);
    });
    assert_eq!(ok("pointer.gltf", &pointer).mesh.face_count(), 4);
    // An animation the crate reads but finds invalid is passed over too, as it is where
    // something else had the JSON mended (a scene without nodes): that decided whether it was.
    for scenes in [json!([{"nodes": [0]}]), json!([{"nodes": [0]}, {}])] {
        let invalid = morphed_tetrahedron(|d| {
            d["scenes"] = scenes;
            d["animations"] = json!([{"samplers": [{"input": 99, "output": 2}],
                "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}]}]);
        });
        assert_eq!(ok("animated.gltf", &invalid).mesh.face_count(), 4);
    }
    // A fault in the animations taken away is not named where the file's next one of the same
    // words is: that one is told without the place.
    let two_faults = morphed_tetrahedron(|d| {
        d["animations"] = json!([{"samplers": [{"input": "x", "output": 2}], "channels": []}]);
        d["meshes"][0]["primitives"][0]["indices"] = json!("x");
    });
    let e = load_bytes(&two_faults, Format::Gltf, "f.gltf".as_ref()).unwrap_err();
    assert!(e.to_string().contains("invalid type: string \"x\""), "{e}");
    assert!(!e.to_string().contains(" at line "), "{e}");
    // Beside animations without a fault, the file's fault keeps its place.
    let one_fault = morphed_tetrahedron(|d| {
        d["animations"] = json!([{"samplers": [], "channels": []}]);
        d["meshes"][0]["primitives"][0]["indices"] = json!("x");
    });
    let e = load_bytes(&one_fault, Format::Gltf, "f.gltf".as_ref()).unwrap_err();
    assert!(e.to_string().contains(" at line 1 column "), "{e}");
    // An unknown attribute name is passed over, and so is a primitive without POSITION, as
    // the spec has it; where that leaves no faces, as a misspelt POSITION does, it is named.
    let misspelt = morphed_tetrahedron(|d| {
        d["meshes"][0]["primitives"][0]["attributes"] = json!({"POSITON": 0});
    });
    // A node that hides the mesh beside it hides no triangles, and does not change that.
    let hidden = morphed_tetrahedron(|d| {
        d["meshes"][0]["primitives"][0]["attributes"] = json!({"POSITON": 0});
        d["nodes"] = json!([{"mesh": 0}, {"mesh": 0, "scale": [0, 0, 0]}]);
        d["scenes"][0]["nodes"] = json!([0, 1]);
    });
    for (file, name) in [(misspelt, "m.gltf"), (hidden, "h.gltf")] {
        let e = load_bytes(&file, Format::Gltf, name.as_ref()).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "{name}: no faces: mesh 0 primitive 0 has no POSITION attribute, and the spec \
                 has such a primitive passed over"
            )
        );
    }
    let unbounded = morphed_tetrahedron(|d| {
        let position = d["accessors"][0].as_object_mut().expect("an accessor");
        position.remove("min");
        position.remove("max");
    });
    assert_eq!(ok("unbounded.gltf", &unbounded).mesh.face_count(), 4);
    let no_uri = morphed_tetrahedron(|d| {
        d["buffers"][0].as_object_mut().map(|b| b.remove("uri"));
    });
    let e = load_bytes(&no_uri, Format::Gltf, "n.gltf".as_ref()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "n.gltf: buffer 0: has no uri, which only a GLB's buffer of its binary chunk may leave out"
    );
}

fn awkward_mesh() -> Mesh {
    let positions = vec![
        DVec3::new(0.1, 1.0 / 3.0, -2.5e-30),
        DVec3::new(1e20, -0.0, f64::MIN_POSITIVE),
        DVec3::new(123456.789, 2f64.sqrt(), -1.0),
        DVec3::new(5.0, 6.0, 7.0),
        DVec3::new(f64::EPSILON, 1e-300, 1e23 - 1e7),
    ];
    Mesh::from_polygons(positions, &[vec![0, 1, 2, 3], vec![0, 2, 4], vec![3, 1, 4]]).unwrap()
}

/// Positions read back bit for bit (−0 included), and in short text: 1e−300 was written with
/// 300 zeros, 1e20 with all its digits.
fn round_trips_in_short_text(text: &[u8], back: &Mesh, mesh: &Mesh) {
    assert_eq!(back, mesh);
    let bits = |m: &Mesh| -> Vec<[u64; 3]> {
        m.positions()
            .iter()
            .map(|p| p.to_array().map(f64::to_bits))
            .collect()
    };
    assert_eq!(bits(back), bits(mesh));
    let text = String::from_utf8_lossy(text);
    let longest = text.split_whitespace().map(str::len).max();
    assert!(longest.is_some_and(|n| n <= 24), "{longest:?}: {text}");
    assert!(text.contains(" 1e-300 ") && text.contains(" -0 "), "{text}");
}

#[test]
fn write_obj_round_trips_exactly() {
    let mesh = awkward_mesh();
    let mut out = std::io::BufWriter::new(Vec::new());
    write_obj(&mesh, &mut out).unwrap();
    let text = out.into_inner().unwrap();
    round_trips_in_short_text(&text, &ok("round.obj", &text).mesh, &mesh);
}

#[test]
fn write_off_round_trips_exactly() {
    let mesh = awkward_mesh();
    let mut out = Vec::new();
    write_off(&mesh, &mut out).unwrap();
    round_trips_in_short_text(&out, &ok("round.off", &out).mesh, &mesh);
}

#[test]
fn segmented_ply_round_trips_and_declares_its_properties() {
    // The awkward mesh plus a 300-gon, whose vertex count would not fit a uchar list count.
    let base = awkward_mesh();
    let mut positions = base.positions().to_vec();
    let ring: Vec<u32> = (0..300u32).map(|k| (positions.len() as u32) + k).collect();
    positions.extend((0..300).map(|k| {
        let a = std::f64::consts::TAU * k as f64 / 300.0;
        DVec3::new(a.cos(), a.sin(), 0.5)
    }));
    let mut polygons = faces(&base);
    polygons.push(ring);
    let mesh = Mesh::from_polygons(positions, &polygons).unwrap();
    let classes = [
        Class::SaddleConcave,
        Class::Convex,
        Class::Flat,
        Class::Concave,
    ];
    let patches = [0, 1, 2, 1];
    let mut bytes = Vec::new();
    write_segmented_ply(&mesh, &classes, &patches, &mut bytes).unwrap();

    let path = std::path::Path::new("segmented.ply");
    let back = load_bytes(&bytes, Format::Ply, path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(back.mesh, mesh);

    let end = b"end_header\n";
    let body_at = bytes
        .windows(end.len())
        .position(|w| w == end)
        .expect("a header")
        + end.len();
    let header = std::str::from_utf8(&bytes[..body_at]).unwrap();
    let lines: Vec<&str> = header.lines().collect();
    let face_at = lines
        .iter()
        .position(|l| *l == format!("element face {}", mesh.face_count()))
        .expect("face element");
    assert_eq!(
        lines[face_at + 1..],
        [
            "property list uint uint vertex_indices",
            "property uchar red",
            "property uchar green",
            "property uchar blue",
            "property uchar class",
            "property uint patch",
            "end_header",
        ]
    );
    assert!(lines.contains(&"format binary_little_endian 1.0"));
    let vertex_at = lines
        .iter()
        .position(|l| *l == format!("element vertex {}", mesh.vertex_count()))
        .expect("vertex element");
    assert_eq!(
        lines[vertex_at + 1..vertex_at + 4],
        [
            "property double x",
            "property double y",
            "property double z"
        ]
    );
    for class in Class::ALL {
        let comment = format!("comment class {} {}", class as u8, class.name());
        assert!(lines.contains(&comment.as_str()), "{header}");
    }

    // Walk the face records: count, indices, colour, class, patch.
    let mut at = body_at + 24 * mesh.vertex_count();
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap());
    for ((face, &class), &patch) in mesh.faces().zip(&classes).zip(&patches) {
        assert_eq!(u32_at(at) as usize, face.len());
        at += 4;
        for &v in face {
            assert_eq!(u32_at(at), v);
            at += 4;
        }
        assert_eq!(bytes[at..at + 3], class.colour());
        assert_eq!(bytes[at + 3], class as u8);
        assert_eq!(u32_at(at + 4), patch);
        at += 8;
    }
    assert_eq!(at, bytes.len());

    for (classes, patches) in [(&classes[..2], &patches[..]), (&classes[..], &patches[..3])] {
        let err = write_segmented_ply(&mesh, classes, patches, &mut Vec::new()).unwrap_err();
        assert_eq!(err.kind(), std::io::ErrorKind::InvalidInput);
    }
}

/// An ASCII STL of `n` facets over a grid of integer points (exact in f32 too), written as
/// exporters do, in two solids; every line is recorded, so that a test can point at one.
fn ascii_stl_grid(n: usize) -> (Vec<String>, Vec<[[f32; 3]; 3]>) {
    let mut lines = vec!["solid first part".to_string()];
    let mut triangles = Vec::new();
    for k in 0..n {
        if k == n / 2 {
            lines.push("endsolid first part".into());
            lines.push("SOLID second".into());
        }
        let (x, y) = ((k % 300) as f32, (k / 300) as f32);
        let t = if k % 2 == 0 {
            [[x, y, 0.0], [x + 1.0, y, 0.0], [x, y + 1.0, 0.5]]
        } else {
            [
                [x + 1.0, y, 0.0],
                [x + 1.0, y + 1.0, 0.5],
                [x, y + 1.0, 0.5],
            ]
        };
        lines.push("  facet normal 0.000000e+00 0.000000e+00 1.000000e+00".into());
        lines.push("    outer loop".into());
        for v in t {
            lines.push(format!("      vertex {:e} {:e} {:e}", v[0], v[1], v[2]));
        }
        lines.push("    endloop".into());
        lines.push(
            if k % 7 == 0 {
                "  ENDFACET\r"
            } else {
                "  endfacet"
            }
            .into(),
        );
        triangles.push(t);
    }
    lines.push("endsolid second".into());
    (lines, triangles)
}

// Files of several megabytes are read in pieces in parallel; the result is the binary file's,
// and an error or a sliver deep inside names its line as the one-piece reader does.
#[test]
fn ascii_stl_in_pieces() {
    let n = 40_000;
    let (lines, triangles) = ascii_stl_grid(n);
    let text = lines.join("\n") + "\n";
    assert!(text.len() > 4 << 20, "several pieces");
    let ascii = ok("pieces.stl", text.as_bytes());
    let binary = ok("pieces-binary.stl", &stl_binary_of(b"", &triangles));
    assert_eq!(ascii.mesh, binary.mesh);
    assert_eq!(ascii.welded_vertices, binary.welded_vertices);

    // The line of the 30 000th facet's second vertex, 1-based.
    let second_vertex = |lines: &[String]| {
        lines
            .iter()
            .enumerate()
            .filter(|(_, l)| l.trim_start().starts_with("vertex"))
            .nth(3 * 30_000 + 1)
            .map(|(i, _)| i + 1)
            .expect("a vertex line")
    };
    let at = second_vertex(&lines);
    let mut bad = lines.clone();
    bad[at - 1] = "      vertex 1 x 2".into();
    let path = temp_file("pieces-bad.stl", (bad.join("\n") + "\n").as_bytes());
    let e = load(&path).map(|_| ()).expect_err("a bad number");
    assert_eq!(e.location, Some(Location::Line(at)), "{e}");
    assert!(e.reason.contains("expected a number, found 'x'"), "{e}");

    // Its second vertex moved onto its first: a sliver, named by its facet's line.
    let mut sliver = lines.clone();
    sliver[at - 1] = sliver[at - 2].clone();
    let path = temp_file("pieces-sliver.stl", (sliver.join("\n") + "\n").as_bytes());
    let e = load(&path).map(|_| ()).expect_err("a sliver");
    assert!(e.collapsed_facet, "{e}");
    assert_eq!(e.location, Some(Location::Line(at - 3)), "{e}");

    // Megabytes of blank lines inside a facet, where pieces are cut: read once, not once per
    // line in the search for a facet line.
    let blank = format!(
        "solid s\n{}\n{}{}\nendsolid s\n",
        lines[1..4].join("\n"),
        "\n \r\n".repeat(3 << 20),
        lines[4..8].join("\n")
    );
    let l = ok("pieces-blank.stl", blank.as_bytes());
    assert_eq!(l.mesh.face_count(), 1);

    // A piece that cannot stand alone (here a solid that is never closed) falls back to the
    // one-piece reader and its message.
    let open = lines[..lines.len() - 1].join("\n");
    let path = temp_file("pieces-open.stl", open.as_bytes());
    let e = load(&path).map(|_| ()).expect_err("no endsolid");
    assert!(e.reason.contains("expected 'endsolid'"), "{e}");
}

/// Lines ended by a carriage return alone (classic Mac OS) read as lines in every text format,
/// as the same file with LF does. A binary PLY's body keeps its CR bytes: its face indices
/// 13 are `0D 00 00 00`.
#[test]
fn lines_ended_by_cr_alone_read_as_lines() {
    let ply_ascii = String::from_utf8(ply("ascii")).expect("text");
    let stl = stl_ascii(["0 0 1"; 2], false);
    for (name, text) in [
        (
            "mac.obj",
            "# made on a Mac\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n",
        ),
        (
            "mac.off",
            "OFF\n# a comment\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n",
        ),
        ("mac.ply", ply_ascii.as_str()),
        ("mac.stl", stl.as_str()),
    ] {
        let lf = ok(name, text.as_bytes());
        let cr = ok(name, text.replace('\n', "\r").as_bytes());
        assert_eq!(cr.mesh, lf.mesh, "{name}");
        assert!(cr.mesh.face_count() > 0, "{name}");
        // However long the first line: one of 5000 bytes (a comment, a solid's name) had the
        // file read as one line.
        let long = match name {
            "mac.stl" => text.replacen("solid", &format!("solid {}", "n".repeat(5000)), 1),
            "mac.ply" => text.replacen("ply\n", &format!("ply\ncomment {}\n", "c".repeat(5000)), 1),
            _ => format!("# {}\n{text}", "c".repeat(5000)),
        };
        let cr = ok(name, long.replace('\n', "\r").as_bytes());
        assert_eq!(cr.mesh, lf.mesh, "{name}, a long first line");
    }
    // A header's CRs only: the first body byte may be 0x0A (an x of 0x3F80000A, little
    // endian) or 0x0D, and a comment may name `end_header`.
    let cr_header = |lf: &[u8], body: usize| {
        let mut cr: Vec<u8> = lf[..body]
            .iter()
            .map(|&b| if b == b'\n' { b'\r' } else { b })
            .collect();
        cr.extend_from_slice(&lf[body..]);
        cr
    };
    let (mut p, f) = grid_triangles(4);
    for first in [0x3F80_000A, 0x3F80_000D] {
        p[0][0] = f32::from_bits(first);
        let (lf, body) = binary_ply(&p, &f, false);
        assert!(lf[body..].windows(4).any(|w| w == [13, 0, 0, 0]));
        assert_eq!(lf[body], first as u8);
        let want = ok("bin.ply", &lf).mesh;
        let cr = cr_header(&lf, body);
        assert_eq!(ok("mac-bin.ply", &cr).mesh, want);
        // The header's last line ended CR LF, or CR CR LF, among CR lines: the LF is not the
        // body's.
        for end in ["\n", "\r\n"] {
            let mixed = [&cr[..body], end.as_bytes(), &cr[body..]].concat();
            assert_eq!(ok("mixed.ply", &mixed).mesh, want, "{end:?}");
        }
        let commented = String::from_utf8_lossy(&lf[..body])
            .replace("ply\n", "ply\ncomment written up to end_header by hand\n")
            .into_bytes();
        let lf = [commented.as_slice(), &lf[body..]].concat();
        assert_eq!(
            ok("comment.ply", &cr_header(&lf, commented.len())).mesh,
            want
        );
    }
    // Read a byte early, as if the LF after `end_header\r` were the body's, a body whose last
    // vertex ends in a 0 byte leaves a byte over and reads shifted faces, which collapse: with
    // such faces dropped, that reading loaded a wrong mesh. The LF ends the header first.
    let mut mixed = b"ply\rformat binary_little_endian 1.0\relement vertex 4\rproperty float x\r\
        property float y\rproperty float z\relement face 4\r\
        property list uchar int vertex_indices\rend_header\r\n"
        .to_vec();
    for v in [
        [0.0f32, 0.0, 1.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ] {
        mixed.extend(v.iter().flat_map(|x| x.to_le_bytes()));
    }
    for f in [[0i32, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]] {
        mixed.push(3);
        mixed.extend(f.iter().flat_map(|i| i.to_le_bytes()));
    }
    let dropping = LoadOptions {
        drop_collapsed: true,
        ..LoadOptions::default()
    };
    let l = load_bytes_with(&mixed, Format::Ply, "mixed.ply".as_ref(), dropping)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((l.mesh.face_count(), l.dropped_facets), (4, 0));
    assert_eq!(l.mesh.positions()[0], DVec3::Z);
    // Broken under both readings (an index past the vertices), it is the first reading's
    // error that is named, and the second, which loads only without some faces, is not taken.
    let at = mixed.len() - 4;
    mixed[at..].copy_from_slice(&7i32.to_le_bytes());
    let e = load_bytes_with(&mixed, Format::Ply, "mixed.ply".as_ref(), dropping)
        .expect_err("index 7 of 4 vertices");
    assert!(e.to_string().contains("face refers to vertex 7"), "{e}");
    let commented = ply_ascii.replace("ply\n", "ply\ncomment up to end_header\n");
    assert_eq!(
        ok("comment.ply", commented.replace('\n', "\r").as_bytes()).mesh,
        ok("a.ply", ply_ascii.as_bytes()).mesh
    );
    // A binary OFF's body keeps its CR bytes: the index 13 of its second triangle.
    let (q, _) = grid_triangles(3);
    let lf = binary_off(&q, &[[0, 1, 4], [12, 13, 9]]);
    let cr = [b"OFF BINARY\r".as_slice(), &lf[11..]].concat();
    assert!(lf.starts_with(b"OFF BINARY\n"));
    assert_eq!(ok("mac-bin.off", &cr).mesh, ok("bin.off", &lf).mesh);
    // A binary STL whose header's first line end is a CR is not text. Made LF lines, its
    // sliver's corners differed (the first's z ends in 0x0D and the next x begins 0x0A: a CR
    // LF, left; the second's CR alone became an LF), and it loaded without dropping it.
    let (lf_x, cr_z) = (f32::from_bits(0x3F00_000A), f32::from_bits(0x0D40_0000));
    let sliver = [[lf_x, 1.0, cr_z], [lf_x, 1.0, cr_z], [2.0, 0.0, 0.0]];
    let stl = stl_binary_of(b"\rbinary", &[sliver, TRIANGLES[0]]);
    let l = load_bytes_with(&stl, Format::Stl, "cr-header.stl".as_ref(), dropping)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((l.mesh.face_count(), l.dropped_facets), (1, 1));
    let corner = DVec3::new(f64::from(lf_x), 1.0, f64::from(cr_z));
    assert!(l.mesh.positions().contains(&corner));
}
