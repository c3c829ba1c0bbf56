//! Rolling without slip and the conservation laws of an elastic gas.

mod common;
use common::*;
use glam::DVec2;
use grains::particles::Disk;

/// A disk launched sliding (no spin) on a flat floor ends rolling at 2/3 of its speed
/// (angular momentum about the contact point, with I = m r^2 / 2).
#[test]
fn sliding_disk_ends_rolling_at_two_thirds_speed() {
    let spec = spec_with(&[]);
    let v0 = 2.0;
    let r = 0.5;
    let m = spec.material.disk_mass(r);
    let rest_overlap = m / spec.material.kn;
    let disk = Disk {
        pos: DVec2::new(5.0, r - rest_overlap),
        vel: DVec2::new(v0, 0.0),
        omega: 0.0,
        radius: r,
    };
    let mut w = world(&spec, &[disk], vec![floor()], DVec2::new(0.0, -1.0));
    // Sliding stops after v0 / (3 mu g) = 1.7 time units; run 4.
    let steps = (4.0 / w.dt()) as u64;
    w.run(steps).unwrap();
    let b = w.particles().bodies[0];
    let slip = b.vel.x + b.omega * r;
    assert!(
        (b.vel.x / v0 - 2.0 / 3.0).abs() < 1e-3,
        "final speed ratio {}",
        b.vel.x / v0
    );
    assert!(slip.abs() < 1e-6, "still slipping at {slip}");
}

/// An elastic (e = 1), frictionless gas between two flat walls, periodic in x, no gravity:
/// x-momentum is conserved to rounding; the error of kinetic + spring energy over 20 time units
/// (~3e-4 at t_c/25, ~2e-4 at t_c/50, measured) is bounded by 5e-4 at t_c/50 and shrinks with dt
/// (about first order: the entry of each contact falls between steps).
#[test]
fn elastic_gas_conserves_energy_and_momentum() {
    let mut drift = Vec::new();
    for ratio in ["0.04", "0.02", "0.01"] {
        let spec = spec_with(&[("dt_over_tc", ratio)]);
        let mut w = grains::validation::gas::elastic_gas(&spec).unwrap();
        let energy = grains::validation::gas::energy;
        let e0 = energy(&w);
        let px0 = w.particles().momentum().x;
        let steps = (20.0 / w.dt()) as u64;
        let mut worst = 0.0f64;
        for k in 0..steps {
            w.step().unwrap();
            if k % 50 == 0 {
                worst = worst.max((energy(&w) - e0).abs() / e0);
            }
        }
        let px = w.particles().momentum().x;
        assert!(
            (px - px0).abs() < 1e-12 * (1.0 + px0.abs()) * 250.0,
            "x momentum {px0} -> {px}"
        );
        eprintln!("dt = {ratio} t_c: worst relative error of kinetic + spring energy {worst:.3e}");
        drift.push(worst);
    }
    assert!(
        drift[1] < 5e-4,
        "energy error at t_c/50 over 20 time units: {:.3e}",
        drift[1]
    );
    for k in 1..drift.len() {
        assert!(
            drift[k] < drift[k - 1] / 1.5,
            "energy error must shrink with dt: {drift:?}"
        );
    }
}
