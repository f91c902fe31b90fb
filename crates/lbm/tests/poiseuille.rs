//! Body-force-driven Poiseuille flow between half-way bounce-back walls: the profile converges
//! at second order in Δx (BGK at fixed τ, diffusive scaling) and is exact for TRT with Λ = 3/16.

use lbm::cases::poiseuille_error;
use lbm::Collision;

#[test]
fn bgk_converges_at_second_order() {
    let e: Vec<f64> = [8, 16, 32]
        .iter()
        .map(|&n| poiseuille_error::<f64>(n, Collision::BGK).unwrap())
        .collect();
    let orders: Vec<f64> = e.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    for p in &orders {
        assert!(
            (1.9..2.1).contains(p),
            "errors {e:?}, observed orders {orders:?}"
        );
    }
    assert!(e[2] < 2e-3, "error at 32 cells {}", e[2]);
}

#[test]
fn trt_with_magic_three_sixteenths_is_exact_and_f32_is_close() {
    let e64 = poiseuille_error::<f64>(10, Collision::TRT).unwrap();
    assert!(e64 < 1e-9, "TRT f64 error {e64}");
    let e32 = poiseuille_error::<f32>(10, Collision::TRT).unwrap();
    assert!(e32 < 2e-4, "TRT f32 error {e32}");
}

#[test]
fn smagorinsky_adds_a_small_subgrid_viscosity_in_laminar_flow() {
    // ν_t = (C_s Δx)² |S| slows the flow a little at 16 cells with C_s = 0.1
    let laminar = poiseuille_error::<f64>(16, Collision::BGK).unwrap();
    let les = poiseuille_error::<f64>(16, Collision::bgk_les(0.1)).unwrap();
    assert!(les > laminar && les < 0.05, "laminar {laminar}, les {les}");
}
