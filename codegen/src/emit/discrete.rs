//! The discrete models: the exact zero-order hold (`Model::discretize`), the RK4 step map
//! (`Model::rk4_discretize`), the zero-order hold with the road velocities eliminated
//! (`Model::discretize_held`, for models with tyre damping), the caller-provided
//! `Workspace` they run in, and the build-time `DISCRETE`, `PHI`, `GAMMA`.
//!
//! Stack: every discretisation works in the four `AUG x AUG` matrices of a `Workspace`
//! (`[[A, B], [0, 0]] dt` and three scratch matrices; the helpers write in place), so the
//! `_with` forms need only the returned model and small frames besides the workspace, and
//! the plain forms put one workspace on the stack.

use nalgebra::DMatrix;
use proc_macro2::TokenStream;
use quote::quote;

use super::api::{self, ident};
use super::plan::Plan;
use super::tokens::{docs, int, Prec};

/// A column-major array literal of a numeric matrix.
fn matrix_literal(m: &DMatrix<f64>, p: Prec) -> TokenStream {
    let cols = (0..m.ncols()).map(|j| {
        let col = (0..m.nrows()).map(|i| p.lit(m[(i, j)]));
        quote!([#(#col),*])
    });
    quote!([#(#cols),*])
}

/// Bytes of one precision's workspace.
pub(super) fn workspace_bytes(plan: &Plan, p: Prec) -> usize {
    let aug = 2 * plan.n + plan.ni();
    let real = match p {
        Prec::F64 => 8,
        Prec::F32 => 4,
    };
    4 * aug * aug * real
}

/// `Workspace`, the `Model` methods that discretise, `Discrete`, `HeldDiscrete` (with
/// road velocities only) and the build-time statics.
pub(super) fn items(plan: &Plan, p: Prec, phi: &DMatrix<f64>, gamma: &DMatrix<f64>) -> TokenStream {
    let n = plan.n;
    // [[A, B], [0, 0]] dt, written from the stored coefficients.
    let mut aug_sets = TokenStream::new();
    for i in 0..n {
        let (col, ii) = (int(n + i), int(i));
        aug_sets.extend(quote!(m[#col][#ii] = dt;));
    }
    for (k, &(i, j)) in plan.xnz.iter().enumerate() {
        let (row, jj, kk) = (int(n + i), int(j), int(plan.xpos[k]));
        let arr = if j < 2 * n { ident("a") } else { ident("b") };
        aug_sets.extend(quote!(m[#jj][#row] = self.#arr[#kk] * dt;));
    }
    let ws_bytes = workspace_bytes(plan, p);
    let ws_doc = docs(&format!(
        "Scratch space of the discretisations: four `AUG x AUG` matrices, {ws_bytes} bytes in this model (`Workspace::BYTES`). `Model::discretize` and friends put one on the stack; the `_with` forms take one from the caller, for a `static` or a long-lived buffer."
    ));
    let lin = match &plan.nl {
        Some(_) => super::nonlinear::lin_note(),
        None => quote!(),
    };
    let phi_c = matrix_literal(phi, p);
    let gamma_c = matrix_literal(gamma, p);
    let [workspace, bytes, discretize, discretize_with, rk4_discretize, rk4_discretize_with, augmented, from_augmented, step, discrete_t, discrete, phi_i, gamma_i, aug] =
        [
            api::WORKSPACE,
            api::BYTES,
            api::DISCRETIZE,
            api::DISCRETIZE_WITH,
            api::RK4_DISCRETIZE,
            api::RK4_DISCRETIZE_WITH,
            api::AUGMENTED,
            api::FROM_AUGMENTED,
            api::STEP,
            api::DISCRETE_TYPE,
            api::DISCRETE,
            api::PHI,
            api::GAMMA,
            api::AUG,
        ]
        .map(ident);
    let held = if plan.nv > 0 { held(plan) } else { quote!() };
    // With road velocities, `Discrete` needs `y'` fed, which firmware sampling road heights
    // does not have: the held form is the one to step.
    let held_note = if plan.nv > 0 {
        docs("# Road velocities\nThis model has road velocity inputs (`y'`, a damper touches a road). Stepping this `Discrete` with `y' = 0` loses the impulse a step of the road gives through the damper (the body moves late); a road known only by its sampled heights is stepped by [`Model::discretize_held`], which eliminates `y'` exactly.")
    } else {
        quote!()
    };
    quote! {
        #ws_doc
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct #workspace {
            m: [[[Real; AUG]; AUG]; 4],
        }

        impl Workspace {
            /// Its size in bytes.
            pub const #bytes: usize = ::core::mem::size_of::<Workspace>();

            /// A zeroed workspace (`const`, for a `static`).
            #[must_use]
            pub const fn new() -> Workspace {
                Workspace { m: [[[0.0; AUG]; AUG]; 4] }
            }
        }

        #[automatically_derived]
        impl ::core::default::Default for Workspace {
            fn default() -> Workspace {
                Workspace::new()
            }
        }

        impl Model {
            /// The exact zero-order-hold discretisation at sample time `dt` (s):
            /// `Phi = e^(A dt)`, `Gamma = int_0^dt e^(A s) ds B`, from the exponential of
            /// the augmented matrix `[[A, B], [0, 0]] dt` by scaling and squaring with a
            /// Padé approximant, on fixed-size arrays. Puts a `Workspace` on the stack;
            /// see [`Model::discretize_with`].
            ///
            /// # Errors
            /// `DiscretizationError::InvalidSampleTime` unless `dt` is finite and positive;
            /// `DiscretizationError::NonFinite` if the result overflows.
            #held_note
            #lin
            pub fn #discretize(&self, dt: Real) -> ::core::result::Result<Discrete, DiscretizationError> {
                let mut ws = Workspace::new();
                self.discretize_with(dt, &mut ws)
            }

            /// [`Model::discretize`] in a caller-provided workspace.
            ///
            /// # Errors
            /// As [`Model::discretize`].
            pub fn #discretize_with(&self, dt: Real, ws: &mut Workspace) -> ::core::result::Result<Discrete, DiscretizationError> {
                if !positive(dt) {
                    return ::core::result::Result::Err(DiscretizationError::InvalidSampleTime);
                }
                let [m, t1, t2, t3] = &mut ws.m;
                self.augmented(dt, m);
                if !expm(m, t1, t2, t3) {
                    return ::core::result::Result::Err(DiscretizationError::NonFinite);
                }
                ::core::result::Result::Ok(Discrete::from_augmented(m, dt))
            }

            /// `m = [[A, B], [0, 0]] dt`, column-major: the matrix the discretisations map.
            fn #augmented(&self, dt: Real, m: &mut [[Real; AUG]; AUG]) {
                *m = [[0.0; AUG]; AUG];
                #aug_sets
            }

            /// The classical Runge-Kutta (RK4) step map at step `dt` (s), precomputed: for
            /// a linear model with the input held over the step, one RK4 step is exactly
            /// `x' = Phi x + Gamma u` with `[[Phi, Gamma], [0, I]] = T4([[A, B], [0, 0]] dt)`,
            /// `T4(M) = I + M + M^2/2 + M^3/6 + M^4/24`. [`Discrete::step`] then gives the
            /// same result as [`Model::rk4_step`] (to rounding) at the cost of one dense
            /// matrix-vector product: the parameter and step-size work is done here, once.
            /// Puts a `Workspace` on the stack; see [`Model::rk4_discretize_with`].
            ///
            /// # Errors
            /// `DiscretizationError::InvalidSampleTime` unless `dt` is finite and positive;
            /// `DiscretizationError::NonFinite` if the result overflows.
            #lin
            pub fn #rk4_discretize(&self, dt: Real) -> ::core::result::Result<Discrete, DiscretizationError> {
                let mut ws = Workspace::new();
                self.rk4_discretize_with(dt, &mut ws)
            }

            /// [`Model::rk4_discretize`] in a caller-provided workspace.
            ///
            /// # Errors
            /// As [`Model::rk4_discretize`].
            pub fn #rk4_discretize_with(&self, dt: Real, ws: &mut Workspace) -> ::core::result::Result<Discrete, DiscretizationError> {
                if !positive(dt) {
                    return ::core::result::Result::Err(DiscretizationError::InvalidSampleTime);
                }
                let [m, t, p, _] = &mut ws.m;
                self.augmented(dt, m);
                // Horner: T4(M) = I + M (I + M/2 (I + M/3 (I + M/4))).
                *t = [[0.0; AUG]; AUG];
                add_identity(t, 1.0);
                for k in [4.0, 3.0, 2.0, 1.0] {
                    mat_mul(m, t, p);
                    *t = [[0.0; AUG]; AUG];
                    add_identity(t, 1.0);
                    mat_add_scaled(t, 1.0, 1.0 / k, p);
                }
                let d = Discrete::from_augmented(t, dt);
                if !d.phi.iter().chain(d.gamma.iter()).all(|c| all_finite(c)) {
                    return ::core::result::Result::Err(DiscretizationError::NonFinite);
                }
                ::core::result::Result::Ok(d)
            }
        }

        /// A discrete-time model `x[k+1] = Phi x[k] + Gamma u[k]`: the exact zero-order
        /// hold from [`Model::discretize`], or the RK4 step map from
        /// [`Model::rk4_discretize`].
        #lin
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct #discrete_t {
            /// `Phi = e^(A dt)`, column-major.
            pub phi: [[Real; STATES]; STATES],
            /// `Gamma`, column-major.
            pub gamma: [[Real; STATES]; INPUTS],
            /// The sample time, s.
            pub dt: Real,
        }

        impl Discrete {
            /// `Phi` and `Gamma`, the top blocks of a map of the augmented matrix.
            fn #from_augmented(e: &[[Real; AUG]; AUG], dt: Real) -> Discrete {
                let mut phi = [[0.0; STATES]; STATES];
                let mut gamma = [[0.0; STATES]; INPUTS];
                for (dst, src) in phi.iter_mut().chain(gamma.iter_mut()).zip(e) {
                    for (x, y) in dst.iter_mut().zip(src) {
                        *x = *y;
                    }
                }
                Discrete { phi, gamma, dt }
            }

            /// One step `x' = Phi x + Gamma u`, dense, as column `axpy`s.
            #[inline]
            #[must_use]
            pub fn #step(&self, x: &State, u: &Input) -> State {
                let mut out = [0.0; STATES];
                for (col, xj) in self.phi.iter().zip(x) {
                    for (o, a) in out.iter_mut().zip(col) {
                        *o += a * xj;
                    }
                }
                for (col, uj) in self.gamma.iter().zip(u) {
                    for (o, g) in out.iter_mut().zip(col) {
                        *o += g * uj;
                    }
                }
                out
            }
        }

        #held

        /// The discrete model of the default parameters at `SAMPLE_TIME`, computed at build time.
        #lin
        pub static #discrete: Discrete = Discrete { phi: #phi_c, gamma: #gamma_c, dt: SAMPLE_TIME };
        /// `Phi` of the default parameters at `SAMPLE_TIME`, computed at build time (`DISCRETE.phi`).
        #lin
        pub static #phi_i: &[[Real; STATES]; STATES] = &DISCRETE.phi;
        /// `Gamma` of the default parameters at `SAMPLE_TIME`, computed at build time (`DISCRETE.gamma`).
        #lin
        pub static #gamma_i: &[[Real; STATES]; INPUTS] = &DISCRETE.gamma;

        const #aug: usize = STATES + INPUTS;
    }
}

/// `HeldDiscrete`: the zero-order hold of the system with the road velocities eliminated
/// exactly by the change of state `x~ = x - B_v y` (as `analysis` does):
/// `x~' = A x~ + (B_y + A B_v) y + B_f f`.
fn held(plan: &Plan) -> TokenStream {
    let lin = match &plan.nl {
        Some(_) => super::nonlinear::lin_note(),
        None => quote!(),
    };
    let (nr, nv) = (plan.nr, plan.nv);
    // Road r's velocity column in B, if any.
    let mut bv_sets = TokenStream::new();
    for (k, &r) in plan.d.vel_inputs.iter().enumerate() {
        let (src, dst) = (int(nr + k), int(r));
        bv_sets.extend(quote!(bv[#dst] = b[#src];));
    }
    let na = plan.na;
    let mut act_cols = TokenStream::new();
    for k in 0..na {
        let (src, dst) = (int(nr + nv + k), int(nr + k));
        act_cols.extend(quote!(bh[#dst] = b[#src];));
    }
    let mut full = TokenStream::new();
    for r in 0..nr {
        let r = int(r);
        full.extend(quote!(u[#r] = w[#r];));
    }
    for k in 0..na {
        let (src, dst) = (int(nr + k), int(nr + nv + k));
        full.extend(quote!(u[#dst] = w[#src];));
    }
    let [held_t, discretize_held, discretize_held_with, step, held_state, physical_state, full_input] =
        [
            api::HELD_DISCRETE,
            api::DISCRETIZE_HELD,
            api::DISCRETIZE_HELD_WITH,
            api::STEP,
            api::HELD_STATE,
            api::PHYSICAL_STATE,
            api::FULL_INPUT,
        ]
        .map(ident);
    quote! {
        /// An input without road velocities, ordered like `INPUT_NAMES` without the `y'`
        /// entries: road displacements (m), then actuator forces (N).
        pub type HeldInput = [Real; HELD_INPUTS];

        impl Model {
            /// The exact zero-order hold of the model with the road velocities eliminated:
            /// firmware feeds road displacements and actuator forces only (`HeldInput`,
            /// held over each step) and never `y'`. The state of the result is
            /// `x~ = x - B_v y` (`B_v`: the columns of `B` on the road velocities), so a
            /// step of the road moves the physical state `x = x~ + B_v y` at once, as
            /// the impulse of `y'` does. Puts a `Workspace` on the stack.
            ///
            /// # Errors
            /// As [`Model::discretize`].
            #lin
            pub fn #discretize_held(&self, dt: Real) -> ::core::result::Result<HeldDiscrete, DiscretizationError> {
                let mut ws = Workspace::new();
                self.discretize_held_with(dt, &mut ws)
            }

            /// [`Model::discretize_held`] in a caller-provided workspace.
            ///
            /// # Errors
            /// As [`Model::discretize`].
            pub fn #discretize_held_with(&self, dt: Real, ws: &mut Workspace) -> ::core::result::Result<HeldDiscrete, DiscretizationError> {
                if !positive(dt) {
                    return ::core::result::Result::Err(DiscretizationError::InvalidSampleTime);
                }
                let a = self.state_matrix();
                let b = self.input_matrix();
                let mut bv = [[0.0; STATES]; ROADS];
                #bv_sets
                // B~ = [B_y + A B_v, B_f], then [[A, B~, 0], [0, 0, 0]] dt.
                let mut bh = [[0.0; STATES]; HELD_INPUTS];
                for (r, col) in bh.iter_mut().enumerate().take(ROADS) {
                    *col = b[r];
                    for (aj, vj) in a.iter().zip(&bv[r]) {
                        for (o, x) in col.iter_mut().zip(aj) {
                            *o += x * vj;
                        }
                    }
                }
                #act_cols
                let [m, t1, t2, t3] = &mut ws.m;
                *m = [[0.0; AUG]; AUG];
                for (dst, src) in m.iter_mut().zip(a.iter().chain(bh.iter())) {
                    for (x, y) in dst.iter_mut().zip(src) {
                        *x = y * dt;
                    }
                }
                if !expm(m, t1, t2, t3) {
                    return ::core::result::Result::Err(DiscretizationError::NonFinite);
                }
                let mut phi = [[0.0; STATES]; STATES];
                let mut gamma = [[0.0; STATES]; HELD_INPUTS];
                for (dst, src) in phi.iter_mut().chain(gamma.iter_mut()).zip(m.iter()) {
                    for (x, y) in dst.iter_mut().zip(src) {
                        *x = *y;
                    }
                }
                ::core::result::Result::Ok(HeldDiscrete { phi, gamma, bv, dt })
            }
        }

        /// The zero-order hold with the road velocities eliminated, from
        /// [`Model::discretize_held`]: `x~[k+1] = Phi x~[k] + Gamma w[k]`, with
        /// `w = [y; f]` (`HeldInput`) and the physical state `x = x~ + B_v y`.
        ///
        /// What to feed: start from `x~ = held_state(x0, w0)` (at rest on a flat road,
        /// zeros), call `step` with the road displacements and actuator forces of each
        /// sample, and read the physical state with `physical_state`. The outputs are
        /// `Model::outputs(&physical_state(..), &full_input(w))`: the road velocity's
        /// impulse at a jump of the road is in the state, and its regular part is zero for
        /// a road held over the step (outputs that read `y'` itself, such as a damped
        /// tyre's force, then leave out the impulse, which cannot be sampled).
        #lin
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct #held_t {
            /// `Phi = e^(A dt)`, column-major.
            pub phi: [[Real; STATES]; STATES],
            /// `Gamma` over `[y; f]`, column-major.
            pub gamma: [[Real; STATES]; HELD_INPUTS],
            /// `B_v`: per road, the column of `B` on its velocity (zero for a road no damper touches).
            pub bv: [[Real; STATES]; ROADS],
            /// The sample time, s.
            pub dt: Real,
        }

        impl HeldDiscrete {
            /// One step `x~' = Phi x~ + Gamma w`.
            #[inline]
            #[must_use]
            pub fn #step(&self, xt: &State, w: &HeldInput) -> State {
                let mut out = [0.0; STATES];
                for (col, xj) in self.phi.iter().zip(xt) {
                    for (o, a) in out.iter_mut().zip(col) {
                        *o += a * xj;
                    }
                }
                for (col, wj) in self.gamma.iter().zip(w) {
                    for (o, g) in out.iter_mut().zip(col) {
                        *o += g * wj;
                    }
                }
                out
            }

            /// The eliminated state `x~ = x - B_v y` of a physical state `x` under input `w`.
            #[must_use]
            pub fn #held_state(&self, x: &State, w: &HeldInput) -> State {
                let mut out = *x;
                for (col, y) in self.bv.iter().zip(w) {
                    for (o, v) in out.iter_mut().zip(col) {
                        *o -= v * y;
                    }
                }
                out
            }

            /// The physical state `x = x~ + B_v y`.
            #[must_use]
            pub fn #physical_state(&self, xt: &State, w: &HeldInput) -> State {
                let mut out = *xt;
                for (col, y) in self.bv.iter().zip(w) {
                    for (o, v) in out.iter_mut().zip(col) {
                        *o += v * y;
                    }
                }
                out
            }

            /// The full input `u` of `w`, road velocities zero (a road held over the step).
            #[must_use]
            pub fn #full_input(w: &HeldInput) -> Input {
                let mut u = [0.0; INPUTS];
                #full
                u
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(file: &str, p: Prec) -> String {
        super::super::tests::emitted(file, |plan| {
            let z = DMatrix::zeros(2 * plan.n, 2 * plan.n);
            let g = DMatrix::zeros(2 * plan.n, plan.ni());
            items(plan, p, &z, &g)
        })
    }

    #[test]
    fn tables_are_statics_and_the_workspace_is_sized() {
        let t = text("fcm.sprung", Prec::F64);
        assert!(t.contains("pub static DISCRETE: Discrete"), "{t}");
        assert!(
            t.contains("pub static PHI: &[[Real; STATES]; STATES] = &DISCRETE.phi;"),
            "{t}"
        );
        // 14 states + 4 roads: four 18 x 18 f64 matrices.
        assert!(t.contains(&format!("{} bytes", 4 * 18 * 18 * 8)), "{t}");
        assert!(
            !t.contains("HeldDiscrete"),
            "no road velocity, no held form"
        );
    }

    #[test]
    fn tyre_damping_gets_the_held_form() {
        let t = text("qcm-tyre-damping.sprung", Prec::F32);
        assert!(t.contains("pub struct HeldDiscrete"), "{t}");
        // Road 0's velocity is input 1.
        assert!(t.contains("bv[0] = b[1];"), "{t}");
        assert!(t.contains(&format!("{} bytes", 4 * 6 * 6 * 4)), "{t}");
    }
}
