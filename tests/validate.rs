//! The accuracy table's known answers: regular grids of convex surfaces are classified exactly;
//! the paper's method takes the sign of the polyhedral fold where jitter makes it disagree with
//! the surface, which HK does not; on regular latitude-longitude grids its sign on the diagonal
//! edges is a third-order quantity, which f32 rounding of the coordinates decides.

use meshseg::shapes::{self, GenerateOptions, Shape};
use meshseg::validate::{self, Row};

fn row(shape: Shape, faces: usize, jitter: f64) -> Row {
    let mesh = shapes::generate(
        shape,
        &GenerateOptions {
            faces,
            jitter,
            noise: 0.0,
            seed: 1,
        },
    );
    validate::score(shape, &mesh, jitter > 0.0)
}

#[test]
fn regular_convex_surfaces_score_fully() {
    let r = row(Shape::Sphere, 5000, 0.0);
    assert_eq!(r.scored, r.faces);
    assert_eq!(
        (r.paper_pct, r.normal_variation_pct, r.hk_pct),
        (100.0, 100.0, 100.0)
    );
    let r = row(Shape::Torus, 5000, 0.0);
    assert_eq!(r.paper_pct, 100.0);
    // 78 × 32 cells of two triangles; skipped (|K| under 5% of its largest at the centre) are
    // the 4 rows of 78 triangles beside the two circles where K = 0, top and bottom of the tube.
    assert_eq!((r.faces, r.scored), (4992, 4680), "{r:?}");
}

#[test]
fn jitter_costs_the_paper_method_but_not_hk() {
    let r = row(Shape::Torus, 20000, validate::JITTER);
    assert!((60.0..85.0).contains(&r.paper_pct), "{r:?}");
    assert!(r.hk_pct > 95.0, "{r:?}");
    let r = row(Shape::Sphere, 20000, validate::JITTER);
    assert!(r.paper_pct < 80.0 && r.normal_variation_pct > 95.0, "{r:?}");
}

#[test]
fn normal_errors_shrink_with_resolution() {
    let coarse = row(Shape::Ellipsoid, 2000, 0.0);
    let fine = row(Shape::Ellipsoid, 20000, 0.0);
    for m in 0..4 {
        assert!(fine.normal_error_deg[m] < coarse.normal_error_deg[m] / 4.0);
        assert!(fine.normal_error_deg[m] < 0.1);
    }
}

#[test]
fn f32_coordinates_flip_the_paper_method_on_regular_grids_only() {
    // Latitude-longitude lines are lines of curvature, so at a diagonal edge `M − E` (the
    // quad's twist, `h² X_uv` to second order) lies in the tangent plane but for a third-order
    // term: `nM·nE` is small, and f32 rounding of the coordinates can set its sign.
    let r = row(Shape::Sphere, 20000, 0.0);
    assert!(r.paper_f32_changed_pct > 5.0, "{r:?}");
    assert_eq!(r.normal_variation_f32_changed_pct, 0.0, "{r:?}");
    let r = row(Shape::Sphere, 20000, validate::JITTER);
    assert!(r.paper_f32_changed_pct < 1.0, "{r:?}");
    // Coarse enough, the third-order term is far above f32's rounding.
    let r = row(Shape::Torus, 2000, 0.0);
    assert_eq!(r.paper_f32_changed_pct, 0.0, "{r:?}");
}

#[test]
fn markdown_has_a_line_per_row() {
    let rows = vec![row(Shape::Saddle, 500, 0.0)];
    let md = validate::markdown(&rows);
    assert_eq!(md.lines().count(), 3);
    assert!(
        md.lines()
            .nth(2)
            .is_some_and(|l| l.starts_with("| saddle | regular |"))
    );
    let md = validate::precision_markdown(&rows);
    assert_eq!(md.lines().count(), 3);
    assert!(md.lines().nth(2).is_some_and(|l| l.ends_with("% |")));
}

/// HK's K and H converge to the closed forms on regular grids, and so does the mean sectional
/// curvature on the sphere (every direction has curvature 1 there); under jitter HK stays a
/// few percent off at every resolution, the pointwise non-convergence of these estimators on
/// irregular meshes (Xu 2004, Hildebrandt et al. 2006).
#[test]
fn curvature_errors_vanish_on_regular_grids_only() {
    let r = row(Shape::Sphere, 20000, 0.0);
    for (i, [median, mean]) in r.curvature_error_pct.into_iter().enumerate() {
        assert!(
            median < 0.1 && mean < 0.1,
            "estimate {i}: {median}% / {mean}%"
        );
    }
    let r = row(Shape::Torus, 20000, 0.0);
    for [median, mean] in &r.curvature_error_pct[..2] {
        assert!(*median < 0.1 && *mean < 0.1, "{median}% / {mean}%");
    }
    let coarse = row(Shape::Torus, 2000, validate::JITTER).curvature_error_pct;
    let fine = row(Shape::Torus, 20000, validate::JITTER).curvature_error_pct;
    for i in 0..2 {
        let (c, f) = (coarse[i][0], fine[i][0]);
        assert!(
            c > 1.0 && f > 1.0 && f > 0.5 * c,
            "HK estimate {i}: {c}% then {f}%"
        );
    }
}

/// The README's accuracy tables are `meshseg validate`'s, row for row: every jittered figure
/// is pinned there (the tests above bound them), and the README cannot go stale.
#[test]
fn the_readmes_tables_are_what_validate_prints() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
        .expect("README.md");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_meshseg"))
        .arg("validate")
        .output()
        .expect("the binary runs");
    assert!(out.status.success());
    let printed = String::from_utf8(out.stdout).expect("UTF-8");
    let rows: Vec<&str> = printed.lines().filter(|l| l.starts_with('|')).collect();
    assert!(rows.len() > 40, "{printed}");
    // In the README's order, each row once after the one before, and no other row between
    // the first and the last.
    let start = readme
        .find(&format!("\n{}\n", rows[0]))
        .expect("the README has the first row");
    let mut rest = &readme[start..];
    let mut end = start;
    for row in &rows {
        let at = rest
            .find(&format!("\n{row}\n"))
            .unwrap_or_else(|| panic!("the README lacks, after the rows before it:\n{row}"));
        end += at + 1 + row.len();
        rest = &rest[at + 1 + row.len()..];
    }
    let shown: Vec<&str> = readme[start..end]
        .lines()
        .filter(|l| l.starts_with('|'))
        .collect();
    assert_eq!(shown, rows, "the README's tables hold other rows");
}

/// A row is the same bit for bit on one thread as on several: its means are summed in a fixed
/// order (the normals' errors were folded as rayon split the work, which moved their last
/// digits in `validate --json` from run to run).
#[test]
fn rows_do_not_depend_on_the_threads() {
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a pool");
        pool.install(|| row(Shape::Torus, 50_000, validate::JITTER))
    };
    let one = serde_json::to_string(&on(1)).expect("json");
    for threads in [2, 3, 8] {
        assert_eq!(serde_json::to_string(&on(threads)).expect("json"), one);
    }
}
