//! `kinematics`: the tip position with the flexural displacement of link 2.

use flexlink::kinematics::Geometry;
use flexlink::model::Model;
use flexlink::robot::Configuration;

/// The tip is the material point s = L2 with its flexural displacement (eq. 7).
#[test]
fn tip_includes_deflection() {
    let geometry = Geometry {
        configuration: Configuration::PR,
        l1: 0.2,
        l2: 0.8,
        alpha0: 0.0,
        beta0: 0.0,
    };
    let model = Model::new(geometry, 2, 0.1, 0.1, 1.0, None, None, None);
    let mut q = vec![0.0; 8];
    q[1] = std::f64::consts::FRAC_PI_2; // link 2 along +Y
    q[6] = 0.01; // tip deflection along +Y2 = −X
    let tip = model.tip(&q);
    assert!(
        (tip[0] - (0.2 - 0.01)).abs() < 1e-15 && (tip[1] - 0.8).abs() < 1e-15,
        "{tip:?}"
    );
}
