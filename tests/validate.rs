//! The accuracy table's known answers: regular grids of convex surfaces are classified exactly;
//! the paper's method takes the sign of the polyhedral fold where jitter makes it disagree with
//! the surface, which HK does not.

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
    assert!(
        r.scored < r.faces,
        "faces near the K = 0 circles are skipped"
    );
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
fn markdown_has_a_line_per_row() {
    let rows = vec![row(Shape::Saddle, 500, 0.0)];
    let md = validate::markdown(&rows);
    assert_eq!(md.lines().count(), 3);
    assert!(
        md.lines()
            .nth(2)
            .is_some_and(|l| l.starts_with("| saddle | regular |"))
    );
}
