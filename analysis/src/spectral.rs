//! Random-road response in the frequency domain: output PSDs and r.m.s. values at a
//! speed on an ISO 8608 road, without any time simulation.
//!
//! A road of one-sided spatial displacement PSD `Gd(n)` (m^3, `n` in cycle/m) driven at
//! speed `v` has the temporal PSD `G(f) = Gd(f/v) / v` (m^2/Hz). The road inputs of a
//! model form a vector `u` with the cross-spectral density matrix
//!
//! ```text
//! S_u[r, s](f) = G(f) c_rs(n) exp(-j w (d_r - d_s) / v),   n = f / v,
//! ```
//!
//! where `d_r` is how far input `r` sits behind the front-most one (the wheelbase delay,
//! [`crate::road::Placement`]) and `c_rs` the *amplitude* coherence of their tracks: `1`
//! on the same track, and between the left and right tracks `1` for
//! [`Tracks::Identical`], `0` for [`Tracks::Independent`], and `sqrt(g(n))` with
//! `g(n) = nc^2 / (nc^2 + n^2)` for [`Tracks::Coherent`], exactly the construction of
//! [`crate::road`] (each right-track harmonic is `sqrt(g)` times the left one plus
//! `sqrt(1 - g)` times an independent one). A spec on one track only (`track=left`)
//! zeroes the other track.
//!
//! The output PSD is `S_y(f) = h(f) S_u(f) h(f)^H` with `h` the row of frequency
//! responses of the output to each road input ([`crate::frf`], road velocities folded
//! in), and its mean square `int S_y df` over the band of the road, `v nmin .. v nmax`
//! (the same band the harmonic generator uses, so that the two methods describe the same
//! road), by the trapezoidal rule on a log-spaced grid. A frequency weighting
//! (ISO 2631 `Wk`, [`crate::comfort`]) multiplies `S_y` by `|W(f)|^2`.

use std::f64::consts::PI;

use codegen::Evaluated;
use nalgebra::DMatrix;

use crate::frf::{excitation, responses, FreqError, Probe, C64};
use crate::road::{Placement, RoadSpec, Shape, Side, Tracks, N0};

/// A stationary random road as the frequency domain sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomRoad {
    /// `Gd(n0)`, m^3, at `n0` = [`N0`] = 0.1 cycle/m.
    pub gd0: f64,
    /// Waviness `w` of `Gd(n) = Gd(n0) (n/n0)^-w` (2 for ISO 8608).
    pub waviness: f64,
    /// Band of spatial frequencies, cycle/m.
    pub nmin: f64,
    /// Upper end of the band, cycle/m.
    pub nmax: f64,
    /// Coherence corner of [`Tracks::Coherent`], cycle/m.
    pub nc: f64,
    /// How the left and right tracks relate.
    pub tracks: Tracks,
    /// Which tracks carry the profile.
    pub side: Side,
    /// Vehicle speed, m/s.
    pub speed: f64,
}

impl RandomRoad {
    /// From an `iso8608:...` spec at a speed.
    ///
    /// # Errors
    /// A spec that is not a random road, or a speed that is not positive and finite.
    pub fn from_spec(spec: &RoadSpec, speed: f64, tracks: Tracks) -> Result<Self, FreqError> {
        let Shape::Iso(iso) = &spec.shape else {
            return Err(FreqError::new(format!(
                "road `{}`: expected a random road (iso8608:A..H) for a spectral analysis",
                spec.text
            )));
        };
        if !(speed > 0.0 && speed.is_finite()) {
            return Err(FreqError::new(format!(
                "--speed {speed}: expected a positive speed (m/s)"
            )));
        }
        Ok(RandomRoad {
            gd0: iso.gd0(),
            waviness: 2.0,
            nmin: iso.nmin,
            nmax: iso.nmax,
            nc: iso.nc,
            tracks,
            side: spec.side,
            speed,
        })
    }

    /// The spatial PSD `Gd(n)`, m^3.
    pub fn gd(&self, n: f64) -> f64 {
        self.gd0 * (n / N0).powf(-self.waviness)
    }

    /// The temporal PSD of one track, `G(f) = Gd(f/v)/v`, m^2/Hz.
    pub fn temporal_psd(&self, f: f64) -> f64 {
        self.gd(f / self.speed) / self.speed
    }

    /// Amplitude coherence of the left and right tracks at `n` cycle/m.
    pub fn track_coherence(&self, n: f64) -> f64 {
        match self.tracks {
            Tracks::Identical => 1.0,
            Tracks::Independent => 0.0,
            Tracks::Coherent => {
                let nc2 = self.nc * self.nc;
                (nc2 / (nc2 + n * n)).sqrt()
            }
        }
    }

    /// The band of temporal frequencies, Hz.
    pub fn band_hz(&self) -> (f64, f64) {
        (self.nmin * self.speed, self.nmax * self.speed)
    }

    /// The cross-spectral density matrix of the road inputs at `f` Hz (module docs),
    /// m^2/Hz.
    pub fn input_csd(&self, place: &Placement, f: f64) -> DMatrix<C64> {
        let nr = place.delay.len();
        let g = self.temporal_psd(f);
        let coh = self.track_coherence(f / self.speed);
        let w = 2.0 * PI * f;
        let on = |right: bool| match self.side {
            Side::Both => 1.0,
            Side::Left => f64::from(u8::from(!right)),
            Side::Right => f64::from(u8::from(right)),
        };
        DMatrix::from_fn(nr, nr, |r, s| {
            let c = if place.right[r] == place.right[s] {
                1.0
            } else {
                coh
            };
            let a = g * c * on(place.right[r]) * on(place.right[s]);
            C64::from_polar(a, -w * (place.delay[r] - place.delay[s]) / self.speed)
        })
    }
}

/// PSDs of several outputs on a frequency grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Spectra {
    /// Frequencies, Hz.
    pub freq_hz: Vec<f64>,
    /// Output names.
    pub names: Vec<String>,
    /// Output units.
    pub units: Vec<String>,
    /// One-sided PSD of each output at each frequency, unit^2/Hz (`psd[output][k]`).
    pub psd: Vec<Vec<f64>>,
}

impl Spectra {
    /// Mean square of output `i` over the grid (trapezoidal rule), optionally weighted
    /// by `|W(f)|^2`.
    pub fn mean_square(&self, i: usize, weight: Option<&dyn Fn(f64) -> f64>) -> f64 {
        let f = &self.freq_hz;
        let p = &self.psd[i];
        let wt = |k: usize| weight.map_or(1.0, |w| w(f[k]).powi(2));
        (1..f.len())
            .map(|k| 0.5 * (p[k] * wt(k) + p[k - 1] * wt(k - 1)) * (f[k] - f[k - 1]))
            .sum()
    }

    /// R.m.s. of output `i` (see [`Spectra::mean_square`]).
    pub fn rms(&self, i: usize, weight: Option<&dyn Fn(f64) -> f64>) -> f64 {
        self.mean_square(i, weight).max(0.0).sqrt()
    }
}

/// Default number of grid points per decade of the integration grid.
pub const POINTS_PER_DECADE: usize = 800;

/// The log-spaced integration grid over the band of `road`, `per_decade` points per
/// decade (at least 50 in all).
///
/// # Errors
/// A band that is empty or not positive.
pub fn grid(road: &RandomRoad, per_decade: usize) -> Result<Vec<f64>, FreqError> {
    let (a, b) = road.band_hz();
    if !(a > 0.0 && b > a && b.is_finite()) {
        return Err(FreqError::new(format!(
            "road band {}..{} cycle/m: expected 0 < nmin < nmax",
            road.nmin, road.nmax
        )));
    }
    let decades = (b / a).log10();
    let n = ((decades * per_decade as f64).ceil() as usize).max(50);
    crate::frf::log_grid(a, b, n)
}

/// Output PSDs of `probes` at speed on a random road, on the grid `freq_hz`.
///
/// # Errors
/// A model without road inputs, or a singular `jw I - A` on the grid.
pub fn output_spectra(
    ev: &Evaluated,
    probes: &[&Probe],
    road: &RandomRoad,
    freq_hz: &[f64],
) -> Result<Spectra, FreqError> {
    let nr = ev.model.roads.len();
    if nr == 0 {
        return Err(FreqError::new(format!(
            "model `{}` has no road input; expected at least one `road`",
            ev.model.name
        )));
    }
    let place = Placement::of(&ev.model, &ev.numeric.values);
    let ex: Vec<_> = ev
        .model
        .roads
        .iter()
        .map(|r| excitation(ev, &r.name))
        .collect::<Result<_, _>>()?;
    let ni = ev.numeric.b.ncols();
    let mut psd = vec![Vec::with_capacity(freq_hz.len()); probes.len()];
    for &f in freq_hz {
        let w = 2.0 * PI * f;
        let mut u = DMatrix::from_element(ni, nr, C64::new(0.0, 0.0));
        for (r, e) in ex.iter().enumerate() {
            u.set_column(r, &e.vector(ni, w));
        }
        let h = responses(ev, probes, &u, w)?;
        let s = road.input_csd(&place, f);
        for (p, out) in psd.iter_mut().enumerate() {
            let row = h.row(p);
            let mut acc = C64::new(0.0, 0.0);
            for r in 0..nr {
                for q in 0..nr {
                    acc += row[r] * s[(r, q)] * row[q].conj();
                }
            }
            out.push(acc.re.max(0.0));
        }
    }
    Ok(Spectra {
        freq_hz: freq_hz.to_vec(),
        names: probes.iter().map(|p| p.name.clone()).collect(),
        units: probes.iter().map(|p| p.unit.clone()).collect(),
        psd,
    })
}

/// R.m.s. of each probe at speed on a random road, on the default grid.
///
/// # Errors
/// See [`output_spectra`].
pub fn rms(ev: &Evaluated, probes: &[&Probe], road: &RandomRoad) -> Result<Vec<f64>, FreqError> {
    let g = grid(road, POINTS_PER_DECADE)?;
    let s = output_spectra(ev, probes, road, &g)?;
    Ok((0..probes.len()).map(|i| s.rms(i, None)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frf::probe;
    use crate::lti::Lti;
    use crate::road::{parse, Realise};
    use crate::sim::{simulate, Grid, Method};

    fn eval(name: &str) -> Evaluated {
        let path = format!("{}/../models/{name}.sprung", env!("CARGO_MANIFEST_DIR"));
        codegen::evaluate_file(std::path::Path::new(&path), &[]).expect("model evaluates")
    }

    /// Time-domain r.m.s. of `outputs` over exactly one period of a generated ISO road
    /// (the harmonics repeat after `length`), after `skip` seconds of transient, with the
    /// other helper's road generator and simulator (exact first-order hold).
    fn time_rms(
        ev: &Evaluated,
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
        let place = Placement::of(&ev.model, &ev.numeric.values);
        let nr = ev.model.roads.len();
        let lti = Lti::from_evaluated(ev);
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

    fn spectral_rms(
        ev: &Evaluated,
        spec: &str,
        speed: f64,
        tracks: Tracks,
        outs: &[&str],
    ) -> Vec<f64> {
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
        // The pitch of a bicycle car depends on the phase between front and rear inputs:
        // with the delay it is excited, without it (zero wheelbase) much less.
        let ev = eval("bcm");
        let spec = "iso8608:B,nmax=1,length=300";
        let outs = ["pitch_acc", "body_acc", "travel_r"];
        let s = spectral_rms(&ev, spec, 15.0, Tracks::Identical, &outs);
        let t = time_rms(&ev, spec, 15.0, Tracks::Identical, &outs, 0.004, 5.0);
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
        assert!(
            RandomRoad::from_spec(&parse("step:0.1").unwrap(), 20.0, Tracks::Identical).is_err()
        );
    }
}
