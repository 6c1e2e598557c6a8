//! Tests of the sleeper's parameter checks and of its beam modes' normalisation.

use super::*;

/// Every field is checked, by name, at and just past its limit.
#[test]
fn sleeper_params_refuse_each_bad_field_by_name() {
    assert!(SleeperParams::wooden().validate().is_ok());
    assert!(SleeperParams::concrete().validate().is_ok());
    type Edit = fn(&mut SleeperParams);
    let bad: [(&str, Edit); 13] = [
        ("sleeper.length", |p| p.length = 0.0),
        ("sleeper.young", |p| p.young = -1.0),
        ("sleeper.shear_modulus", |p| p.shear_modulus = 0.0),
        ("sleeper.density", |p| p.density = f64::NAN),
        ("sleeper.area", |p| p.area = 0.0),
        ("sleeper.inertia", |p| p.inertia = f64::INFINITY),
        ("sleeper.shear_coefficient", |p| p.shear_coefficient = 0.0),
        ("sleeper.damping_ratio", |p| p.damping_ratio = -1e-9),
        ("sleeper.damping_ratio", |p| p.damping_ratio = 1.0),
        ("sleeper.max_frequency", |p| p.max_frequency = 0.0),
        ("sleeper.n_elements", |p| p.n_elements = 7),
        ("sleeper.n_elements", |p| p.n_elements = 2001),
        ("sleeper.n_elements", |p| p.n_elements = 0),
    ];
    for (name, edit) in bad {
        let mut p = SleeperParams::wooden();
        edit(&mut p);
        let e = p.validate().expect_err(name);
        assert!(e.to_string().contains(name), "{name}: {e}");
    }
    let ok: [Edit; 4] = [
        |p| p.damping_ratio = 0.0,
        |p| p.damping_ratio = 0.999,
        |p| p.n_elements = 8,
        |p| p.n_elements = 2000,
    ];
    for edit in ok {
        let mut p = SleeperParams::wooden();
        edit(&mut p);
        assert!(p.validate().is_ok(), "{p:?}");
    }
}

/// The beam's modes are mass-normalised and stiffness-orthogonal: `phi_a' M phi_b =
/// delta_ab` and `phi_a' K phi_b = w_a^2 delta_ab`, on a clamped set of DOFs and on all.
#[test]
fn beam_modes_are_mass_normalised_and_orthogonal() {
    let fe = SleeperParams::wooden().beam_fe();
    let all: Vec<usize> = (0..fe.mass.len()).collect();
    let inner: Vec<usize> = (2..fe.mass.len() - 2).collect();
    for dofs in [all, inner] {
        let (om, sh) = beam_modes(&fe, &dofs).unwrap();
        let n = fe.mass.len();
        let top = om.last().copied().unwrap();
        for a in [0, 3, 7, dofs.len() / 2] {
            for b in [0, 3, 7, dofs.len() / 2] {
                let m: f64 = (0..n).map(|i| sh[a][i] * fe.mass[i] * sh[b][i]).sum();
                let k: f64 = (0..n)
                    .map(|i| {
                        (0..n)
                            .map(|j| sh[a][i] * fe.stiffness[(i, j)] * sh[b][j])
                            .sum::<f64>()
                    })
                    .sum();
                let (wm, wk) = if a == b {
                    (1.0, om[a] * om[a])
                } else {
                    (0.0, 0.0)
                };
                assert!((m - wm).abs() < 1e-9, "{a} {b}: {m}");
                assert!((k - wk).abs() < 1e-9 * top * top, "{a} {b}: {k} {wk}");
            }
        }
    }
}
