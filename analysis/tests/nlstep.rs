//! Step metrics of the nonlinear models from their simulation
//! (`sprung_ride::nlstep`), on the bundled models (moved here from the module's unit
//! tests, which must not read model files: the numeric crates know no `codegen`).

use sprung_analysis::lti::Lti;
use sprung_analysis::nlstep::step_metrics;
use sprung_analysis::nonlinear::Plant;
use sprung_analysis::stepinfo::{self, StepOptions};
use sprung_analysis::{FromEvaluated, PlantFromEvaluated};

fn plant(file: &str) -> (Lti, Plant) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../models")
        .join(file);
    let ev = sprung_derivation::evaluate_file(&path, &[]).unwrap();
    let lti = Lti::from_evaluated(&ev);
    let p = Plant::from_evaluated(&ev, &lti).unwrap();
    (lti, p)
}

#[test]
fn on_a_linear_model_the_sampled_metrics_equal_the_exact_ones() {
    let (lti, p) = plant("qcm.sprung");
    let o = StepOptions {
        amplitude: 0.1,
        ..Default::default()
    };
    for out in ["xs", "xu", "travel"] {
        let k = lti.output_index(out).unwrap();
        let exact = stepinfo::stepinfo(&lti, 0, k, &o).unwrap();
        let sampled = step_metrics(&p, &lti, 0, k, &o).unwrap();
        let close = |a: Option<f64>, b: Option<f64>, tol: f64| match (a, b) {
            (Some(a), Some(b)) => (a - b).abs() <= tol * a.abs().max(1e-3),
            (None, None) => true,
            _ => false,
        };
        assert!(
            close(sampled.rise_time, exact.rise_time, 1e-3),
            "{out} rise"
        );
        assert!(
            close(sampled.settling_time, exact.settling_time, 1e-3),
            "{out} settling"
        );
        assert!(
            close(sampled.overshoot, exact.overshoot, 1e-3),
            "{out} overshoot"
        );
        assert!(
            (sampled.peak - exact.peak).abs() <= 1e-5 * exact.peak,
            "{out} peak"
        );
        assert!(
            (sampled.steady_state - exact.steady_state).abs() <= 1e-4 * exact.peak,
            "{out} final"
        );
    }
}

#[test]
fn the_bump_stop_cuts_the_nonlinear_overshoot() {
    // A 0.1 m step up: the wheel compresses the suspension past the bump stop's gap,
    // so the nonlinear travel undershoots less than its linearisation's.
    let (lti, p) = plant("qcm-nonlinear.sprung");
    let o = StepOptions {
        amplitude: 0.1,
        ..Default::default()
    };
    let k = lti.output_index("travel").unwrap();
    let lin = stepinfo::stepinfo(&lti, 0, k, &o).unwrap();
    let nl = step_metrics(&p, &lti, 0, k, &o).unwrap();
    assert!(nl.peak < lin.peak, "{} vs {}", nl.peak, lin.peak);
    // The reference's travel minimum on this step is -0.10621 m (0.1 m at t = 0 here).
    assert!((nl.peak - 0.10621).abs() < 2e-4, "{}", nl.peak);
    assert!(nl.notes.iter().any(|(k, _)| k == "method"));
}
