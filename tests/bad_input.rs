//! Broken files: each must give an `Err` (never a panic) whose message names the file, the
//! line or byte, and the reason.

mod common;

use std::path::Path;

use common::{
    XorShift, binary_ply, glb, grid_triangles, json_is_finite, outputs_are_finite,
    report_is_finite, sparse_glb, square_buffer, square_json, swap_token, temp_file,
};
use meshseg::io::{Format, LoadError, LoadOptions, Loaded, load, load_bytes, load_bytes_with};
use meshseg::pipeline::Document;

/// Loads `bytes` as a file called `name` and returns the error message, which must name it.
fn err(name: &str, bytes: &[u8]) -> String {
    let path = temp_file(name, bytes);
    match load(&path) {
        Ok(l) => panic!(
            "{name}: loaded {} faces, expected an error",
            l.mesh.face_count()
        ),
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with(&format!("{}: ", path.display())), "{msg}");
            msg.split_once(": ").unwrap().1.to_string()
        }
    }
}

#[test]
fn empty_missing_and_unknown() {
    for name in ["e.obj", "e.off", "e.ply", "e.stl", "e.gltf", "e.glb"] {
        assert_eq!(err(name, b""), "the file is empty");
        // Nor what each reader first misses (an OFF's header was "only comments").
        for blank in [&b" \r\n\t\n"[..], b"\xef\xbb\xbf", b"\xef\xbb\xbf\n\n"] {
            assert_eq!(
                err(name, blank),
                "the file holds only blank space",
                "{name}"
            );
        }
    }
    let missing = Path::new("surely/not/here.obj");
    let e = load(missing).unwrap_err().to_string();
    assert!(e.starts_with("surely/not/here.obj: cannot read"), "{e}");
    assert_eq!(
        err("mesh.xyz", b"1 2 3"),
        "unknown extension .xyz; meshseg reads .obj, .gltf, .glb, .ply, .stl, .off"
    );
    // A name that names nothing is told so, whatever its extension (it was told it had none).
    let e = load(Path::new("surely/not/here")).unwrap_err().to_string();
    assert!(e.starts_with("surely/not/here: cannot read"), "{e}");
}

/// A device named as a mesh (a link to `/dev/zero`, a terminal) is refused: it never ends, and
/// was read until memory ran out. A pipe ends, and is read.
#[cfg(unix)]
#[test]
fn devices_are_not_mesh_files() {
    let dir = std::env::temp_dir().join(format!("meshseg-devices-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let zero = dir.join("zero.obj");
    let _ = std::fs::remove_file(&zero);
    std::os::unix::fs::symlink("/dev/zero", &zero).expect("link");
    let e = load(&zero).unwrap_err().to_string();
    assert_eq!(
        e,
        format!("{}: is a device, not a mesh file", zero.display())
    );
    let pipe = dir.join("pipe.obj");
    let _ = std::fs::remove_file(&pipe);
    let made = std::process::Command::new("mkfifo").arg(&pipe).status();
    assert!(made.is_ok_and(|s| s.success()), "mkfifo");
    let writer = {
        let pipe = pipe.clone();
        std::thread::spawn(move || std::fs::write(pipe, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"))
    };
    let read = load(&pipe).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(read.mesh.face_count(), 1);
    writer.join().expect("writer").expect("written");
}

#[test]
fn garbage_text() {
    assert_eq!(
        err("g.obj", b"v 0 0 0\nhello world\n"),
        "line 2: 'hello' is not an OBJ statement"
    );
    assert_eq!(
        err("g2.obj", b"v 0 0 0\nv 1 x 0\n"),
        "line 2: expected a number, found 'x'"
    );
    assert_eq!(
        err("g3.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 three\n"),
        "line 4: expected a vertex index, found 'three'"
    );
    // Texture and normal indices are not used, but must be indices.
    for corner in ["3/x/y", "3/1/1/1", "3/1x", "3//-", "3/1/+"] {
        assert_eq!(
            err(
                "g5.obj",
                format!("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 {corner}\n").as_bytes()
            ),
            format!(
                "line 4: expected texture and normal indices after the vertex index (as in 1/2/3 \
                 or 1//3), found '{corner}'"
            )
        );
    }
    assert_eq!(
        err("g6.obj", b"v 0 0 0 nan\n"),
        "line 1: value 'nan' is not a finite number"
    );
    assert_eq!(
        err("g4.obj", b"v 0 0\n"),
        "line 1: a vertex needs 3 coordinates (optionally w or r g b), found 2 numbers"
    );
    assert!(err("g.off", b"hello\n3 1 0\n").starts_with("line 1: expected an OFF header"));
    assert!(err("g.ply", b"hello\n").starts_with("line 1: not a PLY file"));
    // A number where the header declares an integer is named as what it is not.
    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
        property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
        0 0 0\n1 0 0\n0 1 0\n3 0 1 2.5\n";
    assert_eq!(
        err("g2.ply", ply.as_bytes()),
        "line 13: expected an integer (the property is int), found '2.5'"
    );
    assert_eq!(
        err("g3.ply", ply.replace("1 0 0\n", "1 z 0\n").as_bytes()),
        "line 11: expected a number, found 'z'"
    );
    assert!(err("g.stl", b"hello world this is not an stl").contains("not an STL file"));
    assert!(err("g.gltf", b"{not json").starts_with("invalid glTF"));
    assert_eq!(
        err("g.glb", b"glTF\x02\0\0\0\x08\0\0\0JSON"),
        "invalid glTF: the GLB header declares a length of 8 bytes, less than the header's own 12"
    );
    let e = err(
        "g2.stl",
        b"solid x\n facet normal 0 0 1\n outer loop\n vertex 0 0 zero\n",
    );
    assert_eq!(e, "line 4: expected a number, found 'zero'");
}

/// A GLB's JSON chunk is read as JSON even where it starts with `glTF`: the crate's reader
/// took such a chunk for a GLB inside the GLB, so a whole GLB there loaded as if it were the
/// file, and a GLB header there with a length under its own overflowed.
#[test]
fn a_glb_whose_json_chunk_is_a_glb_is_refused() {
    let (buffer, positions_len) = square_buffer();
    let inner = glb(&square_json(None, buffer.len(), positions_len), &buffer);
    for (what, json) in [
        ("a whole GLB", inner),
        (
            "a GLB header of length 0",
            b"glTF\x02\0\0\0\0\0\0\0".to_vec(),
        ),
    ] {
        let mut outer = b"glTF\x02\0\0\0".to_vec();
        outer.extend_from_slice(&(20 + json.len() as u32).to_le_bytes());
        outer.extend_from_slice(&(json.len() as u32).to_le_bytes());
        outer.extend_from_slice(b"JSON");
        outer.extend_from_slice(&json);
        assert_eq!(
            err("nested.glb", &outer),
            "invalid glTF: expected value at line 1 column 1",
            "{what}"
        );
    }
}

#[test]
fn binary_garbage() {
    let junk: Vec<u8> = (0..=255u8).cycle().take(300).collect();
    for name in ["b.obj", "b.off", "b.ply", "b.stl", "b.gltf", "b.glb"] {
        err(name, &junk);
    }
    assert!(err("b2.obj", &junk[1..]).starts_with("line 1: "));
    let e = err("bom.obj", b"\xef\xbb\xbfv 0 0 0\nf 1 1 1\n");
    assert_eq!(e, "line 2: face has fewer than 3 distinct vertices");
}

#[test]
fn truncated_files() {
    let off = "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1\n";
    assert_eq!(
        err("t.off", off.as_bytes()),
        "line 8: the file ends early: expected 2 faces, found 1 (face 1 lists 3 vertices, 2 there)"
    );
    assert_eq!(
        err(
            "t-count.off",
            b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4294967296 0 1 2\n"
        ),
        "line 6: the file ends early: expected 1 face, found 0 (face 0 lists 4294967296 \
         vertices, 3 there)"
    );
    let off = "OFF\n12 1 0\n0 0 0\n1 0 0\n";
    assert_eq!(
        err("t2.off", off.as_bytes()),
        "line 4: the file ends early: expected 12 vertices, found 2"
    );
    // One is counted as one (it was "1 faces", "1 vertices").
    assert_eq!(
        err("t3.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n"),
        "line 5: the file ends early: expected 1 face, found 0"
    );
    assert_eq!(
        err("t4.off", b"OFF\n1 1 0\n0 0 0\n3 0 1 2\n"),
        "line 4: face refers to vertex 1 (0-based), but there is only 1 vertex"
    );
    assert_eq!(
        err("t5.obj", b"v 0 0 0\nf 1 1 2\n"),
        "line 2: vertex index 2 is out of range: the file has 1 vertex"
    );

    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
        property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n\
        0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    assert_eq!(
        err("t.ply", ply.as_bytes()),
        "line 13: the file ends early: expected 2 faces, found 1"
    );
    let mut bin = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n\
        property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n\
        end_header\n"
        .to_vec();
    let header = bin.len();
    bin.extend(std::iter::repeat_n(0u8, 30));
    assert_eq!(
        err("t2.ply", &bin),
        format!(
            "byte {}: the file ends early: expected 3 vertices, found 2",
            header + 28
        )
    );

    // A list that claims more than the file holds says so, and how many it has.
    let mut bin = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n\
        property float y\nproperty float z\nelement face 1\n\
        property list uint int vertex_indices\nend_header\n"
        .to_vec();
    bin.extend(std::iter::repeat_n(0u8, 36));
    bin.extend(3_000_000_000u32.to_le_bytes());
    bin.extend([0i32, 1, 2].iter().flat_map(|i| i.to_le_bytes()));
    let e = err("t4.ply", &bin);
    assert!(
        e.ends_with(
            "the file ends early: expected 1 face, found 0 (face 0 lists 3000000000 vertices, 3 \
             there)"
        ),
        "{e}"
    );

    // A face count whose records could not be addressed (builds with overflow checks, such as
    // `cargo test` without `--release`, panicked on it).
    let mut bin = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n\
        property float y\nproperty float z\nelement face 9000000000000000000\n\
        property list uchar int vertex_indices\nend_header\n"
        .to_vec();
    let header = bin.len();
    bin.extend(std::iter::repeat_n(0u8, 36));
    bin.push(3);
    bin.extend([0i32, 1, 2].iter().flat_map(|i| i.to_le_bytes()));
    assert_eq!(
        err("t3.ply", &bin),
        format!(
            "byte {}: the file ends early: expected 9000000000000000000 faces, found 1",
            header + 49
        )
    );

    let mut stl = vec![b' '; 80];
    stl.extend_from_slice(&3u32.to_le_bytes());
    stl.extend(std::iter::repeat_n(0u8, 120));
    assert_eq!(
        err("t.stl", &stl),
        "byte 184: the file ends early: expected 3 triangles, found 2"
    );
    let stl = "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n";
    assert_eq!(
        err("t2.stl", stl.as_bytes()),
        "line 4: the file ends early: expected 'endloop'"
    );
    // A binary STL whose header begins with "solid", cut short, is still binary.
    let mut solid = b"solid binary".to_vec();
    solid.resize(80, b' ');
    solid.extend_from_slice(&3u32.to_le_bytes());
    for _ in 0..2 {
        let corners = [
            0.0f32, 0.0, 1.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.5, 0.0,
        ];
        solid.extend(corners.iter().flat_map(|x| x.to_le_bytes()));
        solid.extend_from_slice(&[0, 0]);
    }
    assert_eq!(
        err("t3.stl", &solid),
        "byte 184: the file ends early: expected 3 triangles, found 2"
    );
    // Cut off after its count, whose zeros end the file.
    assert_eq!(
        err("t5.stl", &solid[..84]),
        "byte 84: the file ends early: expected 3 triangles, found 0"
    );
    // A zero byte in ASCII text is an error at its line: it was read as binary, whose count,
    // from the text's bytes 80 to 83, ran past the file.
    let stray =
        format!("{stl}   vertex 1 0\0 0\n   vertex 0 1 0\n  endloop\n endfacet\nendsolid x\n");
    assert_eq!(
        err("t4.stl", stray.as_bytes()),
        "line 5: expected a number, found '0\\0'"
    );
    // A vertex a coordinate short is named at its line, not at the keyword after it, which was
    // read as its coordinate ("line 6: expected a number, found 'vertex'").
    for line in [5, 6] {
        let lines: Vec<String> = [
            "solid q",
            "facet normal 0 0 1",
            "outer loop",
            "vertex 0 0 0",
            "vertex 1 0 0",
            "vertex 0 1 0",
            "endloop",
            "endfacet",
            "endsolid q",
        ]
        .iter()
        .enumerate()
        .map(|(i, l)| match i + 1 == line {
            true => l.rsplit_once(' ').map_or(*l, |(kept, _)| kept).to_string(),
            false => l.to_string(),
        })
        .collect();
        assert_eq!(
            err("short.stl", lines.join("\n").as_bytes()),
            format!("line {line}: a vertex needs 3 coordinates, found 2")
        );
    }
    // A word that is no number on the next line is what was found there.
    assert_eq!(
        err(
            "junk.stl",
            b"solid q\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0\n0x\n"
        ),
        "line 6: expected a number, found '0x'"
    );
    assert_eq!(
        err(
            "nanq.stl",
            b"solid q\nfacet normal 0 0 1\nouter loop\nvertex 0 0\nNaNQ\nvertex 0 1 0\n"
        ),
        "line 5: expected a number, found 'NaNQ'"
    );
    // On one line, the keyword is what was found.
    assert_eq!(
        err(
            "short-one-line.stl",
            b"solid a facet normal 0 0 1 outer loop vertex 0 0 vertex 1 0 0 vertex 0 1 0 \
              endloop endfacet endsolid a"
        ),
        "line 1: expected a number, found 'vertex'"
    );
    // On one line, a facet whose normal is not three numbers is a facet still, and its normal
    // is named (it was taken into the solid's name, and the facet lost without a word).
    let facet = "outer loop vertex 0 0 0 vertex 1 0 0 vertex 0 1 0 endloop endfacet";
    for (normal, found) in [("0 0 x", "x"), ("0 1", "outer")] {
        let text = format!("solid a facet normal {normal} {facet} endsolid a\n");
        assert_eq!(
            err("one-line.stl", text.as_bytes()),
            format!("line 1: expected a number, found '{found}'")
        );
    }
    // So is a broken solid after others in a file of lines ended by CR alone (the solids after
    // the first were lost, and the error with them).
    let text = format!(
        "solid a\nfacet normal 0 0 1\n{}\nendsolid a\nsolid b\nfacet normal 0 0 1\nouter loop\n\
         vertex 1 x 1\n",
        facet
            .replace(' ', "\n")
            .replace("outer\nloop", "outer loop")
    );
    let line = text.lines().count();
    assert_eq!(
        err("cr.stl", text.replace('\n', "\r").as_bytes()),
        format!("line {line}: expected a number, found 'x'")
    );
}

#[test]
fn indices_out_of_range() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 3\nf 1 2 4\n";
    assert_eq!(
        err("r.obj", obj.as_bytes()),
        "line 6: vertex index 4 is out of range: the file has 3 vertices"
    );
    // A statement meshseg skips, whose comment ends in `\`, ends at its line: the face after
    // it is read (and found bad there).
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a # C:\\\nf 1 2 4\nf 1 2 3\n";
    assert_eq!(
        err("r1.obj", obj.as_bytes()),
        "line 5: vertex index 4 is out of range: the file has 3 vertices"
    );
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n";
    assert_eq!(
        err("r2.obj", obj.as_bytes()),
        "line 4: relative vertex index -4 points before the first vertex"
    );
    // Past u32, an index is named as written, its sign and its digits (it is clamped as read).
    for (index, says) in [
        (
            "-99999999999999999999",
            "relative vertex index -99999999999999999999 points before the first vertex",
        ),
        (
            "-4294967297",
            "relative vertex index -4294967297 points before the first vertex",
        ),
        (
            "99999999999999999999/2",
            "vertex index 99999999999999999999 is out of range",
        ),
    ] {
        let obj = format!("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 {index}\n");
        assert_eq!(err("r3.obj", obj.as_bytes()), format!("line 4: {says}"));
    }
    let off = "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 3\n";
    assert_eq!(
        err("r.off", off.as_bytes()),
        "line 7: face refers to vertex 3 (0-based), but there are only 3 vertices"
    );
    let off = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n";
    assert_eq!(
        err("r2.off", off.as_bytes()),
        "line 6: vertex index -1 is out of range"
    );
    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
        property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
        0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n";
    assert_eq!(
        err("r.ply", ply.as_bytes()),
        "line 13: face refers to vertex 7 (0-based), but there are only 3 vertices"
    );
    // A text record may span lines: a bad index, or a negative length, is named at its own line,
    // not at the line of the value before it; a binary one at its byte.
    let header = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
        property float z\nelement face 1\nproperty list int int vertex_indices\nend_header\n\
        0 0 0\n1 0 0\n0 1 0\n";
    let ply = format!("{header}3 0 1\n-2\n");
    assert_eq!(
        err("r3.ply", ply.as_bytes()),
        "line 14: vertex index -2 is out of range"
    );
    // A coordinate declared as a list is an error (it was passed over, leaving 0), named at
    // its header line; so is a missing one, at its element's, and a second vertex element.
    let listed = header.replace("property float y", "property list uchar float y");
    assert_eq!(
        err("r5.ply", listed.as_bytes()),
        "line 5: the vertex element's y is a list, not a number"
    );
    for (from, to, says) in [
        (
            "property float z\n",
            "",
            "line 3: the vertex element lacks z",
        ),
        (
            "property float x\nproperty float y\n",
            "",
            "line 3: the vertex element lacks x and y",
        ),
        (
            "property float x\nproperty float y\nproperty float z\n",
            "property uchar red\n",
            "line 3: the vertex element lacks x, y and z",
        ),
        (
            "element face 1",
            "element vertex 1\nproperty float x\nelement face 1",
            "line 7: a second vertex element",
        ),
        // A second x (or face list) leaves which one is meant unknown: the first was taken.
        (
            "property float z\n",
            "property float z\nproperty float x\n",
            "line 7: the vertex element has a second property x (the first at line 4): which \
             one is the coordinate cannot be told",
        ),
        (
            "vertex_indices\n",
            "vertex_indices\nproperty list int int vertex_index\n",
            "line 9: the face element has a second vertex index list, vertex_index: which one \
             holds the corners cannot be told",
        ),
    ] {
        let ply = header.replace(from, to);
        assert_eq!(err("r6.ply", ply.as_bytes()), says);
    }
    // An empty face element needs no list, and so none of its two lists is read.
    let empty = header.replace("element face 1", "element face 0").replace(
        "vertex_indices\n",
        "vertex_indices\nproperty list int int vertex_indices\nelement face 1\n\
             property list int int vertex_indices\n",
    ) + "3 0 1 2\n";
    let loaded = load_bytes(empty.as_bytes(), Format::Ply, "empty.ply".as_ref());
    assert_eq!(loaded.expect("loads").mesh.face_count(), 1);
    let mut ply = header
        .replace("ascii", "binary_little_endian")
        .replace("0 0 0\n1 0 0\n0 1 0\n", "")
        .into_bytes();
    let body = ply.len();
    for x in [0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        ply.extend(x.to_le_bytes());
    }
    ply.extend((-3i32).to_le_bytes());
    assert_eq!(
        err("r4.ply", &ply),
        format!("byte {}: negative list length -3", body + 36)
    );
}

#[test]
fn obj_index_zero() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n";
    assert_eq!(
        err("z.obj", obj.as_bytes()),
        "line 4: vertex index 0: OBJ indices start at 1"
    );
}

#[test]
fn faces_with_too_few_distinct_vertices() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n# comment\nf 1 1 2\n";
    assert_eq!(
        err("d.obj", obj.as_bytes()),
        "line 6: face has fewer than 3 distinct vertices"
    );
    // A line may begin with `\r` (line ends written `\n\r`): the face after it is still counted
    // on its own line.
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\n\rf 1 2 3\n\rf 1 1 2\n\rf 1 2 3\n";
    assert_eq!(
        err("r.obj", obj.as_bytes()),
        "line 5: face has fewer than 3 distinct vertices"
    );
    let off = "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 2 2 1\n";
    assert_eq!(
        err("d.off", off.as_bytes()),
        "line 7: face has fewer than 3 distinct vertices"
    );
    let stl = "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0 0 0\nvertex 1 0 0\n\
        endloop\nendfacet\nendsolid x\n";
    assert_eq!(
        err("d.stl", stl.as_bytes()),
        "line 2: facet has two corners at the same position (a zero-area sliver), so welding \
         leaves it fewer than 3 distinct vertices"
    );
}

#[test]
fn non_finite_coordinates() {
    let base = "v 1 0 0\nv 0 1 0\nf 1 2 3\n";
    assert_eq!(
        err("n.obj", format!("v nan 0 0\n{base}").as_bytes()),
        "line 1: coordinate 'nan' is not a finite number"
    );
    assert_eq!(
        err("i.obj", format!("v 0 0 0\nv 1e999 0 0\n{base}").as_bytes()),
        "line 2: coordinate '1e999' is not a finite number"
    );
    let off = "OFF\n3 1 0\n0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n";
    assert_eq!(
        err("i.off", off.as_bytes()),
        "line 4: coordinate 'inf' is not a finite number"
    );
    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
        property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
        0 0 0\n1 0 NaN\n0 1 0\n3 0 1 2\n";
    assert_eq!(
        err("n.ply", ply.as_bytes()),
        "line 11: vertex has a coordinate that is not a finite number"
    );
    // As C runtimes print them: MSVC's `1.#INF00`, whose `#` starts no comment (OBJ and OFF
    // read it as `1.`, silently), and C99's `nan(ind)`.
    let facet = |z: &str| {
        format!(
            "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n\
             vertex 0 1 {z}\nendloop\nendfacet\nendsolid s\n"
        )
    };
    for (name, text, line, value) in [
        (
            "m.obj",
            format!("v 0 0 0\nv 1 0 1.#INF00\n{base}"),
            2,
            "coordinate '1.#INF00'",
        ),
        (
            "w.obj",
            format!("v 0 0 0 -1.#IND\n{base}"),
            1,
            "value '-1.#IND'",
        ),
        (
            "c.obj",
            format!("v 0 0 0\nv 0 nan(ind) 0\n{base}"),
            2,
            "coordinate 'nan(ind)'",
        ),
        (
            "m.off",
            off.replace("1 inf 0", "1 0 1.#INF"),
            4,
            "coordinate '1.#INF'",
        ),
        (
            "q.off",
            off.replace("1 inf 0", "1 1.#QNAN 0"),
            4,
            "coordinate '1.#QNAN'",
        ),
        (
            "m.stl",
            facet("1.#INF00e+000"),
            6,
            "coordinate '1.#INF00e+000'",
        ),
        ("c.stl", facet("nan(ind)"), 6, "coordinate 'nan(ind)'"),
    ] {
        let said = format!("line {line}: {value} is not a finite number");
        assert_eq!(err(name, text.as_bytes()), said);
    }
    // A comment glued to a number, or one that names such a value, is still a comment.
    for (name, text) in [
        ("g.obj", format!("v 0 0 0\nv 1 0 0#1.#INF\n{base}")),
        ("g.off", off.replace("1 inf 0", "1 0 0 # 1.#INF")),
        ("h.off", off.replace("1 inf 0", "1 0 0#INF")),
        ("i.off", off.replace("1 inf 0", "1 0 0.#Index of rows")),
        ("i.obj", format!("v 0 0 0\nv 1 0 1.#Index of rows\n{base}")),
        ("j.obj", format!("v 0 0 0\nv 1 0 1.#INFO\n{base}")),
    ] {
        let loaded = load(&temp_file(name, text.as_bytes())).expect(name);
        assert!(
            loaded.mesh.positions().iter().all(|p| p.is_finite()),
            "{name}"
        );
    }
    let mut stl = vec![b' '; 80];
    stl.extend_from_slice(&1u32.to_le_bytes());
    stl.extend(std::iter::repeat_n(0u8, 12));
    stl.extend_from_slice(&f32::NAN.to_le_bytes());
    stl.extend(std::iter::repeat_n(0u8, 34));
    assert_eq!(
        err("n.stl", &stl),
        "byte 84: triangle has a coordinate that is not a finite number"
    );
    // Among many facets (decoded in parallel), the first bad one is named: facets 5000 and
    // 9000 have an infinite coordinate.
    let n = 10_000u32;
    let mut stl = vec![b' '; 80];
    stl.extend_from_slice(&n.to_le_bytes());
    for f in 0..n {
        stl.extend(std::iter::repeat_n(0u8, 12));
        for (k, c) in [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
            .iter()
            .enumerate()
        {
            for (i, &x) in c.iter().enumerate() {
                let bad = (f == 5000 || f == 9000) && k == 2 && i == 1;
                let x: f32 = if bad { f32::INFINITY } else { x + f as f32 };
                stl.extend_from_slice(&x.to_le_bytes());
            }
        }
        stl.extend_from_slice(&[0, 0]);
    }
    assert_eq!(
        err("n2.stl", &stl),
        format!(
            "byte {}: triangle has a coordinate that is not a finite number",
            84 + 50 * 5000
        )
    );
}

#[test]
fn point_clouds() {
    let ply = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n\
        property float z\nend_header\n0 0 0\n1 0 0\n";
    assert_eq!(
        err("p.ply", ply.as_bytes()),
        "no faces: this looks like a point cloud (2 vertices)"
    );
    let off = "OFF\n2 0 0\n0 0 0\n1 0 0\n";
    assert_eq!(
        err("p.off", off.as_bytes()),
        "line 4: no faces: this looks like a point cloud (2 vertices)"
    );
    assert_eq!(
        err("p.obj", b"v 0 0 0\nv 1 0 0\n"),
        "no faces: this looks like a point cloud (2 vertices)"
    );
    // A file of polylines alone is named so (it looked like a point cloud).
    assert_eq!(
        err("l.obj", b"v 0 0 0\nv 1 0 0\nv 1 1 0\n\nl 1 2 3\nl 3 1\n"),
        "line 5: no faces, only lines ('l', polylines): 3 vertices"
    );
    // A comment alone has no vertices either.
    assert_eq!(err("c.obj", b"# only this\n"), "the mesh has no faces");
}

/// A file whose lines end in a carriage return alone (classic Mac OS) fails where the same
/// file with LF lines fails, at the same line: it used to be read as one line.
#[test]
fn lines_ended_by_cr_alone() {
    for (name, text, message) in [
        (
            "mac.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n",
            "line 4: vertex index 7 is out of range: the file has 3 vertices",
        ),
        (
            "mac.off",
            "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 x\n3 0 1 2\n",
            "line 5: expected a vertex coordinate, found 'x'",
        ),
        (
            "mac.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n0\n1\n",
            "line 3: the vertex element lacks y and z",
        ),
        (
            "mac.stl",
            "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n",
            "line 4: the file ends early: expected 'endloop'",
        ),
    ] {
        assert_eq!(err(name, text.as_bytes()), message, "{name}");
        assert_eq!(
            err(name, text.replace('\n', "\r").as_bytes()),
            message,
            "{name}"
        );
    }
    // A binary STL's header may hold a CR: its errors are its own.
    let mut stl = b"\rexported".to_vec();
    stl.resize(84, 0);
    assert_eq!(
        err("cr-header.stl", &stl),
        "no faces: the binary STL declares 0 triangles"
    );
    // Lines ended `\r\r\n` (a file converted twice) end in LF: an error keeps its own line,
    // among CR lines too (the CRs of the run were read as two line ends).
    let twice = "v 0 0 0\r\r\nv 1 0 0\r\r\nf 1 2 7\r\r\n";
    assert!(err("twice.obj", twice.as_bytes()).starts_with("line 3: "));
    let among = "v 0 0 0\rv 1 0 0\r\r\nv 0 1 0\rf 1 2 9\r";
    assert!(err("among.obj", among.as_bytes()).starts_with("line 4: "));
    // A file of LF lines with a stray CR in its first fails as it is: read again as CR lines,
    // it was told of the word after the CR.
    let stray = "# Exported by Foo\rBar 1.0\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n";
    assert_eq!(
        err("stray.obj", stray.as_bytes()),
        "line 5: vertex index 4 is out of range: the file has 3 vertices"
    );
    let stray = "solid t\rmore\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n\
        vertex 0 1 x\nendloop\nendfacet\nendsolid t\n";
    assert!(err("stray.stl", stray.as_bytes()).starts_with("line 6: "));
    // A CR file whose last line ends in LF (a newline added by a tool) is a CR file still.
    let last_lf = "v 0 0 0\rv 1 0 0\rv 0 1 0\rf 1 2 9\n";
    assert_eq!(
        err("last-lf.obj", last_lf.as_bytes()),
        "line 4: vertex index 9 is out of range: the file has 3 vertices"
    );
}

/// An ASCII PLY whose vertex count is one off, each record on a line of its own, is named as
/// that: the records were read out of place and the error named a face of shifted values,
/// hinting that dropping such faces would do, which loaded a vertex made of a face's values.
#[test]
fn a_vertex_count_off_from_the_lines_is_named() {
    let header = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
        property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n";
    let body = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
    let said = |n: usize, then: &str| {
        format!(
            "line 14: the header counts {n} vertices, but the body has 4 vertex lines before \
             this one, the first face's, so the records are read out of place; {then}"
        )
    };
    let five = header.replace("vertex 4", "vertex 5") + body;
    let path = temp_file("five.ply", five.as_bytes());
    let e = load(&path).expect_err("miscounted");
    assert!(!e.collapsed_facet, "{e}");
    let then = "the file then fails at line 14: face has fewer than 3 distinct vertices";
    assert_eq!(
        e.to_string(),
        format!("{}: {}", path.display(), said(5, then))
    );
    let options = LoadOptions {
        drop_collapsed: true,
        ..LoadOptions::default()
    };
    let dropped = load_bytes_with(five.as_bytes(), Format::Ply, "five.ply".as_ref(), options);
    // Read so, with the collapsed faces left out, the records run past the body's last line.
    let then = "the file then fails at line 17: found '3' after the last records the header \
        counts (face, 4 records): a count in the header may be short";
    assert_eq!(
        dropped.expect_err("miscounted").to_string(),
        format!("five.ply: {}", said(5, then))
    );
    let three = header.replace("vertex 4", "vertex 3") + body;
    let then = "the file then fails at line 13: face has fewer than 3 distinct vertices";
    assert_eq!(err("three.ply", three.as_bytes()), said(3, then));
    // Values that read in step as a stream are the file's way of writing: a vertex on the
    // first face's line, and a face of the file's own that collapses.
    let stream = header
        .replace("vertex 4", "vertex 5")
        .replace("face 4", "face 2")
        + "0 0 0\n1 0 0\n0 1 0\n0 0 1\n6 0 0 3 0 1 2\n3 0 0 1\n";
    assert_eq!(
        err("stream.ply", stream.as_bytes()),
        "line 15: face has fewer than 3 distinct vertices"
    );
    let loaded = load_bytes_with(
        stream.as_bytes(),
        Format::Ply,
        "stream.ply".as_ref(),
        options,
    );
    assert_eq!(loaded.expect("in step").mesh.face_count(), 1);
    // One of each is counted so.
    let one = header.replace("vertex 4", "vertex 1") + body;
    assert!(err("one.ply", one.as_bytes()).starts_with("line 14: the header counts 1 vertex, but"));
    // As counted, it loads.
    let four = header.to_string() + body;
    assert_eq!(
        load(&temp_file("four.ply", four.as_bytes()))
            .expect("loads")
            .mesh
            .face_count(),
        4
    );
}

/// So is an OFF's, comments and faces' colours and all (the message named a face of shifted
/// values, hinting at dropping such faces, or said the file ends early).
#[test]
fn an_off_vertex_count_off_from_the_lines_is_named() {
    let body = "# a cube\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1 # top\n\
        4 0 3 2 1\n4 4 5 6 7 255 0 0\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n";
    let said = |n: usize, then: &str| {
        format!(
            "line 12: the header counts {n} vertices, but the body has 8 vertex lines before \
             this one, the first face's, so the records are read out of place; the file then \
             fails at line {then}"
        )
    };
    let seven = format!("OFF\n7 6 0\n{body}");
    let e = load_bytes(seven.as_bytes(), Format::Off, "seven.off".as_ref()).expect_err("7");
    assert!(!e.collapsed_facet, "{e}");
    assert_eq!(
        e.to_string(),
        format!(
            "seven.off: {}",
            said(7, "11: face has fewer than 3 distinct vertices")
        )
    );
    let nine = format!("OFF\n9 6 0\n{body}");
    assert_eq!(
        err("nine.off", nine.as_bytes()),
        said(9, "17: the file ends early: expected 6 faces, found 5")
    );
    // A face of two corners after the vertices could be a vertex too: not counted as one.
    let two = format!(
        "OFF\n8 6 0\n{}",
        body.replace("4 0 3 2 1\n", "2 0 1\n4 0 3 2 1\n")
    );
    assert_eq!(
        err("two.off", two.as_bytes()),
        "line 12: face has fewer than 3 distinct vertices"
    );
    let eight = format!("OFF\n8 6 0\n{body}");
    let loaded = load_bytes(eight.as_bytes(), Format::Off, "eight.off".as_ref()).expect("8");
    assert_eq!(loaded.mesh.face_count(), 6);
}

/// Values after the records an OFF or ASCII PLY header counts mean the counts and the body
/// disagree: a face count one short dropped the last face without a word. Blank lines,
/// comments, NUL padding and anything after DOS's end-of-file mark are fine.
#[test]
fn values_after_the_counted_records_are_named() {
    let vertices = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n";
    let faces = "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n";
    let off = |counts: &str, vertices: &str| format!("OFF\n{counts}\n{vertices}{faces}");
    assert_eq!(
        err("five.off", off("8 5 0", vertices).as_bytes()),
        "line 16: found '4' after the 5 faces the header counts: a count in the header may be \
         short"
    );
    // The same over free-format records (a face over two lines).
    let wrapped = off("8 5 0", vertices).replacen("4 0 3 2 1\n", "4 0 3\n2 1\n", 1);
    assert_eq!(
        err("wrapped.off", wrapped.as_bytes()),
        "line 17: found '4' after the 5 faces the header counts: a count in the header may be \
         short"
    );
    // Blank lines, comments, NUL padding and anything after DOS's end-of-file mark may follow,
    // on either reader.
    let trailing = off("8 6 0", vertices) + "\n  \n# end\n\0\0\x0b\n\x1a junk\n";
    let wrapped = trailing.replacen("4 0 3 2 1\n", "4 0 3\n2 1\n", 1);
    for (name, text) in [("t.off", &trailing), ("wrapped.off", &wrapped)] {
        let loaded = load_bytes(text.as_bytes(), Format::Off, name.as_ref()).expect(name);
        assert_eq!(loaded.mesh.face_count(), 6, "{name}");
    }
    // DOS's mark right after the last value, on the value-by-value reader too.
    let plain = off("8 6 0", vertices);
    for text in [
        plain.clone(),
        plain.replacen("4 0 3 2 1\n", "4 0 3\n2 1\n", 1),
    ] {
        for after in ["", "\0\0\n"] {
            let glued = format!("{}\x1a{after}", text.trim_end());
            let loaded = load_bytes(glued.as_bytes(), Format::Off, "glued.off".as_ref());
            assert_eq!(loaded.expect("glued").mesh.face_count(), 6, "{after:?}");
        }
    }
    // A first face over two lines, with a colour after it or not, is no miscount, though its
    // first line looks like a vertex's.
    let coloured = "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2\n1 255 0 0\n3 0 1 3 0 255 0\n\
        3 0 3 2 0 255 0\n3 1 2 3 0 255 0\n";
    let hexagon = "OFF\n7 7 0\n1 0 0\n0.5 0.9 0\n-0.5 0.9 0\n-1 0 0\n-0.5 -0.9 0\n0.5 -0.9 0\n\
        0 0 1\n6 5 4\n3 2 1 0\n3 0 1 6\n3 1 2 6\n3 2 3 6\n3 3 4 6\n3 4 5 6\n3 5 0 6\n";
    for (name, text, faces) in [("coloured.off", coloured, 4), ("hexagon.off", hexagon, 7)] {
        let loaded = load_bytes(text.as_bytes(), Format::Off, name.as_ref()).expect(name);
        assert_eq!(loaded.mesh.face_count(), faces, "{name}");
    }

    let ply = |nv: usize, nf: usize, vertices: &str| {
        format!(
            "ply\nformat ascii 1.0\nelement vertex {nv}\nproperty float x\nproperty float y\n\
             property float z\nelement face {nf}\nproperty list uchar int vertex_indices\n\
             end_header\n{vertices}{faces}"
        )
    };
    assert_eq!(
        err("five.ply", ply(8, 5, vertices).as_bytes()),
        "line 23: found '4' after the last records the header counts (face, 5 records): a count \
         in the header may be short"
    );
    let extra = format!("{vertices}3 0 1\n");
    assert!(
        err("vertex-short.ply", ply(8, 6, &extra).as_bytes()).starts_with(
            "line 19: the header counts 8 vertices, but the body has 9 vertex lines before this \
             one"
        )
    );
    let trailing = ply(8, 6, vertices) + "\n \n\0\n\x1a\x1a";
    let wrapped = trailing.replacen("4 0 3 2 1\n", "4 0 3\n2 1\n", 1);
    let glued = format!(
        "{}\x1a",
        wrapped.trim_end_matches(['\n', ' ', '\0', '\x1a'])
    );
    for (name, text) in [
        ("t.ply", &trailing),
        ("wrapped.ply", &wrapped),
        ("glued.ply", &glued),
    ] {
        let loaded = load_bytes(text.as_bytes(), Format::Ply, name.as_ref()).expect(name);
        assert_eq!(loaded.mesh.face_count(), 6, "{name}");
    }
}

/// A binary PLY's bytes after its last face are left (a line end, padding), unless they are
/// whole faces more: a face count short, which dropped them without a word. On the parallel
/// reader of faces of one size and on the value-by-value one.
#[test]
fn whole_faces_after_a_binary_plys_count_are_named() {
    let cube: Vec<[f32; 3]> = (0..8)
        .map(|i| [(i & 1) as f32, (i >> 1 & 1) as f32, (i >> 2) as f32])
        .collect();
    let quads: Vec<Vec<i32>> = common::CUBE_QUADS
        .iter()
        .map(|q| q.iter().map(|&v| v as i32).collect())
        .collect();
    let triangles: Vec<Vec<i32>> = quads
        .iter()
        .flat_map(|q| [vec![q[0], q[1], q[2]], vec![q[0], q[2], q[3]]])
        .collect();
    let mut mixed = triangles[..2].to_vec();
    mixed.extend_from_slice(&quads[1..]);
    for big in [false, true] {
        for (faces, short) in [(&triangles, 2), (&mixed, 1)] {
            let (bytes, body) = common::binary_ply(&cube, faces, big);
            let n = faces.len();
            let count = format!("element face {n}\n");
            let fewer = format!("element face {}\n", n - short);
            let text = String::from_utf8_lossy(&bytes[..body]).replace(&count, &fewer);
            // An empty element after the faces, and padding after the whole faces, are named
            // so too.
            let with_empty = text.replace(
                "end_header\n",
                "element edge 0\nproperty int v1\nend_header\n",
            );
            for (header, tail) in [(&text, &b""[..]), (&with_empty, b"\n\0")] {
                let shift = body as isize - header.len() as isize;
                let mut file = header.clone().into_bytes();
                file.extend_from_slice(&bytes[body..]);
                file.extend_from_slice(tail);
                // Vertex records of 17 bytes; faces of 6 bytes around their indices.
                let offset = (body as isize - shift) as usize
                    + 17 * 8
                    + faces[..n - short]
                        .iter()
                        .map(|f| 6 + 4 * f.len())
                        .sum::<usize>();
                let follow = match short {
                    1 => "1 whole face follows".to_string(),
                    k => format!("{k} whole faces follow"),
                };
                assert_eq!(
                    err("short.ply", &file),
                    format!(
                        "byte {offset}: {follow} the {} faces the header counts: a count in \
                         the header may be short",
                        n - short
                    ),
                    "big endian {big}, tail {tail:?}"
                );
            }
            for tail in [&b"\n"[..], b"\0\0\0\0\0\0\0"] {
                let padded = [&bytes[..], tail].concat();
                let loaded = load_bytes(&padded, Format::Ply, "padded.ply".as_ref());
                assert_eq!(loaded.expect("padded").mesh.face_count(), n);
            }
        }
    }
    // Faces of two elements are counted together.
    let header = "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n\
        property float y\nproperty float z\nelement face 1\nproperty list uchar int \
        vertex_indices\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    let mut two = header.as_bytes().to_vec();
    for p in &cube[..4] {
        p.iter()
            .for_each(|x| two.extend_from_slice(&x.to_le_bytes()));
    }
    for face in [[0i32, 1, 3], [0, 3, 2], [1, 3, 2]] {
        two.push(3);
        face.iter()
            .for_each(|i| two.extend_from_slice(&i.to_le_bytes()));
    }
    let offset = header.len() + 48 + 2 * 13;
    assert_eq!(
        err("two.ply", &two),
        format!(
            "byte {offset}: 1 whole face follows the 2 faces the header counts: a count in the \
             header may be short"
        )
    );
    // Indices of one byte are any text's bytes too: text after such faces is left.
    let header = "ply\nformat binary_little_endian 1.0\nelement vertex 64\nproperty uchar x\n\
        property uchar y\nproperty uchar z\nelement face 1\nproperty list uchar uchar \
        vertex_indices\nend_header\n";
    let mut bytes = header.as_bytes().to_vec();
    (0..64u8).for_each(|i| bytes.extend_from_slice(&[i % 4, i / 4 % 4, i / 16]));
    bytes.extend_from_slice(&[3, 0, 1, 4]);
    bytes.extend_from_slice(b"\n0123456789");
    let loaded = load_bytes(&bytes, Format::Ply, "text-after.ply".as_ref()).expect("loads");
    assert_eq!(loaded.mesh.face_count(), 1);
}

/// OFF and ASCII PLY read their records value by value, so a line with a value too few (or,
/// in PLY, too many) puts every record after it out of place, and the error used to be named
/// where that ran out: the end of the file, or a face of shifted values, for which dropping
/// faces was hinted (and loaded a wrong mesh). It is named at the line out of step.
#[test]
fn a_record_line_out_of_step_is_named() {
    let vertex_short = "OFF\n4 2 0\n0 0 0\n1 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n";
    assert_eq!(
        err("short.off", vertex_short.as_bytes()),
        "line 4: a vertex on this line takes 3 values, but the line holds 2, so the values after \
         it are read out of place; the file then fails at line 8: the file ends early: expected \
         2 faces, found 1"
    );
    let face_short = "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1\n3 0 2 3\n";
    assert_eq!(
        err("short-face.off", face_short.as_bytes()),
        "line 7: a face on this line takes 4 values, but the line holds 3, so the values after \
         it are read out of place; the file then fails at line 8: the file ends early: expected \
         2 faces, found 1"
    );
    let header = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
        property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n";
    let extra = format!("{header}0 0 0\n1 0 0 5\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n");
    let path = temp_file("extra.ply", extra.as_bytes());
    let e = load(&path).expect_err("out of step");
    assert_eq!(
        e.to_string(),
        format!(
            "{}: line 11: a vertex on this line takes 3 values, but the line holds 4, so the \
             values after it are read out of place; the file then fails at line 13: face has \
             fewer than 3 distinct vertices",
            path.display()
        )
    );
    // Leaving such faces out would not mend the file.
    assert!(!e.collapsed_facet);
    // One value is one (it was "takes 1 values").
    let empty_face = header.replace("vertex 4", "vertex 3") + "0 0 0\n1 0 0\n0 1 0\n0 7\n3 0 1 2\n";
    assert_eq!(
        err("empty-face.ply", empty_face.as_bytes()),
        "line 13: a face on this line takes 1 value, but the line holds 2, so the values after \
         it are read out of place; the file then fails at line 14: the file ends early: \
         expected 2 faces, found 1 (face 1 lists 7 vertices, 4 there)"
    );
    // The record that fails may start on the long line itself (the face after the last vertex,
    // from its extra value): that line is named too, and dropping faces does not load it.
    let last_long = format!("{header}0 0 0\n1 0 0\n1 1 0\n0 1 0 2\n3 0 1 2\n3 0 2 3\n");
    assert_eq!(
        err("last-long.ply", last_long.as_bytes()),
        "line 13: a vertex on this line takes 3 values, but the line holds 4, so the values after \
         it are read out of place; the file then fails at line 13: face has fewer than 3 \
         distinct vertices"
    );
    // A line each, but a value short: the records read as one stream of values happened to
    // fill the counts (a face `4 6 7 3` of the next line's values), and were taken as the
    // file's free-form layout: the error named a later, whole face, and with dropping the
    // cube's 12 triangles loaded as 11 faces of misplaced values.
    let vertices = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n";
    let faces = "3 0 3 2\n3 0 2 1\n3 4 5\n3 4 6 7\n3 0 1 5\n3 0 5 4\n3 1 2 6\n3 1 6 5\n\
        3 2 3 7\n3 2 7 6\n3 3 0 4\n3 3 4 7\n";
    let cube = format!("OFF\n8 12 0\n{vertices}{faces}");
    let drop_off = |text: &str| {
        let options = LoadOptions {
            drop_collapsed: true,
            ..LoadOptions::default()
        };
        load_bytes_with(text.as_bytes(), Format::Off, "cube.off".as_ref(), options)
            .map(|l| l.mesh.face_count())
            .map_err(|e| e.to_string())
    };
    for (text, line) in [(cube.clone(), 13), (cube.replace("1 0 1\n", "1 0\n"), 8)] {
        let expected = format!("line {line}: a ");
        let e = err("cube.off", text.as_bytes());
        assert!(e.starts_with(&expected), "{e}");
        let dropped = drop_off(&text).expect_err("out of step");
        assert!(dropped.contains(&expected), "{dropped}");
    }
    assert_eq!(drop_off(&cube.replace("3 4 5\n", "3 4 5 6\n")), Ok(12));
    // Free-format records, two vertices on a line and a face over two, in as many lines as
    // records: read as a stream still, since a line holds more than a record, with the file's
    // own collapsed face named at its line, or left out on request.
    let free = "OFF\n8 7 12\n0 0 0 1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n4 0 3\n2 1\n\
        4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n3 0 0 1\n";
    assert_eq!(
        err("free.off", free.as_bytes()),
        "line 17: face has fewer than 3 distinct vertices"
    );
    assert_eq!(drop_off(free), Ok(6));
    // And a face wrapped so that the next line starts with its last index, which a record a
    // line reads as a count of 7 on a line of 6 values: no line holds more, but every face
    // the stream reads has 3 corners or more.
    let quads = "4 0 3 2 1\n4 4 5 6\n7 4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n";
    assert_eq!(drop_off(&format!("OFF\n8 6 12\n{vertices}{quads}")), Ok(6));
    let dropping = |name: &str, text: &str| {
        let options = LoadOptions {
            drop_collapsed: true,
            ..LoadOptions::default()
        };
        load_bytes_with(text.as_bytes(), Format::Ply, name.as_ref(), options)
            .expect_err("out of step")
            .to_string()
    };
    assert!(dropping("last-long.ply", &last_long).contains("line 13: a vertex on this line"));
    // Read so, the records run past the body's last line.
    assert!(dropping("extra.ply", &extra).ends_with(
        "the file then fails at line 15: found '3' after the last records the header counts \
         (face, 2 records): a count in the header may be short"
    ));
    // A face the file itself has collapsed, before the line out of step, is left out; the
    // faces after that line still name it (the file used to load with the shifted face left
    // out too, reading `3 0 1` and `2 1 1` as the faces 0 1 2 and 1 1).
    let own_collapsed = header.replace("face 2", "face 4")
        + "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 0 1\n3 0 1\n2 1 1\n3 0 2 3\n";
    assert_eq!(
        dropping("own-collapsed.ply", &own_collapsed),
        "own-collapsed.ply: line 15: a face on this line takes 4 values, but the line holds 3, \
         so the values after it are read out of place; a face read so has fewer than 3 \
         distinct vertices, at line 16"
    );
    // A face line that holds only its flags would be told to take as many values as the next
    // line's flags make a count of (9 here).
    let flags = header
        .replace("face 2", "face 3")
        .replace("property list", "property uchar flags\nproperty list")
        .replace(
            "end_header",
            "end_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n7 3 0 1 2\n7\n7 3 0 2 3",
        );
    assert!(
        err("flags.ply", flags.as_bytes()).starts_with(
            "line 16: a face on this line takes at least 2 values, but the line holds 1"
        )
    );
    // Only the faces read out of place are counted.
    let twice = own_collapsed.replace("face 4", "face 6") + "3 0 1\n2 1 1\n";
    assert!(dropping("twice.ply", &twice).ends_with(
        "line 15: a face on this line takes 4 values, but the line holds 3, so the values after \
         it are read out of place; 2 faces read so have fewer than 3 distinct vertices, the \
         first at line 16"
    ));
    let short = format!("{header}0 0 0\n1 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n");
    assert_eq!(
        dropping("short.ply", &short),
        "short.ply: line 11: a vertex on this line takes 3 values, but the line holds 2, so the \
         values after it are read out of place; the file then fails: the mesh has no faces \
         left: each of its 2 faces has fewer than 3 distinct vertices, and was left out"
    );
    // Records that come back into step are read as they are: a face written over two lines,
    // two vertices on one, or a short line and then a long one (a line for each record, but
    // the values in step again after them), beside a face that lists a vertex twice, fail at
    // that face (hinting at dropping it), and load without it when asked.
    let collapsed = "3 0 0 1\n";
    for (name, body, line) in [
        (
            "wrapped.ply",
            format!("0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0\n1 2\n{collapsed}"),
            16,
        ),
        (
            "two-on-a-line.ply",
            format!("0 0 0 1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n{collapsed}"),
            14,
        ),
        (
            "short-long.ply",
            format!("0 0\n0 1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n{collapsed}"),
            15,
        ),
        (
            "face-into-the-next.ply",
            format!("0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1\n2 3 0 2 3\n{collapsed}"),
            16,
        ),
    ] {
        let faces = if name.starts_with("face-into") { 3 } else { 2 };
        let text = format!(
            "{}{body}",
            header.replace("face 2", &format!("face {faces}"))
        );
        let path = temp_file(name, text.as_bytes());
        let e = load(&path).expect_err("a collapsed face");
        assert_eq!(
            e.location,
            Some(meshseg::io::Location::Line(line)),
            "{name}: {e}"
        );
        assert!(
            e.reason.starts_with("face has fewer than 3 distinct"),
            "{name}: {e}"
        );
        let options = LoadOptions {
            drop_collapsed: true,
            ..LoadOptions::default()
        };
        let l = load_bytes_with(text.as_bytes(), Format::Ply, name.as_ref(), options)
            .unwrap_or_else(|e| panic!("{e}"));
        let kept = (l.mesh.face_count(), l.dropped_facets);
        assert_eq!(kept, (faces - 1, 1), "{name}");
    }
    // So are they where the lines still number one a record (two vertices on one line, the
    // last face over two), which the values' stream fills exactly: they used to be named out
    // of step at the long line, and the faces' own errors with them.
    let stream = |faces: &str| {
        format!(
            "{}0 0 0 1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n{faces}3 0 2\n3\n",
            header.replace("face 2", "face 3")
        )
    };
    let l = load_bytes_with(
        stream(collapsed).as_bytes(),
        Format::Ply,
        "stream.ply".as_ref(),
        LoadOptions {
            drop_collapsed: true,
            ..LoadOptions::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((l.mesh.face_count(), l.dropped_facets), (2, 1));
    assert_eq!(
        err("stream.ply", stream("3 0 1 7\n").as_bytes()),
        "line 14: face refers to vertex 7 (0-based), but there are only 4 vertices"
    );
    // Values that fill the records exactly only by count, one read where its kind is not (a z
    // read as a byte of colour), are still a misreading.
    let coloured = header.replace(
        "property float z\n",
        "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n",
    ) + "0 0 0 255 0 0 7\n1 0 0.5 0 255 0\n0 1 0 0 0 255\n0.5 0.5 1 255 255\n3 0 1 2\n3 0 2 3\n";
    assert_eq!(
        err("coloured.ply", coloured.as_bytes()),
        "line 13: a vertex on this line takes 6 values, but the line holds 7, so the values after \
         it are read out of place; the file then fails at line 14: expected an integer (the \
         property is uchar), found '0.5'"
    );
    let wrapped_vertex =
        format!("OFF\n4 2 0\n0 0\n0 9 9\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n{collapsed}");
    assert!(err("wrapped.off", wrapped_vertex.as_bytes()).starts_with("line 9: face has fewer"));
    // On a mesh of some size, whose shifted values make counts of its indices: a face line
    // an index short, a vertex line a value short or over, and an OFF count of 33 for 3.
    let (grid, grid_faces) = grid_triangles(12);
    let mut body = String::new();
    for p in &grid {
        body += &format!("{} {} {}\n", p[0], p[1], p[2]);
    }
    for f in &grid_faces {
        body += &format!("3 {} {} {}\n", f[0], f[1], f[2]);
    }
    let ply = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\nelement face {}\nproperty list uchar int vertex_indices\n\
         end_header\n{body}",
        grid.len(),
        grid_faces.len()
    );
    let off = format!("OFF\n{} {} 0\n{body}", grid.len(), grid_faces.len());
    // `text` with its line `line` edited.
    let edited = |text: &str, line: usize, edit: &dyn Fn(&str) -> String| {
        let lines: Vec<String> = text
            .lines()
            .enumerate()
            .map(|(k, l)| {
                if k + 1 == line {
                    edit(l)
                } else {
                    l.to_string()
                }
            })
            .collect();
        lines.join("\n") + "\n"
    };
    let (vertex_line, face_line) = (10 + 40, 10 + grid.len() + 100);
    let dropped = |l: &str| l.rsplit_once(' ').expect("values").0.to_string();
    for (line, edit, what) in [
        (
            face_line,
            &dropped as &dyn Fn(&str) -> String,
            "a face on this line takes 4 values, but the line holds 3",
        ),
        (
            vertex_line,
            &dropped,
            "a vertex on this line takes 3 values, but the line holds 2",
        ),
        (
            vertex_line,
            &|l: &str| format!("{l} 7"),
            "a vertex on this line takes 3 values, but the line holds 4",
        ),
    ] {
        let e = err("grid.ply", edited(&ply, line, edit).as_bytes());
        assert!(
            e.starts_with(&format!("line {line}: {what}, so the values")),
            "{e}"
        );
    }
    let typo = 2 + grid.len() + grid_faces.len() - 4;
    let off = edited(&off, typo, &|l: &str| format!("3{l}"));
    assert!(err("typo.off", off.as_bytes()).starts_with(&format!(
        "line {typo}: a face on this line takes 34 values, but the line holds 4"
    )),);
    // Records written over two lines each are read; an error among them is its own.
    let wrapped = "OFF\n4 2 0\n0 0\n0\n1 0\n0\n1 1\n0\n0 1\n0\n3 0 1 2\n3 0 2 3\n";
    assert_eq!(
        load_bytes(wrapped.as_bytes(), Format::Off, "w.off".as_ref())
            .expect("records over two lines")
            .mesh
            .face_count(),
        2
    );
    assert_eq!(
        err("w.off", wrapped.replace("3 0 2 3", "3 0 2 9").as_bytes()),
        "line 12: face refers to vertex 9 (0-based), but there are only 4 vertices"
    );
}

/// A header whose `end_header` ends the file, with no line end, is a header without a body,
/// not one without `end_header`, named at its last line (it was line 10 of the 9); with a line
/// end, at the empty line after it.
#[test]
fn a_ply_header_at_the_end_of_the_file() {
    let header = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n\
        property float y\nproperty float z\nelement face 2\n\
        property list uchar int vertex_indices\nend_header";
    assert_eq!(
        err("header-only.ply", header.as_bytes()),
        "line 9: the file ends early: expected 4 vertices, found 0"
    );
    assert_eq!(
        err("header-end.ply", format!("{header}\n").as_bytes()),
        "line 10: the file ends early: expected 4 vertices, found 0"
    );
    assert_eq!(
        err("cut-header.ply", &header.as_bytes()[..header.len() - 1]),
        "line 9: unexpected PLY header line 'end_heade'"
    );
    assert_eq!(
        err("no-end.ply", &header.as_bytes()[..header.len() - 10]),
        "line 8: the PLY header has no end_header line"
    );
}

/// A binary OFF's negative vertex or colour count in a face is named at its byte. It was read
/// as none, and every field after it out of step: a wrong mesh, loaded, with
/// `--drop-collapsed`.
#[test]
fn negative_counts_in_a_binary_off_face() {
    let off = |second_face: [i32; 5]| {
        let mut b = b"OFF BINARY\n".to_vec();
        b.extend([4i32, 3, 0].iter().flat_map(|x| x.to_be_bytes()));
        let corners = [
            [0.0f32, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        b.extend(corners.iter().flatten().flat_map(|x| x.to_be_bytes()));
        for face in [[3, 0, 1, 2, 0], second_face, [3, 1, 2, 3, 0]] {
            b.extend(face.iter().flat_map(|x| x.to_be_bytes()));
        }
        b
    };
    // 11 bytes of keyword, 12 of counts, 48 of vertices, 20 of the first face.
    assert_eq!(
        err("negative-corners.off", &off([-3, 0, 2, 3, 0])),
        "byte 91: negative face vertex count (-3)"
    );
    assert_eq!(
        err("negative-colours.off", &off([3, 0, 2, 3, -1])),
        "byte 107: negative face colour count (-1)"
    );
}

/// A PLY header without the vertices or the faces' index list is named at its line: the
/// messages named none.
#[test]
fn ply_header_faults_are_named_at_their_line() {
    let header = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
        property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
        0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    assert_eq!(
        err(
            "list.ply",
            header
                .replace("vertex_indices", "vertex_index_list")
                .as_bytes()
        ),
        "line 7: the face element has no vertex_indices list"
    );
    // Version 1 alone, as `1`, `1.0` or `1.1`, and one format line.
    for version in ["10.0", "1x", "1.", "2.0", "1.0.0"] {
        assert_eq!(
            err("v.ply", header.replace("1.0", version).as_bytes()),
            format!("line 2: PLY version {version} is not supported")
        );
    }
    for version in ["1", "1.1"] {
        load(&temp_file(
            "v.ply",
            header.replace("1.0", version).as_bytes(),
        ))
        .expect(version);
    }
    let twice = header.replace(
        "ascii 1.0\n",
        "ascii 1.0\nformat binary_little_endian 1.0\n",
    );
    assert_eq!(
        err("twice.ply", twice.as_bytes()),
        "line 3: a second format line"
    );
    let faces_only = "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int \
        vertex_indices\nend_header\n3 0 1 2\n";
    assert_eq!(
        err("faces.ply", faces_only.as_bytes()),
        "line 5: the PLY header declares no vertex element"
    );
    // Without vertices either, it is no point cloud.
    for (name, text) in [
        ("empty.off", "OFF\n0 0 0\n"),
        (
            "empty.ply",
            "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nelement face 0\nend_header\n",
        ),
    ] {
        assert!(
            err(name, text.as_bytes()).ends_with("no vertices and no faces: the mesh is empty"),
            "{name}"
        );
    }
    // An empty face element needs no list: the file is a point cloud.
    let cloud = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
        property float z\nelement face 0\nend_header\n0 0 0\n";
    assert_eq!(
        err("cloud.ply", cloud.as_bytes()),
        "no faces: this looks like a point cloud (1 vertex)"
    );
}

#[test]
fn unsupported_off_variants() {
    assert!(err("4.off", b"4OFF\n1 1 0\n0 0 0 0\n").starts_with("line 1: 4OFF"));
    // nOFF of a dimension other than 3, named at its dimension (nOFF of 3 is read).
    assert_eq!(
        err("n.off", b"nOFF\n4\n1 1 0\n0 0 0 0\n"),
        "line 2: nOFF of dimension '4': meshseg reads 3D meshes"
    );
    assert_eq!(
        err("n.off", b"nOFF BINARY\n\0\0\0\x02"),
        "byte 12: nOFF of dimension 2: meshseg reads 3D meshes"
    );
}

/// What a damaged file loads as is analysed like any other: the report, the JSON and the four
/// CSV tables come out with every number finite (undefined is `null` or empty). Returns
/// whether it loaded.
fn analyse_what_loads(loaded: Result<Loaded, LoadError>) -> bool {
    let Ok(loaded) = loaded else { return false };
    let doc = Document::from_loaded(Path::new("fuzz"), loaded, Default::default(), 0.0);
    outputs_are_finite(&doc);
    true
}

/// The check of every output finds what it looks for: a share written `NaN%` in the report,
/// a `null` deep in the JSON where a number belongs.
#[test]
fn the_finiteness_check_can_fail() {
    let catches = |f: &(dyn Fn() + std::panic::RefUnwindSafe)| std::panic::catch_unwind(f).is_err();
    assert!(catches(&|| report_is_finite(
        "  convex   3   NaN% of faces   12.0% of area"
    )));
    assert!(!catches(&|| report_is_finite(
        "  convex   3   25.0% of faces   12.0% of area"
    )));
    let good = serde_json::json!({
        "class_area_shares": {"convex": 0.5},
        "signed_volume": null,
        "edge_curvature": {"defined": 0, "undefined": 4, "min": null, "max": null, "mean": null},
    });
    assert!(!catches(&|| json_is_finite(&good)));
    for bad in [
        serde_json::json!({"class_area_shares": {"convex": null}}),
        serde_json::json!({"bounding_box": {"min": [0.0, null, 0.0]}}),
        serde_json::json!({"tau": null}),
        serde_json::json!({"edge_curvature": {"defined": 2, "min": null, "max": 1.0, "mean": 0.5}}),
    ] {
        assert!(catches(&|| json_is_finite(&bad)), "{bad}");
    }
}

/// Random bytes, random tokens, and valid files with random bytes overwritten: every load must
/// return, and what loads must analyse ([`analyse_what_loads`]); some damaged copies of each
/// valid file, and many of each kind of damage, must load, or the analysis half would check
/// nothing.
#[test]
fn fuzz_never_panics() {
    let (buffer, positions_len) = square_buffer();
    let square = glb(&square_json(None, buffer.len(), positions_len), &buffer);
    let (grid, grid_faces) = grid_triangles(2);
    let valid: [(Format, Vec<u8>); 9] = [
        (Format::Glb, square),
        (Format::Glb, sparse_glb(2)),
        (
            Format::Obj,
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2//2 -1\n".to_vec(),
        ),
        (
            Format::Off,
            b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n".to_vec(),
        ),
        (
            Format::Ply,
            b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n\
              property float y\nproperty float z\nelement face 1\n\
              property list uchar int vertex_indices\nend_header\n"
                .iter()
                .copied()
                .chain([0u8; 36])
                .chain([3, 0, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0])
                .collect(),
        ),
        (Format::Stl, {
            let mut b = vec![0u8; 80];
            b.extend_from_slice(&1u32.to_le_bytes());
            b.extend((0..50u8).map(|i| i % 4 * 16));
            b
        }),
        (
            Format::Glb,
            b"glTF\x02\0\0\0\x40\0\0\0\x20\0\0\0JSON{\"asset\":{\"version\":\"2.0\"}}  ".to_vec(),
        ),
        // Records of one size around the read properties: the parallel binary reader.
        (Format::Ply, binary_ply(&grid, &grid_faces, true).0),
        // A record per line with properties around the read ones: the parallel text reader.
        (
            Format::Ply,
            b"ply\nformat ascii 1.0\nelement vertex 3\nproperty uchar a\nproperty float x\n\
              property float y\nproperty float z\nelement face 1\nproperty char b\n\
              property list uchar int vertex_indices\nproperty float c\nend_header\n\
              1 0 0 0\n2 1 0 0\n3 0 1 0\n-1 3 0 1 2 0.5\n"
                .to_vec(),
        ),
    ];
    let words: &[&[u8]] = &[
        b"v",
        b"f",
        b"OFF",
        b"-1",
        b"0",
        b"3",
        b"1e999",
        b"1e308",
        b"-1e308",
        b"nan",
        b"/",
        b"\\\n",
        b"\n",
        b" ",
        b"#",
        b"solid",
        b"facet",
        b"vertex",
        b"ply",
        b"end_header",
        b"4294967296",
        b"-",
    ];
    let mut rng = XorShift(0x9e37_79b9_7f4a_7c15);
    let path = Path::new("fuzz");
    for (format, good) in &valid[7..] {
        if let Err(e) = load_bytes(good, *format, path) {
            panic!("the seed for the parallel readers does not load: {e}");
        }
    }
    // Of the mutated and the swapped files, how many loaded (a cut one hardly ever does: the
    // seeds are of a face or a few, and lose them).
    let mut loaded = [[0usize; 2]; 9];
    for ((format, good), loaded) in valid.iter().zip(&mut loaded) {
        for _ in 0..300 {
            let len = (rng.next() % 200) as usize;
            let random: Vec<u8> = (0..len).map(|_| rng.next() as u8).collect();
            analyse_what_loads(load_bytes(&random, *format, path));
            let tokens: Vec<u8> = (0..len / 4)
                .flat_map(|_| {
                    words[rng.next() as usize % words.len()]
                        .iter()
                        .copied()
                        .chain([b' '])
                })
                .collect();
            analyse_what_loads(load_bytes(&tokens, *format, path));
            let mut mutated = good.clone();
            for _ in 0..1 + rng.next() % 4 {
                let i = rng.next() as usize % mutated.len();
                mutated[i] = rng.next() as u8;
            }
            let cut = rng.next() as usize % (mutated.len() + 1);
            loaded[0] += analyse_what_loads(load_bytes(&mutated, *format, path)) as usize;
            analyse_what_loads(load_bytes(&mutated[..cut], *format, path));
            // A token of a valid file replaced by a word: files that still parse, with numbers
            // at f64's ends among them.
            let mut swapped = good.clone();
            for _ in 0..1 + rng.next() % 3 {
                let i = rng.next() as usize % swapped.len();
                swap_token(&mut swapped, i, words[rng.next() as usize % words.len()]);
            }
            loaded[1] += analyse_what_loads(load_bytes(&swapped, *format, path)) as usize;
        }
    }
    // Each seed but the GLB without meshes (index 6, for the JSON reader) has damaged copies
    // that load at times, and of all of them, many do.
    for (i, n) in loaded.iter().enumerate() {
        assert_eq!(n[0] + n[1] > 0, i != 6, "{loaded:?} of 300 each");
    }
    let total = |k: usize| loaded.iter().map(|n| n[k]).sum::<usize>();
    assert!(total(0) >= 20 && total(1) >= 20, "{loaded:?} of 300 each");
}

// Binary PLY records decoded in parallel name the same place as the value-by-value reader:
// the first bad value's byte, or the end.
#[test]
fn binary_ply_errors_at_scale() {
    let (mut p, mut f) = grid_triangles(80);
    let vertex = 4 * 3 + 1 + 4;
    let face = 1 + 1 + 3 * 4 + 4;
    f[7000][1] = -1;
    f[9000][2] = -5;
    let (bytes, body) = binary_ply(&p, &f, false);
    let at = body + p.len() * vertex + 7000 * face + 2 + 4;
    assert_eq!(
        err("badindex.ply", &bytes),
        format!("byte {at}: vertex index -1 is out of range")
    );
    // After a byte order mark before the header, the byte is still the file's.
    let marked = [&b"\xef\xbb\xbf"[..], &bytes].concat();
    assert_eq!(
        err("marked.ply", &marked),
        format!("byte {}: vertex index -1 is out of range", at + 3)
    );
    f[7000][1] = 0;
    f[9000][2] = 0;
    p[3000][2] = f32::NAN;
    p[4000][0] = f32::INFINITY;
    let (bytes, body) = binary_ply(&p, &f, true);
    assert_eq!(
        err("nan.ply", &bytes),
        format!(
            "byte {}: vertex has a coordinate that is not a finite number",
            body + 3000 * vertex
        )
    );
    p[3000][2] = 0.0;
    p[4000][0] = 0.0;
    let (bytes, _) = binary_ply(&p, &f, false);
    let msg = err("short.ply", &bytes[..bytes.len() - 5]);
    assert!(
        msg.contains(
            "the file ends early: expected 12800 faces, found 12799 (face 12799 lists 3 \
             vertices, 2 there)"
        ),
        "{msg}"
    );
}

/// A GLB of `vertices` positions (view 0, 16 bytes each: a stride of 16; a triangle, then zeros)
/// and the sparse indices 0, 1, 2 (view 1) under `accessors`, the first the POSITION of a mesh
/// the scene's `nodes` nodes place, each with `node`'s fields.
fn placed_glb(
    vertices: usize,
    accessors: serde_json::Value,
    node: serde_json::Value,
    nodes: usize,
) -> Vec<u8> {
    let mut b: Vec<u8> = [0f32, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    b.resize(16 * vertices, 0);
    b.extend([0u16, 1, 2, 0].iter().flat_map(|i| i.to_le_bytes()));
    let mut node = node;
    node["mesh"] = serde_json::json!(0);
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["EXT_mesh_gpu_instancing"],
        "scenes": [{"nodes": (0..nodes).collect::<Vec<_>>()}],
        "nodes": vec![node; nodes],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "buffers": [{"byteLength": b.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 16 * vertices, "byteStride": 16},
            {"buffer": 0, "byteOffset": 16 * vertices, "byteLength": 8}
        ],
        "accessors": accessors,
    });
    glb(&json.to_string(), &b)
}

/// The asset's version is checked as the spec has a reader do, by `minVersion` where there
/// is one, else by the major `version` (a glTF 3.0, or one that needs 2.1, was read as 2.0). A
/// scene whose nodes all scale their triangles to a point, or place them by no instances, says
/// so (it said it had no triangle primitives). A long URI that is neither data nor relative is
/// shown by its start: a data URI of megabytes in capitals was shown whole.
#[test]
fn gltf_versions_and_scenes_that_place_nothing_are_named() {
    let (buffer, positions_len) = square_buffer();
    let square = |edit: &dyn Fn(&mut serde_json::Value)| {
        let text = square_json(None, buffer.len(), positions_len);
        let mut doc: serde_json::Value = serde_json::from_str(&text).expect("JSON");
        edit(&mut doc);
        glb(&doc.to_string(), &buffer)
    };
    assert_eq!(
        err("v3.glb", &square(&|d| d["asset"]["version"] = "3.0".into())),
        "the glTF asset is of version 3.0, and meshseg reads 2.0"
    );
    assert_eq!(
        err(
            "v21.glb",
            &square(&|d| d["asset"]["minVersion"] = "2.1".into())
        ),
        "the glTF asset needs glTF 2.1 (its minVersion), and meshseg reads 2.0"
    );
    // A later minor version, and 2.0 as other writers spell it.
    for version in ["2.1", "2", "2.0.0"] {
        let file = square(&|d| d["asset"]["version"] = version.into());
        let loaded = load(&temp_file("v2-1.glb", &file)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(loaded.mesh.face_count(), 3);
    }
    assert_eq!(
        err(
            "hidden.glb",
            &square(&|d| d["nodes"][1]["scale"] = serde_json::json!([0, 0, 0]))
        ),
        "no faces: the glTF scene's nodes scale their triangles to a point (1 placement hidden \
         so)"
    );
    // Hidden too, it is the instances that are missing.
    for scale in [[2, 3, 4], [0, 0, 0]] {
        let uninstanced = square(&|d| {
            d["extensionsUsed"] = serde_json::json!(["EXT_mesh_gpu_instancing"]);
            d["nodes"][1]["scale"] = serde_json::json!(scale);
            d["nodes"][1]["extensions"] = serde_json::json!(
                {"EXT_mesh_gpu_instancing": {"attributes": {"TRANSLATION": 3}}}
            );
            d["accessors"]
                .as_array_mut()
                .expect("accessors")
                .push(serde_json::json!(
                    {"bufferView": 0, "componentType": 5126, "count": 0, "type": "VEC3"}
                ));
        });
        assert_eq!(
            err("uninstanced.glb", &uninstanced),
            "no faces: node 1 places its mesh by EXT_mesh_gpu_instancing with no instances"
        );
    }
    let far = format!("FTP://{}", "a".repeat(100_000));
    let message = err(
        "far.glb",
        &square(&|d| d["buffers"][0]["uri"] = far.clone().into()),
    );
    assert_eq!(
        message,
        format!(
            "buffer 0: FTP://{}… (100006 bytes) is neither a data: URI nor a path relative to \
             the file",
            "a".repeat(54)
        )
    );
}

/// Counts the file states but its data cannot hold are errors, found before the memory is
/// taken. Placements that multiply past what a u32 numbers: 65 537 nodes placing 65 538
/// vertices each, and 65 538 instances of them (5e9 vertices from 5000 nodes were built until
/// the memory ran out). Counts past the data: a sparse accessor with no buffer view of 1e9 or
/// 1e12 elements (they asked for 24 GB and 12 TB of zeros) from a file of 56 bytes of buffers,
/// as a primitive's positions and as an instance's translations, one of 2^32 − 1 translations
/// (within an accessor's limit, but 51 GB of zeros read before the instances were counted), and
/// a strided one of 2^60 elements in a 48-byte view (its reservation overflowed), as positions
/// and as translations. Five translations in that view are past its end.
#[test]
fn gltf_counts_past_the_data() {
    let sparse = |count: u64| {
        serde_json::json!({"componentType": 5126, "count": count, "type": "VEC3",
            "min": [0, 0, 0], "max": [1, 1, 0],
            "sparse": {"count": 3, "indices": {"bufferView": 1, "componentType": 5123},
                       "values": {"bufferView": 0}}})
    };
    let strided = |count: u64| {
        serde_json::json!({"bufferView": 0, "componentType": 5126, "count": count,
            "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]})
    };
    let plain = serde_json::json!({});
    let instanced = serde_json::json!({"extensions": {"EXT_mesh_gpu_instancing":
        {"attributes": {"TRANSLATION": 1}}}});
    let too_many = "the scene places more than 4294967295 vertices or face corners";
    let glb = placed_glb(
        65_538,
        serde_json::json!([strided(65_538)]),
        plain.clone(),
        65_537,
    );
    assert_eq!(err("nodes.glb", &glb), too_many);
    let both = serde_json::json!([strided(65_538), strided(65_538)]);
    let glb = placed_glb(65_538, both, instanced.clone(), 1);
    assert_eq!(err("instances.glb", &glb), too_many);

    let no_data = |count: u64| {
        format!("{count} elements with no data: more than the file's buffers have bytes (56)")
    };
    for count in [1_000_000_000, 1_000_000_000_000] {
        let glb = placed_glb(3, serde_json::json!([sparse(count)]), plain.clone(), 1);
        let want = format!(
            "mesh 0 primitive 0: accessor 0 (POSITION): {}",
            no_data(count)
        );
        assert_eq!(err("zeros.glb", &glb), want);
        let glb = placed_glb(
            3,
            serde_json::json!([strided(3), sparse(count)]),
            instanced.clone(),
            1,
        );
        let want = format!(
            "node 0: EXT_mesh_gpu_instancing: accessor 1 (TRANSLATION): {}",
            no_data(count)
        );
        assert_eq!(err("instances.glb", &glb), want);
    }
    let glb = placed_glb(
        3,
        serde_json::json!([strided(3), sparse(u64::from(u32::MAX))]),
        instanced.clone(),
        1,
    );
    let want = format!(
        "node 0: EXT_mesh_gpu_instancing: accessor 1 (TRANSLATION): {}",
        no_data(u64::from(u32::MAX))
    );
    assert_eq!(err("instances.glb", &glb), want);
    let outside = |n: u64, end: u64| {
        format!(
            "lies outside its buffer view: {n} elements of 12 bytes from byte 0 end at byte \
             {end}, past the view's 48 bytes"
        )
    };
    let glb = placed_glb(3, serde_json::json!([strided(1 << 60)]), plain.clone(), 1);
    assert_eq!(
        err("strided.glb", &glb),
        format!(
            "mesh 0 primitive 0: accessor 0 (POSITION): {}",
            outside(1 << 60, ((1 << 60) - 1) * 16 + 12)
        )
    );
    for translations in [1 << 60, 5] {
        let glb = placed_glb(
            3,
            serde_json::json!([strided(3), strided(translations)]),
            instanced.clone(),
            1,
        );
        assert_eq!(
            err("strided-instances.glb", &glb),
            format!(
                "node 0: EXT_mesh_gpu_instancing: accessor 1 (TRANSLATION): {}",
                outside(translations, (translations - 1) * 16 + 12)
            )
        );
    }
    // The triangle itself loads, placed by two nodes (at one place: two faces, welded).
    let glb = placed_glb(3, serde_json::json!([strided(3)]), plain, 2);
    let l = load_bytes(&glb, Format::Glb, "two.glb".as_ref()).expect("loads");
    assert_eq!((l.mesh.vertex_count(), l.mesh.face_count()), (3, 2));
}

/// A node's transform, with its parents', that is not finite where it places a vertex is named
/// with the node and the primitive (the message named only a vertex, numbered after welding):
/// scales of 1e38, the most an f32 holds, nine deep, after a node that places the same mesh
/// as it is, so the vertex is told from the first one placed.
#[test]
fn a_gltf_transform_past_f64_names_its_node() {
    let (buffer, positions_len) = square_buffer();
    let mut json: serde_json::Value =
        serde_json::from_str(&square_json(None, buffer.len(), positions_len)).expect("JSON");
    let mut nodes = vec![serde_json::json!({"mesh": 0})];
    for k in 1..=9 {
        let mut node = serde_json::json!({"scale": [1e38, 1e38, 1e38]});
        match k {
            9 => node["mesh"] = serde_json::json!(0),
            _ => node["children"] = serde_json::json!([k + 1]),
        }
        nodes.push(node);
    }
    json["nodes"] = serde_json::json!(nodes);
    json["scenes"] = serde_json::json!([{"nodes": [0, 1]}]);
    assert_eq!(
        err("far.glb", &glb(&json.to_string(), &buffer)),
        "vertex 0 (0-based) of mesh 0 primitive 0 (node 9) is not finite once placed by its \
         node's transform, with its parents'"
    );
}

/// A glTF buffer is a file beside it: a URI of another scheme, an absolute path (a device that
/// never ends, `/dev/zero`) and a folder are errors, and a file longer than the buffer is read
/// no further: 64 GiB more (a sparse file, no disk taken) would not fit in memory.
#[test]
fn gltf_buffers_are_files_beside_it() {
    let (buffer, positions_len) = square_buffer();
    let gltf = |uri: &str| square_json(Some(uri), buffer.len(), positions_len);
    for uri in ["/dev/zero", "http://example.invalid/square.bin"] {
        assert_eq!(
            err("elsewhere.gltf", gltf(uri).as_bytes()),
            format!("buffer 0: {uri} is neither a data: URI nor a path relative to the file")
        );
    }
    let folder = temp_file("folder.gltf", gltf(".").as_bytes());
    let msg = load(&folder).expect_err("a folder").to_string();
    assert!(msg.ends_with("is not a regular file"), "{msg}");
    let bin = temp_file("longer.bin", &buffer);
    let file = std::fs::OpenOptions::new()
        .write(true)
        .open(&bin)
        .expect("open");
    file.set_len(buffer.len() as u64 + (1 << 36))
        .expect("a sparse file");
    let name = bin.file_name().and_then(|n| n.to_str()).expect("a name");
    let path = temp_file("longer.gltf", gltf(name).as_bytes());
    assert_eq!(path.parent(), bin.parent());
    let loaded = load(&path).map(|l| l.mesh.face_count());
    std::fs::remove_file(&bin).expect("remove");
    assert_eq!(loaded.expect("loads"), 3);
}

/// An accessor that does not read is named by its index and what the primitive reads it as,
/// and a position that is not finite by its number. The file: a triangle's f32 positions (view
/// 0, 36 bytes) and u16 indices (view 1), with one thing at a time made wrong.
#[test]
fn gltf_accessors_that_do_not_read_are_named() {
    let file = |x: f32, position: &str, index: (u32, &str), (view0, offset0): (usize, usize)| {
        let mut bin: Vec<u8> = [0f32, 0.0, 0.0, x, 0.0, 0.0, 0.0, 1.0, 0.0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        bin.extend([0u16, 1, 2, 0].iter().flat_map(|i| i.to_le_bytes()));
        let json = serde_json::json!({
            "asset": {"version": "2.0"},
            "scenes": [{"nodes": [0]}],
            "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
            "buffers": [{"byteLength": bin.len()}],
            "bufferViews": [
                {"buffer": 0, "byteLength": view0},
                {"buffer": 0, "byteOffset": 36, "byteLength": 6}
            ],
            "accessors": [
                {"bufferView": 0, "byteOffset": offset0, "componentType": 5126, "count": 3,
                 "type": position, "min": [0, 0, 0], "max": [1, 1, 0]},
                {"bufferView": 1, "componentType": index.0, "count": 3, "type": index.1}
            ],
        });
        err("x.glb", &glb(&json.to_string(), &bin))
    };
    let u16s = (5123, "SCALAR");
    #[rustfmt::skip]
    let cases = [
        ((f32::NAN, "VEC3", u16s, (36, 0)), "0 (POSITION): position 1 (0-based), [NaN, 0, 0], is not finite"),
        ((f32::INFINITY, "VEC3", u16s, (36, 0)), "0 (POSITION): position 1 (0-based), [inf, 0, 0], is not finite"),
        ((1.0, "VEC2", u16s, (36, 0)), "0 (POSITION): has 2 components, not 3"),
        ((1.0, "VEC3", u16s, (48, 0)), "0 (POSITION): buffer view 0 (bytes 0 to 48 of buffer 0) lies outside that buffer's 44 bytes"),
        ((1.0, "VEC3", u16s, (24, 0)), "0 (POSITION): lies outside its buffer view: 3 elements of 12 bytes from byte 0 end at byte 36, past the view's 24 bytes"),
        ((1.0, "VEC3", u16s, (36, 4)), "0 (POSITION): lies outside its buffer view: 3 elements of 12 bytes from byte 4 end at byte 40, past the view's 36 bytes"),
        // An offset the spec forbids: read as given, these bytes were a denormal triangle.
        ((1.0, "VEC3", u16s, (40, 2)), "0 (POSITION): starts at byte 2 of its buffer view, not a multiple of its component size (4 bytes), as glTF requires"),
        ((1.0, "VEC3", (5123, "VEC2"), (36, 0)), "1 (indices): is of Vec2, not scalars"),
        ((1.0, "VEC3", (5126, "SCALAR"), (36, 0)), "1 (indices): is not of unsigned bytes, shorts or ints"),
    ];
    for ((x, position, index, view0), reason) in cases {
        assert_eq!(
            file(x, position, index, view0),
            format!("mesh 0 primitive 0: accessor {reason}")
        );
    }
}
