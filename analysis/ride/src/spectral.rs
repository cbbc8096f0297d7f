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

use crate::vehicle::Vehicle;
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
    ev: &Vehicle,
    probes: &[&Probe],
    road: &RandomRoad,
    freq_hz: &[f64],
) -> Result<Spectra, FreqError> {
    let nr = ev.roads.len();
    if nr == 0 {
        return Err(FreqError::new(format!(
            "model `{}` has no road input; expected at least one `road`",
            ev.name
        )));
    }
    let place = ev.placement();
    let ex: Vec<_> = ev
        .roads
        .iter()
        .map(|r| excitation(ev, &r.name))
        .collect::<Result<_, _>>()?;
    let ni = ev.b.ncols();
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
pub fn rms(ev: &Vehicle, probes: &[&Probe], road: &RandomRoad) -> Result<Vec<f64>, FreqError> {
    let g = grid(road, POINTS_PER_DECADE)?;
    let s = output_spectra(ev, probes, road, &g)?;
    Ok((0..probes.len()).map(|i| s.rms(i, None)).collect())
}
