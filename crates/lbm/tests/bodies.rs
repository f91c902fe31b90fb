//! Coarse versions of the immersed-boundary validation cases; the full-resolution runs are
//! `aquafmu cfd cylinder|sphere` with their results in `results/cfd/`.
//!
//! All three retract the markers by the IB wall offset. At D = 8 cells the retracted marker ring of the cylinder has a radius of 3.2 cells, the
//! domains are small (cylinder 16 D × 12 D: blockage 8 %; sphere 8 D × 5 D × 5 D) and the
//! tolerances are those honest for that: measured at the time of writing, Re 40: C_d 1.78,
//! L_w/D 1.59; Re 100: C_d 1.33, C_l amplitude 0.16, St 0.181; sphere Re 100: C_d 1.13
//! (Schiller-Naumann 1.09). The lift amplitude and the wake length need D ≈ 20 (see
//! `results/cfd/README.md`); here they are only required to be of the right kind.

use lbm::cases::{run_body_flow, schiller_naumann, BodyFlow, Shape, IB_WALL_OFFSET};

fn coarse_cylinder(re: f64, time: f64) -> BodyFlow {
    let mut case = BodyFlow::new(Shape::Cylinder, re);
    case.d_cells = 8;
    case.retraction = IB_WALL_OFFSET;
    case.length = 16.0;
    case.width = 12.0;
    case.upstream = 5.0;
    case.time = time;
    case
}

#[test]
fn coarse_cylinder_re40_is_steady_with_a_recirculation() {
    let r = run_body_flow::<f32>(&coarse_cylinder(40.0, 60.0), |_| {}).unwrap();
    assert!(r.converged, "no steady state within 60 D/U");
    assert!((r.cd / 1.60 - 1.0).abs() < 0.15, "C_d {}", r.cd);
    let lw = r.lw_d.unwrap();
    assert!((1.2..2.8).contains(&lw), "L_w/D {lw}");
}

#[test]
fn coarse_cylinder_re100_sheds_at_the_strouhal_frequency() {
    let r = run_body_flow::<f32>(&coarse_cylinder(100.0, 100.0), |_| {}).unwrap();
    let st = r.st.expect("no vortex shedding");
    assert!((st / 0.169 - 1.0).abs() < 0.10, "St {st}");
    assert!((r.cd / 1.43 - 1.0).abs() < 0.10, "C_d {}", r.cd);
    let cl = r.cl_amp.unwrap();
    assert!((0.1..0.5).contains(&cl), "C_l amplitude {cl}");
}

#[test]
fn coarse_sphere_re100_drag_follows_schiller_naumann() {
    let mut case = BodyFlow::new(Shape::Sphere, 100.0);
    case.d_cells = 8;
    case.length = 8.0;
    case.width = 5.0;
    case.upstream = 3.0;
    case.time = 20.0;
    let r = run_body_flow::<f32>(&case, |_| {}).unwrap();
    let reference = schiller_naumann(100.0);
    assert!(
        (r.cd / reference - 1.0).abs() < 0.10,
        "C_d {} vs {reference}",
        r.cd
    );
}
