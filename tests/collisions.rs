//! Binary collisions against the exact solution of the linear spring–dashpot law
//! (the linear spring–dashpot law's exact solution): restitution and contact time, disk–disk and disk–wall.

mod common;
use common::*;

use grains::validation::collision::{self, Collision};

/// Exact contact time and restitution (t_c = π/ω, e = exp(−β t_c); with the force clamped at zero, the
/// contact ends at F_n = 0, §5.5) — written here independently of the engine's own formula.
fn exact(spec: &grains::SceneSpec, m_eff: f64) -> (f64, f64) {
    let m = &spec.material;
    let zeta = m.damping_ratio();
    let w0 = (m.kn / m_eff).sqrt();
    let beta = zeta * w0;
    let w = (w0 * w0 - beta * beta).sqrt();
    if !m.clamp_attractive {
        let tc = std::f64::consts::PI / w;
        (tc, (-beta * tc).exp())
    } else {
        let tf = (std::f64::consts::PI - (2.0 * beta * w / (w * w - beta * beta)).atan()) / w;
        let ratio = (-beta * tf).exp() * ((w * tf).cos() - beta / w * (w * tf).sin());
        (tf, -ratio)
    }
}

fn disk_disk(sets: &[(&str, &str)], v0: f64, r: f64) -> (Collision, (f64, f64)) {
    let spec = spec_with(sets);
    let c = collision::disk_disk(&spec, v0, r).unwrap();
    let ex = exact(&spec, c.m_eff);
    let engine_exact = collision::exact(&spec, c.m_eff);
    if !spec.material.clamp_attractive {
        assert!(
            (engine_exact.0 - ex.0).abs() < 1e-12 * ex.0 && (engine_exact.1 - ex.1).abs() < 1e-12
        );
    }
    (c, ex)
}

fn disk_wall(sets: &[(&str, &str)], v0: f64) -> (Collision, (f64, f64)) {
    let spec = spec_with(sets);
    let c = collision::disk_wall(&spec, v0).unwrap();
    (c, exact(&spec, c.m_eff))
}

fn assert_close(what: &str, measured: f64, exact: f64, tol: f64) {
    let err = (measured - exact).abs() / exact;
    assert!(
        err < tol,
        "{what}: measured {measured}, exact {exact}, relative error {err:.3e} >= {tol:.1e}"
    );
}

#[test]
fn disk_disk_restitution_and_contact_time_match_exact_at_default_dt() {
    for v0 in [0.1, 1.0, 10.0] {
        let (m, (tc, e)) = disk_disk(&[], v0, 0.5);
        assert_close("restitution", m.restitution, e, 1e-3);
        assert_close("contact time", m.contact_time, tc, 1e-3);
        assert!(
            (e - 0.9).abs() < 1e-12,
            "the dashpot is chosen so that e is exactly 0.9"
        );
    }
}

#[test]
fn unequal_disks_have_the_same_restitution() {
    for r in [0.45, 0.55] {
        let (m, (_, e)) = disk_disk(&[], 1.0, r);
        assert_close("restitution", m.restitution, e, 1e-3);
        assert!((e - 0.9).abs() < 1e-12);
    }
}

#[test]
fn disk_wall_restitution_and_contact_time_match_exact() {
    for v0 in [0.1, 1.0, 10.0] {
        let (m, (tc, e)) = disk_wall(&[], v0);
        assert_close("restitution", m.restitution, e, 1e-3);
        assert_close("contact time", m.contact_time, tc, 1e-3);
    }
}

/// With the normal force cut at zero, e converges to the exact clamped value 0.9020 (Schwager &
/// Pöschel, Granular Matter 9, 465 (2007)) only at first order (the force has a kink where it is cut): ~2e-3 at t_c/50, ~3e-4 at t_c/200.
#[test]
fn clamped_normal_force_converges_to_the_schwager_poschel_restitution() {
    let mut errors = Vec::new();
    for ratio in ["0.02", "0.005"] {
        let (m, (_, e)) = disk_disk(
            &[("clamp_attractive", "true"), ("dt_over_tc", ratio)],
            1.0,
            0.5,
        );
        assert!((e - 0.9020).abs() < 1e-4, "exact clamped e = {e}");
        errors.push((m.restitution - e).abs() / e);
    }
    assert!(
        errors[0] < 2.5e-3,
        "clamped e error at t_c/50: {:.3e}",
        errors[0]
    );
    assert!(
        errors[1] < 5e-4,
        "clamped e error at t_c/200: {:.3e}",
        errors[1]
    );
    assert!(
        errors[1] < errors[0] / 3.0,
        "clamped e error must shrink with dt: {errors:?}"
    );
}

#[test]
fn collision_errors_shrink_with_dt() {
    let mut last = (f64::INFINITY, f64::INFINITY);
    for ratio in ["0.05", "0.02", "0.01"] {
        let (m, (tc, e)) = disk_disk(&[("dt_over_tc", ratio)], 1.0, 0.5);
        let err = (
            (m.restitution - e).abs() / e,
            (m.contact_time - tc).abs() / tc,
        );
        eprintln!(
            "dt = {ratio} t_c: restitution error {:.3e}, contact-time error {:.3e}",
            err.0, err.1
        );
        assert!(
            err.0 < last.0 && err.1 < last.1,
            "errors must shrink with dt: {err:?} after {last:?}"
        );
        last = err;
    }
}

/// The friction law of scene format 2: a grain sliding on a floor under its own weight (at rest
/// in the normal direction, the Coulomb cap far away) loses its slip v − rω at exactly
/// λ = 3 γ_t (1/m + r²/I = 3/m for a disk), whatever k_n; and with the cap binding, it
/// decelerates at μ_p g while sliding.
#[test]
fn slip_relaxes_at_three_gamma_t_and_slides_at_the_coulomb_cap() {
    use glam::DVec2;
    use grains::particles::Disk;
    let slip_after = |sets: &[(&str, &str)], t: f64| -> (f64, f64, f64, f64) {
        let spec = spec_with(sets);
        let m = spec.material.disk_mass(0.5);
        let rest = 0.5 - m / spec.material.kn;
        let mut disk = Disk::at_rest(DVec2::new(5.0, rest), 0.5);
        disk.vel = DVec2::new(0.01, 0.0);
        let mut w = world(&spec, &[disk], vec![floor()], DVec2::new(0.0, -1.0));
        let steps = (t / w.dt()).round() as u64;
        w.run(steps).unwrap();
        let b = &w.particles().bodies[0];
        // Contact-point velocity of a disk on a floor: v + r ω (ω counter-clockwise).
        (
            b.vel.x + 0.5 * b.omega,
            w.time(),
            spec.material.gamma_t,
            w.dt(),
        )
    };
    // The explicit update is exact only as dt → 0: the error shrinks with dt (at least first
    // order: a quarter of the step gives under a third of the error) and stays a small
    // fraction of λ dt.
    for kn in ["1e5", "1e6"] {
        for gamma in ["10", "100"] {
            let error = |ratio: &str| {
                let sets = [
                    ("kn", kn),
                    ("gamma_t", gamma),
                    ("friction", "10"),
                    ("dt_over_tc", ratio),
                ];
                let (slip, t, g, dt) = slip_after(&sets, 0.005);
                let exact = 0.01 * (-3.0 * g * t).exp();
                ((slip - exact).abs() / exact, 3.0 * g * dt)
            };
            let (coarse, lambda_dt) = error("0.02");
            let (fine, _) = error("0.005");
            assert!(
                coarse < 0.1 * lambda_dt && fine < coarse / 3.0,
                "kn {kn}, gamma_t {gamma}: relative error {coarse:.2e} at λdt = {lambda_dt:.3}, \
                 {fine:.2e} at dt/4"
            );
        }
    }
    // Cap binding (γ_t large, μ_p small): sliding at the cap decelerates the centre at μ_p g
    // and spins the disk up at 2 μ_p g / r, so the slip falls at 3 μ_p g until it stops.
    let (slip, t, _, _) = slip_after(&[("gamma_t", "1000"), ("friction", "0.1")], 0.01);
    assert_close("slip at the cap", slip, 0.01 - 3.0 * 0.1 * t, 2e-3);
}
