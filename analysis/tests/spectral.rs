//! Tests of `sprung_ride::spectral` on the bundled models (they read model files, which the numeric
//! crates cannot: `sprung-lti` and `sprung-ride` do not depend on the language).

use nalgebra::Complex as C64;
use sprung_analysis::frf::probe;
use sprung_analysis::frf::Probe;
use sprung_analysis::road::{parse, Realise};
use sprung_analysis::road::{Shape, Tracks};
use sprung_analysis::sim::{simulate, Grid, Method};
use sprung_analysis::spectral::*;
use sprung_analysis::{vehicle::Vehicle, FromEvaluated};
use std::f64::consts::PI;

fn eval(name: &str) -> Vehicle {
    let path = format!("{}/../models/{name}.sprung", env!("CARGO_MANIFEST_DIR"));
    Vehicle::from_evaluated(
        &sprung_derivation::evaluate_file(std::path::Path::new(&path), &[])
            .expect("model evaluates"),
    )
}

/// Time-domain r.m.s. of `outputs` over exactly one period of a generated ISO road
/// (the harmonics repeat after `length`), after `skip` seconds of transient, with the
/// other helper's road generator and simulator (exact first-order hold).
fn time_rms(
    ev: &Vehicle,
    spec: &str,
    speed: f64,
    tracks: Tracks,
    outputs: &[&str],
    dt: f64,
    skip: f64,
) -> Vec<f64> {
    let spec = parse(spec).unwrap();
    let Shape::Iso(iso) = &spec.shape else {
        panic!("iso spec")
    };
    let length = iso.length;
    let tp = spec
        .realise(&Realise {
            seed: 7,
            tracks,
            dx: speed * dt,
            length,
        })
        .unwrap();
    let place = ev.placement();
    let nr = ev.roads.len();
    let lti = ev.lti.clone();
    let idx: Vec<usize> = outputs
        .iter()
        .map(|o| lti.output_index(o).unwrap())
        .collect();
    let period = length / speed;
    let u = |t: f64, val: &mut [f64], rate: &mut [f64]| {
        val.iter_mut().for_each(|x| *x = 0.0);
        rate.iter_mut().for_each(|x| *x = 0.0);
        // Start one period in, so that the fade-in of the generator is behind us and
        // the road is exactly periodic from t = 0.
        place.at(&tp, speed, t + period, &mut val[..nr], &mut rate[..nr]);
    };
    let grid = Grid {
        dt,
        duration: skip + period,
        method: Method::Foh,
    };
    let r = simulate(&lti, &u, &idx, &grid).unwrap();
    let k0 = (skip / dt).round() as usize;
    r.y.iter()
        .map(|c| {
            let tail = &c[k0..c.len() - 1];
            (tail.iter().map(|v| v * v).sum::<f64>() / tail.len() as f64).sqrt()
        })
        .collect()
}

fn spectral_rms(ev: &Vehicle, spec: &str, speed: f64, tracks: Tracks, outs: &[&str]) -> Vec<f64> {
    let road = RandomRoad::from_spec(&parse(spec).unwrap(), speed, tracks).unwrap();
    let probes: Vec<Probe> = outs.iter().map(|o| probe(ev, o).unwrap()).collect();
    let refs: Vec<&Probe> = probes.iter().collect();
    rms(ev, &refs, &road).unwrap()
}

fn agree(a: &[f64], b: &[f64], tol: f64, what: &str) {
    for (x, y) in a.iter().zip(b) {
        let e = (x / y - 1.0).abs();
        eprintln!("{what}: spectral {x:.6e}, time {y:.6e}, {:.3} %", 100.0 * e);
        assert!(
            e < tol,
            "{what}: spectral {x} vs time {y} ({:.2} %)",
            100.0 * e
        );
    }
}

#[test]
fn quarter_car_spectral_rms_matches_a_time_simulation() {
    let ev = eval("qcm");
    let spec = "iso8608:C,nmax=1,length=400";
    let outs = ["body_acc", "travel", "tyre_force"];
    let s = spectral_rms(&ev, spec, 20.0, Tracks::Identical, &outs);
    let t = time_rms(&ev, spec, 20.0, Tracks::Identical, &outs, 0.004, 5.0);
    agree(&s, &t, 0.01, "qcm");
}

#[test]
fn wheelbase_delay_enters_the_cross_spectra() {
    // The rear wheel of a bicycle car meets the front wheel's road `L / V` later, so the
    // cross-spectrum of rear and front inputs is G e^(-j w L / V), and an output's PSD
    // is G |H_front + H_rear e^(-j w L / V)|^2 where the same car with no wheelbase
    // (both contacts at the front's x, the dynamics unchanged) has G |H_front + H_rear|^2.
    // The responses H come from `frf`, one input at a time, not from the spectra's code.
    let ev = eval("bcm");
    let spec = "iso8608:B,nmax=1,length=300";
    let v = 15.0;
    let road = RandomRoad::from_spec(&parse(spec).unwrap(), v, Tracks::Identical).unwrap();
    let place = ev.placement();
    let wheelbase = ev.roads[0].x - ev.roads[1].x;
    assert!(wheelbase > 2.0, "{wheelbase}");
    let mut flat = ev.clone();
    flat.roads[1].x = flat.roads[0].x;
    let flat_place = flat.placement();
    let freqs = sprung_analysis::frf::log_grid(0.3, 15.0, 40).unwrap();
    let wrap = |p: f64| (p + PI).rem_euclid(2.0 * PI) - PI;
    for &f in &freqs {
        let w = 2.0 * PI * f;
        let g = road.temporal_psd(f);
        let s = road.input_csd(&place, f);
        assert!((s[(1, 0)].norm() / g - 1.0).abs() < 1e-12, "{f} Hz");
        let dphase = wrap(s[(1, 0)].arg() - (-w * wheelbase / v));
        assert!(dphase.abs() < 1e-9, "{f} Hz: phase off by {dphase}");
        assert!((s[(0, 1)] - s[(1, 0)].conj()).norm() < 1e-12 * g);
        let s0 = road.input_csd(&flat_place, f);
        assert!((s0[(1, 0)] - C64::new(g, 0.0)).norm() < 1e-12 * g, "{f} Hz");
    }
    for out in ["pitch_acc", "body_acc"] {
        let p = probe(&ev, out).unwrap();
        let with = output_spectra(&ev, &[&p], &road, &freqs).unwrap();
        let without = output_spectra(&flat, &[&p], &road, &freqs).unwrap();
        let hf = sprung_analysis::frf::frf(&ev, "y1", out, &freqs).unwrap();
        let hr = sprung_analysis::frf::frf(&ev, "y2", out, &freqs).unwrap();
        let mut moved = 0;
        for (k, &f) in freqs.iter().enumerate() {
            let w = 2.0 * PI * f;
            let g = road.temporal_psd(f);
            let delayed = hf.h[k] + hr.h[k] * C64::from_polar(1.0, -w * wheelbase / v);
            let want = g * delayed.norm_sqr();
            let want0 = g * (hf.h[k] + hr.h[k]).norm_sqr();
            let (got, got0) = (with.psd[0][k], without.psd[0][k]);
            let scale = want.max(want0);
            assert!(
                (got - want).abs() <= 1e-9 * scale,
                "{out} {f} Hz: {got} vs {want}"
            );
            assert!(
                (got0 - want0).abs() <= 1e-9 * scale,
                "{out} {f} Hz: {got0} vs {want0}"
            );
            if (got - got0).abs() > 0.1 * scale {
                moved += 1;
            }
        }
        // The delay moves the spectrum at most frequencies, not at a few by rounding.
        assert!(
            moved > freqs.len() / 2,
            "{out}: {moved} of {} moved",
            freqs.len()
        );
    }
    // And the spectral r.m.s. with the delay is what a time simulation of the delayed
    // road gives.
    let outs = ["pitch_acc", "body_acc", "travel_r"];
    let s = spectral_rms(&ev, spec, v, Tracks::Identical, &outs);
    let t = time_rms(&ev, spec, v, Tracks::Identical, &outs, 0.004, 5.0);
    agree(&s, &t, 0.01, "bcm");
}

#[test]
fn track_coherence_enters_the_cross_spectra() {
    // Identical tracks give no roll at all; independent and coherent tracks do, the
    // coherent ones less (long waves shared by both tracks).
    let ev = eval("hcm");
    let spec = "iso8608:C,nmax=1.5,length=300";
    let outs = ["phi", "x"];
    let same = spectral_rms(&ev, spec, 20.0, Tracks::Identical, &outs);
    let ind = spectral_rms(&ev, spec, 20.0, Tracks::Independent, &outs);
    assert!(same[0] < 1e-6 * ind[0], "{same:?} {ind:?}");
    let coh = spectral_rms(&ev, spec, 20.0, Tracks::Coherent, &outs);
    assert!(coh[0] < ind[0] && coh[0] > 0.1 * ind[0], "{coh:?} {ind:?}");
    // Independent tracks: heave sees half the in-phase power of identical tracks
    // plus nothing from roll, i.e. its mean square halves for the symmetric car.
    assert!(
        (ind[1] / same[1] - 0.5f64.sqrt()).abs() < 0.01,
        "{ind:?} {same:?}"
    );
    // The coherent time simulation agrees within its statistical scatter: the
    // independent part of each right-track harmonic has a random phase, so one
    // realisation is checked with a wider tolerance than the identical-track cases.
    let t = time_rms(&ev, spec, 20.0, Tracks::Coherent, &outs, 0.004, 5.0);
    agree(&coh, &t, 0.08, "hcm coherent");
}

#[test]
fn psd_scales_with_the_class() {
    let ev = eval("qcm");
    let c = spectral_rms(&ev, "iso8608:C", 20.0, Tracks::Identical, &["body_acc"]);
    let d = spectral_rms(&ev, "iso8608:D", 20.0, Tracks::Identical, &["body_acc"]);
    // One class up quadruples Gd, doubling every r.m.s.
    assert!((d[0] / c[0] - 2.0).abs() < 1e-9);
    let road =
        RandomRoad::from_spec(&parse("iso8608:C").unwrap(), 20.0, Tracks::Identical).unwrap();
    // G(f) = Gd(n)/v at n = 0.1 cycle/m, f = 2 Hz.
    assert!((road.temporal_psd(2.0) - 256e-6 / 20.0).abs() < 1e-15);
    assert!(RandomRoad::from_spec(&parse("step:0.1").unwrap(), 20.0, Tracks::Identical).is_err());
}
