//! The thesis's printed matrices, equations of motion and energies against the corrected
//! references: each test asserts that printed and derived differ *exactly* at the entries
//! listed in `verify/ERRATA.md` (1-based `(row, column)`) and agree everywhere else, at
//! several generic random parameter sets where no coincidence can hide a difference.
//! The references themselves are proven equal to `codegen` in `reference_vs_codegen.rs`.

use nalgebra::DMatrix;
use verify::printed;
use verify::reference::{generic, Bar, FcmVariant, Mats};
use verify::{differing, Rng};

const SEEDS: [u64; 8] = [1, 2, 3, 5, 8, 13, 21, 34];

type Entries = &'static [(usize, usize)];

/// `printed` and `derived` differ exactly at `expected` (for every matrix named).
fn check(what: &str, printed: &DMatrix<f64>, derived: &DMatrix<f64>, expected: Entries) {
    assert_eq!(
        differing(printed, derived),
        expected.to_vec(),
        "{what}: printed vs derived"
    );
}

/// Expected differing entries of `M, C, K, F, G`.
struct Diff {
    m: Entries,
    c: Entries,
    k: Entries,
    f: Entries,
    g: Entries,
}

const NONE: Diff = Diff {
    m: &[],
    c: &[],
    k: &[],
    f: &[],
    g: &[],
};

fn check_mats(what: &str, p: &Mats, d: &Mats, e: &Diff) {
    check(&format!("{what} M"), &p.m, &d.m, e.m);
    check(&format!("{what} C"), &p.c, &d.c, e.c);
    check(&format!("{what} K"), &p.k, &d.k, e.k);
    check(&format!("{what} F"), &p.f, &d.f, e.f);
    check(&format!("{what} G"), &p.g, &d.g, e.g);
}

fn permute(x: &Mats, order: &[usize]) -> Mats {
    // Printed coordinate i is project coordinate order[i]: P[order[i]] = printed[i].
    let n = order.len();
    let mut out = x.clone();
    for i in 0..n {
        for j in 0..n {
            out.m[(order[i], order[j])] = x.m[(i, j)];
            out.c[(order[i], order[j])] = x.c[(i, j)];
            out.k[(order[i], order[j])] = x.k[(i, j)];
        }
        for j in 0..x.f.ncols() {
            out.f[(order[i], j)] = x.f[(i, j)];
            out.g[(order[i], j)] = x.g[(i, j)];
        }
    }
    out
}

// ---------------------------------------------------------------- quarter car

#[test]
fn qcm_eq_3_9_is_correct() {
    for s in SEEDS {
        let p = generic::qcm(&mut Rng::new(s), false);
        check_mats("3.9", &printed::qcm_3_9(&p), &p.matrices(), &NONE);
    }
}

#[test]
fn qcm_eq_3_1_3_2_are_correct() {
    for s in SEEDS {
        let p = generic::qcm(&mut Rng::new(s), false);
        check_mats("3.1-3.2", &printed::qcm_3_1_3_2(&p), &p.matrices(), &NONE);
    }
}

#[test]
fn qcm_energies_3_3_3_5_are_correct() {
    for s in SEEDS {
        let p = generic::qcm(&mut Rng::new(s), false);
        check_mats("3.3-3.5", &printed::qcm_3_3_3_5(&p), &p.matrices(), &NONE);
    }
}

#[test]
fn qcm_eq_3_10_3_11_are_correct() {
    for s in SEEDS {
        let p = generic::qcm(&mut Rng::new(s), true);
        check_mats(
            "3.10-3.11",
            &printed::qcm_3_10_3_11(&p),
            &p.matrices(),
            &NONE,
        );
    }
}

/// A2: 3.12 is right in its own order `[xu, xs]`, but that order contradicts 3.9 and the
/// state vector defined right after it; read in the order of 3.9, these entries differ.
#[test]
fn qcm_eq_3_12_is_correct_only_in_its_own_wheel_first_order() {
    for s in SEEDS {
        let p = generic::qcm(&mut Rng::new(s), true);
        let pr = printed::qcm_3_12(&p);
        check_mats(
            "3.12 permuted",
            &permute(&pr, &printed::QCM_3_12_ORDER),
            &p.matrices(),
            &NONE,
        );
        check_mats(
            "3.12 read in the order of 3.9",
            &pr,
            &p.matrices(),
            &Diff {
                m: &[(1, 1), (2, 2)],
                c: &[(1, 1), (2, 2)],
                k: &[(1, 1), (2, 2)],
                f: &[(1, 1), (2, 1)],
                g: &[(1, 1), (2, 1)],
            },
        );
    }
}

/// A3, A4, A5: the quarter-car A (row 4) and B.
#[test]
fn qcm_state_space_misprints() {
    for s in SEEDS {
        let p = generic::qcm(&mut Rng::new(s), false);
        let pr = printed::qcm_state_space(&p);
        let d = p.state_space(false);
        check("QCM A", &pr.a, &d.a, &[(4, 1), (4, 4)]);
        check("QCM B", &pr.b, &d.b, &[(4, 1)]);
    }
}

// ---------------------------------------------------------------- bicycle car

/// B1-B4: 3.13.
#[test]
fn bcm_eq_3_13_misprints() {
    for s in SEEDS {
        let p = generic::bcm(&mut Rng::new(s));
        check_mats(
            "3.13",
            &printed::bcm_3_13(&p),
            &p.matrices(),
            &Diff {
                c: &[(1, 2), (4, 2), (4, 3), (4, 4)],
                k: &[(3, 3)],
                ..NONE
            },
        );
    }
}

#[test]
fn bcm_energies_3_14_3_16_are_correct() {
    for s in SEEDS {
        let p = generic::bcm(&mut Rng::new(s));
        check_mats(
            "3.14-3.16",
            &printed::bcm_3_14_3_16(&p),
            &p.matrices(),
            &NONE,
        );
    }
}

/// B6-B8: 3.19-3.20 (theta for theta', and the sign of a1 in the front-wheel equation).
#[test]
fn bcm_eq_3_18_3_20_misprints() {
    for s in SEEDS {
        let p = generic::bcm(&mut Rng::new(s));
        check_mats(
            "3.18-3.20",
            &printed::bcm_3_18_3_20(&p),
            &p.matrices(),
            &Diff {
                c: &[(2, 2), (3, 2), (4, 2)],
                k: &[(2, 2), (3, 2), (4, 2)],
                ..NONE
            },
        );
    }
}

/// B11-B17, B19: the bicycle-car A and B.
#[test]
fn bcm_state_space_misprints() {
    for s in SEEDS {
        let p = generic::bcm(&mut Rng::new(s));
        let pr = printed::bcm_state_space(&p);
        let d = p.state_space();
        check(
            "BCM A",
            &pr.a,
            &d.a,
            &[(5, 5), (6, 1), (6, 5), (6, 6), (7, 3), (8, 4), (8, 8)],
        );
        check("BCM B", &pr.b, &d.b, &[(7, 1), (8, 2)]);
    }
}

// ---------------------------------------------------------------- half car

/// C4: 3.31 against the simple-bar model it actually is.
#[test]
fn hcm_eq_3_31_misprints() {
    for s in SEEDS {
        let p = generic::hcm(&mut Rng::new(s), Bar::Simple);
        check_mats(
            "3.31",
            &printed::hcm_3_31(&p),
            &p.matrices(),
            &Diff {
                k: &[(2, 1)],
                ..NONE
            },
        );
    }
}

/// C5: 3.31 is the simple-bar model (3.25), not the better one (3.26) introduced just
/// before it: against `hcm.sprung` it also misses every bar term.
#[test]
fn hcm_eq_3_31_lacks_the_better_bar_terms() {
    for s in SEEDS {
        let p = generic::hcm(&mut Rng::new(s), Bar::Better);
        check_mats(
            "3.31 vs better bar",
            &printed::hcm_3_31(&p),
            &p.matrices(),
            &Diff {
                k: &[
                    (2, 1),
                    (2, 3),
                    (2, 4),
                    (3, 2),
                    (3, 3),
                    (3, 4),
                    (4, 2),
                    (4, 3),
                    (4, 4),
                ],
                ..NONE
            },
        );
    }
}

/// C1: 3.24 (sign of b2 in the stiffness bracket).
#[test]
fn hcm_eq_3_21_3_24_misprints() {
    for s in SEEDS {
        let p = generic::hcm(&mut Rng::new(s), Bar::Simple);
        check_mats(
            "3.21-3.24",
            &printed::hcm_3_21_3_24(&p),
            &p.matrices(),
            &Diff {
                k: &[(4, 2)],
                ..NONE
            },
        );
    }
}

/// C2: 3.28-3.29 use the opposite roll sign from 3.21-3.24.
#[test]
fn hcm_energies_3_27_3_29_misprints() {
    const ROLL: Entries = &[(1, 2), (2, 1), (2, 3), (2, 4), (3, 2), (4, 2)];
    for s in SEEDS {
        let p = generic::hcm(&mut Rng::new(s), Bar::Simple);
        check_mats(
            "3.27-3.29",
            &printed::hcm_3_27_3_29(&p),
            &p.matrices(),
            &Diff {
                c: ROLL,
                k: ROLL,
                ..NONE
            },
        );
    }
}

// ---------------------------------------------------------------- full car

/// F1-F8, F11-F18: 3.44 and its c_ij, k_ij.
#[test]
fn fcm_eq_3_44_misprints() {
    for s in SEEDS {
        let p = generic::fcm(&mut Rng::new(s), FcmVariant::FrontBar);
        check_mats(
            "3.44",
            &printed::fcm_3_44(&p),
            &p.matrices(),
            &Diff {
                c: &[
                    (1, 1),
                    (1, 2),
                    (2, 1),
                    (2, 2),
                    (2, 3),
                    (2, 5),
                    (2, 6),
                    (2, 7),
                    (3, 2),
                    (3, 3),
                    (3, 6),
                    (3, 7),
                    (5, 2),
                    (6, 2),
                    (6, 3),
                    (7, 2),
                    (7, 3),
                ],
                k: &[
                    (1, 2),
                    (2, 1),
                    (2, 2),
                    (2, 3),
                    (2, 6),
                    (2, 7),
                    (3, 2),
                    (3, 4),
                    (3, 6),
                    (3, 7),
                    (4, 5),
                    (5, 4),
                    (7, 2),
                ],
                ..NONE
            },
        );
    }
}

/// E2, E3: 3.43, V and D.
#[test]
fn fcm_energies_3_42_3_43_misprints() {
    for s in SEEDS {
        let p = generic::fcm(&mut Rng::new(s), FcmVariant::FrontBar);
        check_mats(
            "3.42-3.43",
            &printed::fcm_3_42_3_43(&p),
            &p.matrices(),
            &Diff {
                c: &[
                    (1, 2),
                    (2, 1),
                    (2, 3),
                    (2, 6),
                    (2, 7),
                    (3, 2),
                    (6, 2),
                    (7, 2),
                ],
                k: &[
                    (1, 2),
                    (1, 3),
                    (2, 1),
                    (2, 3),
                    (2, 6),
                    (2, 7),
                    (3, 1),
                    (3, 2),
                    (3, 6),
                    (6, 2),
                    (6, 3),
                    (7, 2),
                ],
                ..NONE
            },
        );
    }
}

/// D1-D9: 3.32-3.38 as rows of coefficients.
#[test]
fn fcm_eq_3_32_3_38_misprints() {
    for s in SEEDS {
        let p = generic::fcm(&mut Rng::new(s), FcmVariant::FrontBar);
        check_mats(
            "3.32-3.38",
            &printed::fcm_3_32_3_38(&p),
            &p.matrices(),
            &Diff {
                c: &[
                    (1, 2),
                    (2, 1),
                    (2, 2),
                    (2, 3),
                    (2, 6),
                    (2, 7),
                    (3, 1),
                    (3, 2),
                    (3, 3),
                    (3, 4),
                    (4, 2),
                    (5, 2),
                    (6, 2),
                    (7, 2),
                ],
                k: &[
                    (1, 1),
                    (1, 2),
                    (1, 3),
                    (1, 7),
                    (2, 1),
                    (2, 2),
                    (2, 3),
                    (2, 4),
                    (2, 5),
                    (2, 6),
                    (2, 7),
                    (3, 1),
                    (3, 2),
                    (3, 3),
                    (3, 4),
                    (3, 6),
                    (4, 2),
                    (5, 2),
                    (6, 2),
                    (7, 2),
                ],
                ..NONE
            },
        );
    }
}

/// E1: the rear bar of eq. 3.40, `phi - (x4 - x3)/omega_r`, against the project's
/// `phi - (x3 - x4)/w` (x3 rear-left): the bar's stiffness contribution `kRr h h^T`
/// differs exactly in the roll-wheel couplings.
#[test]
fn fcm_eq_3_40_rear_bar_misprint() {
    for s in SEEDS {
        let p = generic::fcm(&mut Rng::new(s), FcmVariant::TwoBars);
        let w = p.b1 + p.b2;
        let h = DMatrix::from_row_slice(7, 1, &printed::fcm_3_40_rear_bar(w));
        let printed_bar = (&h * h.transpose()) * p.krr;
        let without = verify::Fcm { krr: 0.0, ..p };
        let derived_bar = p.matrices().k - without.matrices().k;
        check(
            "3.40 rear bar",
            &printed_bar,
            &derived_bar,
            &[(2, 6), (2, 7), (6, 2), (7, 2)],
        );
    }
}

/// B5: "in a simpler model we may assume k_t1 = 2": read literally (2 N/m), the front
/// wheel of the bicycle car would sink by hundreds of metres under gravity; the intended
/// `k_t1 = k_t2` gives centimetres.
#[test]
fn bcm_kt1_equals_2_is_a_misprint_for_kt1_equals_kt2() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/bcm.sprung");
    let sink = |kt1: f64| {
        let ev = sprung_derivation::evaluate_file(
            std::path::Path::new(file),
            &[("kt1".into(), kt1), ("kt2".into(), 200000.0)],
        )
        .unwrap();
        let v = &ev.numeric.values;
        let load = nalgebra::DVector::from_iterator(
            4,
            ev.derivation.gravity.iter().map(|e| e.eval(v) * 9.80665),
        );
        ev.numeric.k.clone().lu().solve(&load).unwrap()[2]
    };
    assert!(sink(2.0) < -100.0, "kt1 = 2 N/m: {}", sink(2.0));
    let intended = sink(200000.0);
    assert!((-0.1..0.0).contains(&intended), "kt1 = kt2: {intended}");
}

/// A6: the quarter-car output matrix printed after 3.12 is right (states, then the
/// suspension travel `x_s - x_u`, the same row as `qcm.sprung`'s `travel`), but `D = [0]`
/// must be the 5 x 1 zero matrix.
#[test]
fn qcm_output_matrix_is_correct() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/qcm.sprung");
    let ev = sprung_derivation::evaluate_file(std::path::Path::new(file), &[]).unwrap();
    let travel = ev
        .derivation
        .outputs
        .iter()
        .position(|o| o == "travel")
        .unwrap();
    let printed_row5 = DMatrix::from_row_slice(1, 4, &[1.0, -1.0, 0.0, 0.0]);
    check(
        "QCM C row 5",
        &printed_row5,
        &ev.numeric.cy.rows(travel, 1).into_owned(),
        &[],
    );
    assert_eq!(ev.numeric.dy.rows(travel, 1).amax(), 0.0);
    assert_eq!(ev.numeric.dy.ncols(), 1);
}

/// G1-G4: eq. 4.2, the cosine bump, against the corrected harmonic bump.
#[test]
fn road_eq_4_2_cosine_bump_misprints() {
    use verify::roads::{cosine_bump, cosine_bump_printed, rectangular_cleat};
    let (h, l) = (0.1, 3.7);
    // 4.1 is right: height H on the open interval, zero outside.
    assert_eq!(rectangular_cleat(1.0, h, l), h);
    assert_eq!(rectangular_cleat(-0.1, h, l), 0.0);
    assert_eq!(rectangular_cleat(l + 0.1, h, l), 0.0);
    // The corrected bump is continuous at both ends and peaks at H at L/2.
    assert!(cosine_bump(1e-9, h, l).abs() < 1e-12);
    assert!(cosine_bump(l - 1e-9, h, l).abs() < 1e-12);
    assert!((cosine_bump(l / 2.0, h, l) - h).abs() < 1e-15);
    // Printed: no H anywhere; with a = 1 the peak is 2 whatever the bump's height.
    let peak = (0..=1000)
        .map(|i| cosine_bump_printed(l / 2.0, i as f64 / 4000.0, 1.0, l))
        .fold(0.0, f64::max);
    assert!((peak - 2.0).abs() < 1e-12);
    // Printed: written in t, so at one place x it still varies with time.
    let x = l / 3.0;
    assert!(
        (cosine_bump_printed(x, 0.0, 1.0, l) - cosine_bump_printed(x, 0.125, 1.0, l)).abs() > 1.0
    );
    // Printed: for a != 1 it jumps by 1 - a at the entry x = 0+.
    assert!((cosine_bump_printed(1e-9, 0.0, 0.5, l) - 0.5).abs() < 1e-12);
    // Printed: 8 pi is a fixed frequency; in distance it matches the corrected shape only
    // for one speed, v = 4 L (so that 8 pi t = 2 pi x / L), and only with a = 1, H = 2.
    let v = 4.0 * l;
    for i in 1..100 {
        let x = l * i as f64 / 100.0;
        let t = x / v;
        assert!((cosine_bump_printed(x, t, 1.0, l) - cosine_bump(x, 2.0, l)).abs() < 1e-12);
    }
    let v = 6.94;
    let x = l / 2.0;
    assert!((cosine_bump_printed(x, x / v, 1.0, l) - cosine_bump(x, 2.0, l)).abs() > 0.1);
}

/// F1, F2, F9, F11-F13: the `c_ij` and `k_ij` formulas printed under eq. 3.44, each against the derived entry
/// (independently of where the printed matrix places them): `c_11` is undefined,
/// `c_12`, `c_23`, `k_12`, `k_23` have the rear roll signs reversed, `k_22` has `k_r` for
/// `k_R`; the others are right.
#[test]
fn fcm_eq_3_44_cij_kij_formulas() {
    for s in SEEDS {
        let p = generic::fcm(&mut Rng::new(s), FcmVariant::FrontBar);
        let d = p.matrices();
        let c = printed::fcm_3_44_cij(&p);
        let k = printed::fcm_3_44_kij(&p);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (a.abs() + b.abs());
        let cs = [
            ("c11", c.c11, d.c[(0, 0)], false),
            ("c12", c.c12, d.c[(0, 1)], false),
            ("c13", c.c13, d.c[(0, 2)], true),
            ("c22", c.c22, d.c[(1, 1)], true),
            ("c23", c.c23, d.c[(1, 2)], false),
            ("c33", c.c33, d.c[(2, 2)], true),
            ("k11", k.k11, d.k[(0, 0)], true),
            ("k12", k.k12, d.k[(0, 1)], false),
            ("k13", k.k13, d.k[(0, 2)], true),
            ("k22", k.k22, d.k[(1, 1)], false),
            ("k23", k.k23, d.k[(1, 2)], false),
            ("k24", k.k24, d.k[(1, 3)], true),
            ("k25", k.k25, d.k[(1, 4)], true),
            ("k33", k.k33, d.k[(2, 2)], true),
            ("k44", k.k44, d.k[(3, 3)], true),
            ("k55", k.k55, d.k[(4, 4)], true),
        ];
        for (name, printed, derived, right) in cs {
            assert_eq!(
                close(printed, derived),
                right,
                "{name}: {printed} vs {derived}"
            );
        }
    }
}

/// The ISO 8608 table of section 4.3.2 (Figure 4.5) is right: `G_d(Omega_0)` at
/// `Omega_0 = 1 rad/m` follows from `G_d(n_0)` at `n_0 = 0.1 cycle/m` for `w = 2` as
/// `G_d(n_0) (n_0 / (Omega_0 / 2 pi))^2 / (2 pi)`, and rounds to the printed limits.
#[test]
fn iso_8608_table_is_correct() {
    let n_limits = [32.0, 128.0, 512.0, 2048.0, 8192.0, 32768.0, 131072.0];
    let omega_limits = [2.0, 8.0, 32.0, 128.0, 512.0, 2048.0, 8192.0];
    let tau = 2.0 * std::f64::consts::PI;
    for (n, o) in n_limits.iter().zip(omega_limits) {
        let g = n * (0.1 / (1.0 / tau)).powi(2) / tau;
        assert!((g - o).abs() / o < 0.01, "{n} -> {g}, printed {o}");
    }
}

/// D1-D9: attribution of every differing entry of 3.32-3.38 to its misprint: with *all* the
/// listed corrections applied the printed equations equal the derived ones (the list is
/// complete), and with all but one applied they differ exactly at that misprint's entries.
#[test]
fn fcm_eq_3_32_3_38_each_misprint_accounts_for_its_entries() {
    use printed::FcmEomFix as F;
    let all = [
        F::PhiDot,
        F::Kr332,
        F::RearRoll,
        F::Kf333,
        F::Kr333,
        F::Bar333,
        F::Cf334,
        F::Kf334,
        F::Kr334,
    ];
    let cells: [(F, Entries, Entries); 9] = [
        (
            F::PhiDot,
            &[(1, 2), (2, 2), (3, 2), (4, 2), (5, 2)],
            &[(1, 2), (2, 2), (3, 2), (4, 2), (5, 2)],
        ),
        (F::Kr332, &[], &[(1, 1), (1, 2), (1, 3), (1, 7)]),
        (
            F::RearRoll,
            &[
                (1, 2),
                (2, 1),
                (2, 3),
                (2, 6),
                (2, 7),
                (3, 2),
                (6, 2),
                (7, 2),
            ],
            &[
                (1, 2),
                (2, 1),
                (2, 3),
                (2, 6),
                (2, 7),
                (3, 2),
                (6, 2),
                (7, 2),
            ],
        ),
        (F::Kf333, &[], &[(2, 1), (2, 2), (2, 3), (2, 4)]),
        (F::Kr333, &[], &[(2, 1), (2, 2), (2, 3), (2, 6)]),
        (F::Bar333, &[], &[(2, 2), (2, 4), (2, 5)]),
        (F::Cf334, &[(3, 1), (3, 2), (3, 3), (3, 4)], &[]),
        (F::Kf334, &[], &[(3, 1), (3, 2), (3, 3), (3, 4)]),
        (F::Kr334, &[], &[(3, 1), (3, 2), (3, 3), (3, 6)]),
    ];
    for s in SEEDS {
        let p = generic::fcm(&mut Rng::new(s), FcmVariant::FrontBar);
        let d = p.matrices();
        check_mats(
            "3.32-3.38 all corrected",
            &printed::fcm_3_32_3_38_with(&p, &all),
            &d,
            &NONE,
        );
        for (fix, c, k) in &cells {
            let others: Vec<F> = all.iter().copied().filter(|f| f != fix).collect();
            check_mats(
                &format!("3.32-3.38 with only {fix:?} left"),
                &printed::fcm_3_32_3_38_with(&p, &others),
                &d,
                &Diff { c, k, ..NONE },
            );
        }
    }
}

/// E5: the prose before eq. 3.39 says the anti-roll bar "provides us with a torque `-M_R`
/// proportional to the roll angle", while 3.39 itself defines `M_R = -k_R phi`. The bar's
/// moment on the body is `M_R` (restoring): from the bar's potential `1/2 k_R phi^2` the
/// generalised force on the roll is `-dV/dphi = -k_R phi = M_R`, a stiffness `+k_R` on the
/// roll diagonal. A torque `-M_R = +k_R phi` would push the body further over: a negative
/// stiffness `-k_R`, which for a stiff enough bar makes the car roll over by itself.
#[test]
fn fcm_prose_before_eq_3_39_bar_torque_sign_misprint() {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/hcm-simple-bar.sprung"
    );
    let k_at = |kr: f64| {
        let ev = sprung_derivation::evaluate_file(std::path::Path::new(file), &[("kR".into(), kr)])
            .unwrap();
        let phi = ev
            .derivation
            .coords
            .iter()
            .position(|c| c == "phi")
            .unwrap();
        ev.numeric.k[(phi, phi)]
    };
    let kr = 12345.0;
    let with = k_at(kr);
    let without = k_at(0.0);
    // The derived bar is M_R of eq. 3.39: +k_R on the roll diagonal, not the -k_R that a
    // torque -M_R would put there.
    assert!(
        (with - without - kr).abs() < 1e-9 * kr,
        "{with} - {without}"
    );
    assert!((with - without + kr).abs() > kr, "the prose's sign");
    // With the prose's sign, a bar stiffer than the springs' own roll stiffness would leave
    // no roll stiffness at all: the derived roll stiffness stays the sum.
    let stiff = 2.0 * without;
    assert!(
        k_at(stiff) > without,
        "a bar of {stiff} N m/rad adds to the roll stiffness"
    );
}
