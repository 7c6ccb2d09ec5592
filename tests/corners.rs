//! The corner projection (thesis eq 5.1-5.4) is written twice: in the
//! vehicle crate, which owns the sign conventions (`Corner::from_body`),
//! and in the signal crate, which must not depend on a vehicle model
//! (`BogieGeometry::to_corners`). They must agree corner by corner.

use railfdi::signal::corners::BogieGeometry;
use railfdi::vehicle::{Corner, VehicleParams};

#[test]
fn both_corner_projections_agree() {
    let p = VehicleParams::default();
    let g = BogieGeometry::new(p.semi_wheelbase_m, p.semi_gauge_m).expect("positive");
    for k in 0..200u64 {
        let u = |m: u64| ((k * m) % 1009) as f64 / 1009.0 - 0.5;
        let bpr = [u(7919), 3.0 * u(104_729), 5.0 * u(15_485_863)];
        let signal = g.to_corners(bpr);
        for c in Corner::ALL {
            let vehicle = c.from_body(bpr[0], bpr[1], bpr[2], p.semi_wheelbase_m, p.semi_gauge_m);
            assert!(
                (signal[c.index()] - vehicle).abs() <= 1e-15 * (1.0 + vehicle.abs()),
                "{c}"
            );
        }
    }
}
