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

/// E3: 3.12 is right in its own order `[xu, xs]`, but that order contradicts 3.9 and the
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

/// E4, E5, E6: the quarter-car A (row 4) and B.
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

/// E8-E11: 3.13.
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

/// E13-E15: 3.19-3.20 (theta for theta', and the sign of a1 in the front-wheel equation).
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

/// E17-E23: the bicycle-car A and B.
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

/// E27: 3.31 against the simple-bar model it actually is.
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

/// E28: 3.31 is the simple-bar model (3.25), not the better one (3.26) introduced just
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

/// E24: 3.24 (sign of b2 in the stiffness bracket).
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

/// E25: 3.28-3.29 use the opposite roll sign from 3.21-3.24.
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

/// E40-E57: 3.44 and its c_ij, k_ij.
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

/// E36-E38: 3.43, V and D.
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

/// E29-E35: 3.32-3.38 as rows of coefficients.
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
