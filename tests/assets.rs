//! The showcase surface and the default mesh asset made from it.
//!
//! `assets/default.obj` is regenerated with
//! `meshseg generate showcase --faces 20000 --out assets/default.obj`.

use std::path::Path;

use meshseg::analysis::{self, Class, Settings};
use meshseg::mesh::{Mesh, Topology};
use meshseg::shapes::{GenerateOptions, Shape, generate};

/// The options `meshseg generate showcase --faces 20000` uses.
fn asset_options() -> GenerateOptions {
    GenerateOptions {
        faces: 20_000,
        ..Default::default()
    }
}

/// Faces per class at τ = 0 with the default settings, in [`Class::ALL`] order.
fn class_counts(mesh: &Mesh) -> [usize; 5] {
    let topo = Topology::build(mesh);
    analysis::run(mesh, &topo, Settings::default())
        .segment(&topo, 0.0)
        .counts
}

fn assert_every_class(mesh: &Mesh, what: &str) {
    let counts = class_counts(mesh);
    for (class, n) in Class::ALL.into_iter().zip(counts) {
        assert!(
            n * 100 >= mesh.face_count(),
            "{what}: {n} {class} faces of {}; all: {counts:?}",
            mesh.face_count()
        );
    }
}

#[test]
fn regular_showcase_grid_shows_every_class() {
    let mesh = generate(Shape::Showcase, &asset_options());
    assert_eq!(mesh.face_count(), 20_000);
    assert_every_class(&mesh, "generated showcase");
}

#[test]
fn default_asset_is_the_generated_showcase() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/default.obj");
    let loaded = meshseg::io::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let expected = generate(Shape::Showcase, &asset_options());
    assert_eq!(loaded.mesh.positions(), expected.positions(), "positions");
    assert!(loaded.mesh.faces().eq(expected.faces()), "faces");
    // Byte for byte too, so the file is what the README's command writes today.
    let mut written = Vec::new();
    meshseg::io::write_obj(&expected, &mut written).unwrap_or_else(|e| panic!("{e}"));
    let stored = std::fs::read(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        stored == written,
        "assets/default.obj differs from `meshseg generate showcase --faces 20000`'s output \
         from byte {}",
        stored
            .iter()
            .zip(&written)
            .take_while(|(a, b)| a == b)
            .count()
    );
    assert_every_class(&loaded.mesh, "assets/default.obj");
    let size = std::fs::metadata(&path)
        .map(|m| m.len())
        .unwrap_or(u64::MAX);
    assert!(size < 1_500_000, "{size} bytes");
}
