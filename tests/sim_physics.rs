//! Simulator physics against analytic results: a free dipole in a uniform field oscillates at
//! ω = √(|m||b| / J); the magnetic wrench uses the field model at the actual currents.

use emns::config::discovery::find_agent;
use emns::magnetics::{Coil, Family, FieldModel, Source};
use emns::sim::dynamics::{actuator_generalised_forces, derivative, rk4, BodyParams, DofMask};

#[test]
fn free_dipole_in_a_uniform_field_oscillates_at_the_analytic_frequency() {
    // one "coil" producing a uniform field b = 10 mT/A along +z (interior order-1 term: b = −a₁ ẑ)
    let model = FieldModel {
        name: "uniform".into(),
        coils: vec![Coil {
            name: "c".into(),
            sources: vec![Source {
                position_m: [0.0; 3],
                direction: [0.0, 0.0, -1.0],
                family: Family::Interior,
                coefficients: vec![0.01],
            }],
        }],
        offset: vec![],
        workspace_m: None,
    };
    let agent = find_agent("octomag_pendulum").expect("ships");
    let mut p = BodyParams::from_agent(&agent);
    p.pm = 0.0;
    p.damping = 0.0;
    let m = agent.moment_am2;
    let b = 0.01;
    let omega = (m * b / p.j_perp).sqrt();
    let g = [0.0; 3];
    let mut y = [0.01, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let h = 1e-4;
    let mut crossings = Vec::new();
    let mut t = 0.0;
    while crossings.len() < 11 && t < 20.0 {
        let prev = y[0];
        y = rk4(&y, h, |s| {
            let n = emns::plant::kinematics::dipole_axis(s[0], s[1]);
            let pos = emns::plant::kinematics::magnet_position(
                &nalgebra::Vector3::zeros(),
                agent.magnet_lever_m,
                s[0],
                s[1],
            );
            let (bf, gf) = model.field_at(&[pos[0], pos[1], pos[2]], &[1.0]);
            let mv = m * n;
            let q = actuator_generalised_forces(
                s[0],
                s[1],
                agent.magnet_lever_m,
                &mv.cross(&bf),
                &(gf * mv),
            );
            derivative(&p, s, &[q[0], q[1], 0.0, 0.0], &g, DofMask::ACTUATOR)
        });
        t += h;
        if prev > 0.0 && y[0] <= 0.0 {
            crossings.push(t);
        }
    }
    let period = (crossings[10] - crossings[0]) / 10.0;
    let want = 2.0 * std::f64::consts::PI / omega;
    eprintln!("period {period:.6} s vs analytic {want:.6} s");
    assert!(
        (period - want).abs() < 1e-3 * want,
        "period {period} vs {want}"
    );
}
