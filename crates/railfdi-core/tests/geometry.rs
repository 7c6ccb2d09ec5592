//! The corner projection against its inverse and against the formula of
//! thesis eq 5.1-5.4, for any geometry.

use proptest::prelude::*;
use railfdi_core::{BogieGeometry, Corner};

proptest! {
    #[test]
    fn corner_maps_invert(b in -10.0f64..10.0, p in -10.0f64..10.0, r in -10.0f64..10.0, lbx in 0.5f64..2.0, lby in 0.5f64..2.0) {
        let g = BogieGeometry::new(lbx, lby).expect("valid");
        let back = g.from_corners(g.to_corners([b, p, r]));
        prop_assert!((back[0] - b).abs() < 1e-12 && (back[1] - p).abs() < 1e-12 && (back[2] - r).abs() < 1e-12);
    }

    #[test]
    fn each_corner_is_bounce_plus_its_lever_arms(b in -10.0f64..10.0, p in -10.0f64..10.0, r in -10.0f64..10.0, lbx in 0.5f64..2.0, lby in 0.5f64..2.0) {
        let g = BogieGeometry::new(lbx, lby).expect("valid");
        let c = g.to_corners([b, p, r]);
        // eq 5.1-5.4 as the thesis prints them
        let printed = [b + lbx * p + lby * r, b + lbx * p - lby * r, b - lbx * p + lby * r, b - lbx * p - lby * r];
        for corner in Corner::ALL {
            let i = corner.index();
            prop_assert!((c[i] - printed[i]).abs() <= 1e-12, "{corner}");
            prop_assert_eq!(c[i], g.corner(corner, [b, p, r]));
        }
    }
}
