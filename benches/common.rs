//! Shared by the benchmarks: generated torus OBJ files in the temporary folder.

use std::io::BufWriter;
use std::path::PathBuf;

use meshseg::shapes::{self, GenerateOptions, Shape};

/// A torus OBJ of about `faces` faces, as `meshseg generate torus --faces N` writes it, made
/// once and kept in the temporary folder.
pub fn torus_obj(faces: usize) -> PathBuf {
    let path = std::env::temp_dir().join(format!("meshseg-bench-torus-{faces}.obj"));
    if !path.exists() {
        let mesh = shapes::generate(
            Shape::Torus,
            &GenerateOptions {
                faces,
                ..Default::default()
            },
        );
        let tmp = path.with_extension("partial");
        let file = std::fs::File::create(&tmp).expect("temp folder is writable");
        meshseg::io::write_obj(&mesh, &mut BufWriter::new(file)).expect("write OBJ");
        std::fs::rename(&tmp, &path).expect("rename");
    }
    path
}
