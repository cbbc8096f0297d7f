//! The inline form, `sprung::model! { ... }`: the thesis's quarter and full cars written
//! inline give exactly the modules `generated` builds from `models/qcm.sprung` and
//! `models/fcm.sprung`; a model that has no file works end to end.

/// The text of `models/qcm.sprung` and `models/fcm.sprung`, inline, with their doc comments.
mod inline {
    sprung::model! {
        //! Quarter car (thesis section 3.1, eq. 3.1-3.9): a quarter of the body on one
        //! suspension corner, the wheel on its tyre. Coordinates [xs, xu], input [y].
        model qcm;

        /// Sprung mass: a quarter of the body.
        param ms: kg = 500;
        /// Unsprung mass: one wheel with its hub and brake.
        param mu: kg = 50;
        /// Suspension spring stiffness.
        param ks: N/m = 21000;
        /// Shock absorber damping coefficient.
        param cs: N*s/m = 1500;
        /// Tyre radial stiffness.
        param kt: N/m = 150000;

        /// Body (sprung mass) vertical displacement, up positive.
        mass xs = ms;
        /// Wheel (unsprung mass) vertical displacement, up positive.
        mass xu = mu;
        /// Road height under the tyre.
        road y;

        /// Main suspension spring.
        spring susp: xs -- xu = ks;
        /// Shock absorber.
        damper shock: xs -- xu = cs;
        /// Tyre, a spring to the road.
        tyre tyre: xu -- y = kt;

        /// Body acceleration.
        output body_acc = accel(xs);
        /// Suspension travel (working space), extension positive.
        output travel = disp(xs - xu);
        /// Tyre deflection, compression positive.
        output tyre_defl = deflection(tyre);
        /// Dynamic tyre load, compression positive.
        output tyre_force = force(tyre);
    }

    sprung::model! {
        //! Full car, 7 DOF (thesis section 3.3, eq. 3.32-3.44): the body as a rigid slab with
        //! heave, roll and pitch, four wheels, an anti-roll bar in front (better model, eq. 3.41).
        //! Coordinates [x, phi, theta, x1, x2, x3, x4] (FL, FR, RL, RR), inputs [y1, y2, y3, y4].
        model fcm;

        /// Body (sprung) mass.
        param m: kg = 1500;
        /// Body roll moment of inertia.
        param Ix: kg*m^2 = 460;
        /// Body pitch moment of inertia.
        param Iy: kg*m^2 = 2160;
        /// Distance from the centre of gravity to the front axle.
        param a1: m = 1.2;
        /// Distance from the centre of gravity to the rear axle.
        param a2: m = 1.6;
        /// Distance from the centre of gravity to the left track.
        param b1: m = 0.75;
        /// Distance from the centre of gravity to the right track.
        param b2: m = 0.75;
        /// Front wheel mass.
        param mf: kg = 50;
        /// Rear wheel mass.
        param mr: kg = 50;
        /// Front suspension stiffness.
        param kf: N/m = 20000;
        /// Rear suspension stiffness.
        param kr: N/m = 22000;
        /// Front damping coefficient.
        param cf: N*s/m = 1500;
        /// Rear damping coefficient.
        param cr: N*s/m = 1500;
        /// Front tyre stiffness.
        param ktf: N/m = 200000;
        /// Rear tyre stiffness.
        param ktr: N/m = 200000;
        /// Front anti-roll bar torsional stiffness.
        param kR: N*m/rad = 10000;
        /// Track width.
        param w: m = b1 + b2;

        /// The body, ISO 8855 axes at the centre of gravity.
        body body {
            mass m;
            /// Body heave, up positive.
            heave x;
            /// Body roll, positive lifts the left side.
            roll phi, inertia Ix;
            /// Body pitch, positive lifts the rear (nose down).
            pitch theta, inertia Iy;
            /// Front-left suspension mount.
            point fl at (a1, b1);
            /// Front-right suspension mount.
            point fr at (a1, -b2);
            /// Rear-left suspension mount.
            point rl at (-a2, b1);
            /// Rear-right suspension mount.
            point rr at (-a2, -b2);
        }

        /// Front-left wheel vertical displacement.
        mass x1 = mf;
        /// Front-right wheel vertical displacement.
        mass x2 = mf;
        /// Rear-left wheel vertical displacement.
        mass x3 = mr;
        /// Rear-right wheel vertical displacement.
        mass x4 = mr;

        /// Road under the front-left wheel.
        road y1 at (a1, b1);
        /// Road under the front-right wheel.
        road y2 at (a1, -b2);
        /// Road under the rear-left wheel.
        road y3 at (-a2, b1);
        /// Road under the rear-right wheel.
        road y4 at (-a2, -b2);

        /// Front-left spring.
        spring susp_fl: body.fl -- x1 = kf;
        /// Front-right spring.
        spring susp_fr: body.fr -- x2 = kf;
        /// Rear-left spring.
        spring susp_rl: body.rl -- x3 = kr;
        /// Rear-right spring.
        spring susp_rr: body.rr -- x4 = kr;
        /// Front-left damper.
        damper damp_fl: body.fl -- x1 = cf;
        /// Front-right damper.
        damper damp_fr: body.fr -- x2 = cf;
        /// Rear-left damper.
        damper damp_rl: body.rl -- x3 = cr;
        /// Rear-right damper.
        damper damp_rr: body.rr -- x4 = cr;
        /// Front-left tyre.
        tyre tyre_fl: x1 -- y1 = ktf;
        /// Front-right tyre.
        tyre tyre_fr: x2 -- y2 = ktf;
        /// Rear-left tyre.
        tyre tyre_rl: x3 -- y3 = ktr;
        /// Rear-right tyre.
        tyre tyre_rr: x4 -- y4 = ktr;
        /// Front anti-roll bar, better model (thesis eq. 3.41).
        antiroll bar_f: roll phi, x1 -- x2, track w = kR;

        /// Body heave acceleration at the centre of gravity.
        output body_acc = accel(x);
        /// Roll acceleration.
        output roll_acc = accel(phi);
        /// Pitch acceleration.
        output pitch_acc = accel(theta);
        /// Front-left suspension travel.
        output travel_fl = disp(body.fl - x1);
        /// Front-right suspension travel.
        output travel_fr = disp(body.fr - x2);
        /// Rear-left suspension travel.
        output travel_rl = disp(body.rl - x3);
        /// Rear-right suspension travel.
        output travel_rr = disp(body.rr - x4);
        /// Front-left dynamic tyre load.
        output tyre_force_fl = force(tyre_fl);
        /// Front-right dynamic tyre load.
        output tyre_force_fr = force(tyre_fr);
        /// Rear-left dynamic tyre load.
        output tyre_force_rl = force(tyre_rl);
        /// Rear-right dynamic tyre load.
        output tyre_force_rr = force(tyre_rr);
    }
}

/// More inline copies: the front-referenced bicycle car (a coupled mass matrix, the emitted
/// Cholesky solve) and the emitter's test fixtures (names that clash with its locals, powers
/// and quotients in a derived parameter, an actuator, tyre damping; a model with no road
/// and no output).
mod more {
    sprung::model! {
        //! Bicycle car described from the front axle instead of the centre of gravity: the body's
        //! coordinates are the heave of the point above the front axle and the pitch, and its
        //! centre of gravity sits a1 behind that point. The physics is that of bcm.sprung (the same
        //! natural frequencies, a test checks it), but the mass matrix couples heave and pitch, so
        //! the state space is formed by a solve with M. Coordinates [x, theta, x1, x2].
        model bcm_front_reference;

        /// Half of the body mass.
        param m: kg = 500;
        /// Half of the body pitch moment of inertia.
        param Iy: kg*m^2 = 1080;
        /// Front wheel mass.
        param m1: kg = 50;
        /// Rear wheel mass.
        param m2: kg = 50;
        /// Front suspension stiffness.
        param k1: N/m = 20000;
        /// Rear suspension stiffness.
        param k2: N/m = 22000;
        /// Front damping coefficient.
        param c1: N*s/m = 1500;
        /// Rear damping coefficient.
        param c2: N*s/m = 1500;
        /// Front tyre stiffness.
        param kt1: N/m = 200000;
        /// Rear tyre stiffness.
        param kt2: N/m = 200000;
        /// Distance from the centre of gravity to the front axle.
        param a1: m = 1.2;
        /// Distance from the centre of gravity to the rear axle.
        param a2: m = 1.6;
        /// Wheelbase.
        param wb: m = a1 + a2;

        /// The body, ISO 8855 axes at the point above the front axle.
        body body {
            mass m;
            /// The centre of gravity, a1 behind the reference point (Iy is about it).
            cg at (-a1, 0);
            /// Heave of the point above the front axle, up positive.
            heave x;
            /// Body pitch, positive lifts the rear (nose down).
            pitch theta, inertia Iy;
            /// Front suspension mount.
            point front at (0, 0);
            /// Rear suspension mount.
            point rear at (-wb, 0);
        }

        /// Front wheel vertical displacement.
        mass x1 = m1;
        /// Rear wheel vertical displacement.
        mass x2 = m2;
        /// Road under the front wheel.
        road y1 at (a1, 0);
        /// Road under the rear wheel.
        road y2 at (-a2, 0);

        /// Front suspension spring.
        spring susp_f: body.front -- x1 = k1;
        /// Rear suspension spring.
        spring susp_r: body.rear -- x2 = k2;
        /// Front damper.
        damper damp_f: body.front -- x1 = c1;
        /// Rear damper.
        damper damp_r: body.rear -- x2 = c2;
        /// Front tyre.
        tyre tyre_f: x1 -- y1 = kt1;
        /// Rear tyre.
        tyre tyre_r: x2 -- y2 = kt2;

        /// Heave acceleration above the front axle.
        output body_acc = accel(x);
        /// Pitch acceleration.
        output pitch_acc = accel(theta);
        /// Front suspension travel.
        output travel_f = disp(body.front - x1);
        /// Rear suspension travel.
        output travel_r = disp(body.rear - x2);
        /// Front dynamic tyre load.
        output tyre_force_f = force(tyre_f);
        /// Rear dynamic tyre load.
        output tyre_force_r = force(tyre_r);
    }

    sprung::model! {
        //! Test fixture: parameter names that clash with the emitter's own locals (`a`, `c`, `d`,
        //! `out`, `track`, `params`, `masses`, `x_0_0`), a derived parameter with a power and a
        //! quotient, a one-sided anti-roll bar, an actuator, tyre damping.
        model clash;

        /// Body mass.
        param params: kg = 400;
        /// Wheel mass.
        param masses: kg = 40;
        /// Roll inertia.
        param x_0_0: kg*m^2 = 300;
        /// Spring stiffness.
        param a: N/m = 20000;
        /// Damping.
        param c: N*s/m = 1500;
        /// Tyre stiffness.
        param out: N/m = 180000;
        /// Tyre damping.
        param track: N*s/m = 200;
        /// Half track.
        param h: m = 0.7;
        /// Bar stiffness.
        param kR: N*m/rad = 8000;
        /// Reference half track.
        param h0: m = 0.75;
        /// Derived stiffness of the right spring.
        param d: N/m = a * (h / h0)^2 / 2;
        /// Track width.
        param w: m = 2 * h;

        body car {
            mass params;
            /// Heave.
            heave z;
            /// Roll.
            roll r, inertia x_0_0;
            /// Left.
            point l at (0, h);
            /// Right.
            point rt at (0, -h);
        }

        /// Left wheel.
        mass wl = masses;
        /// Right wheel.
        mass wr = masses;
        /// Left road.
        road yl;
        /// Right road.
        road yr;

        /// Left spring.
        spring sl: car.l -- wl = a;
        /// Right spring.
        spring sr: car.rt -- wr = d;
        /// Left damper.
        damper dl: car.l -- wl = c;
        /// Right damper.
        damper dr: car.rt -- wr = c;
        /// Left tyre.
        tyre tl: wl -- yl = out, damping track;
        /// Right tyre.
        tyre tr: wr -- yr = out;
        /// Bar.
        antiroll bar: roll r, wl -- wr, track w = kR;
        /// Actuator.
        actuator f: car.l -- wl;

        /// Heave acceleration.
        output acc = accel(z);
        /// Left travel.
        output trav = disp(car.l - wl);
        /// Left tyre force.
        output force_l = force(tl);
    }

    sprung::model! {
        //! Test fixture: the smallest shapes, one mass on a spring to the ground driven by an
        //! actuator, with no road and no outputs (INPUTS = 1, OUTPUTS = 0).
        model free;
        /// Mass.
        param m: kg = 10;
        /// Stiffness.
        param k: N/m = 1000;
        /// Mass position.
        mass x = m;
        /// Ground spring.
        spring s: x -- ground = k;
        /// Force.
        actuator f: x -- ground;
    }
}

/// The sizes and names of the two modules, compared.
macro_rules! same_names {
    ($a:path, $b:path) => {{
        use $a as a;
        use $b as b;
        assert_eq!(a::NAME, b::NAME);
        assert_eq!(
            (a::DOF, a::STATES, a::INPUTS, a::OUTPUTS),
            (b::DOF, b::STATES, b::INPUTS, b::OUTPUTS)
        );
        assert_eq!(a::COORDINATES, b::COORDINATES);
        assert_eq!(a::STATE_NAMES, b::STATE_NAMES);
        assert_eq!(a::INPUT_NAMES, b::INPUT_NAMES);
        assert_eq!(a::OUTPUT_NAMES, b::OUTPUT_NAMES);
        assert_eq!(a::PARAMETER_NAMES, b::PARAMETER_NAMES);
        assert_eq!(a::PARAMETER_UNITS, b::PARAMETER_UNITS);
    }};
}

/// Everything one precision of the two modules computes, compared exactly.
macro_rules! same_model {
    ($a:path, $b:path) => {{
        use $a as a;
        use $b as b;
        let (pa, pb) = (a::Params::default(), b::Params::default());
        assert_eq!(pa.to_array(), pb.to_array());
        assert_eq!(pa.mass_matrix(), pb.mass_matrix());
        assert_eq!(pa.damping_matrix(), pb.damping_matrix());
        assert_eq!(pa.stiffness_matrix(), pb.stiffness_matrix());
        assert_eq!(pa.road_matrix(), pb.road_matrix());
        assert_eq!(pa.road_rate_matrix(), pb.road_rate_matrix());
        assert_eq!(pa.actuator_matrix(), pb.actuator_matrix());
        let ma = a::Model::new(&pa).expect("inline model at its defaults");
        let mb = b::Model::new(&pb).expect("generated model at its defaults");
        assert_eq!(ma.state_matrix(), mb.state_matrix());
        assert_eq!(ma.input_matrix(), mb.input_matrix());
        assert_eq!(ma.output_matrix(), mb.output_matrix());
        assert_eq!(ma.feedthrough_matrix(), mb.feedthrough_matrix());
        assert_eq!(a::SAMPLE_TIME, b::SAMPLE_TIME);
        let da = ma.discretize(a::SAMPLE_TIME).expect("discretises");
        let db = mb.discretize(b::SAMPLE_TIME).expect("discretises");
        assert_eq!((da.phi, da.gamma, da.dt), (db.phi, db.gamma, db.dt));
        assert_eq!(a::PHI, b::PHI);
        assert_eq!(a::GAMMA, b::GAMMA);
        // The hot path too: one derivative and one step from a state that is not zero.
        let mut x: a::State = Default::default();
        for (i, v) in x.iter_mut().enumerate() {
            *v = 0.001 * (i as a::Real + 1.0);
        }
        let mut u: a::Input = Default::default();
        u.iter_mut().for_each(|v| *v = 0.01);
        assert_eq!(ma.derivative(&x, &u), mb.derivative(&x, &u));
        assert_eq!(ma.outputs(&x, &u), mb.outputs(&x, &u));
        assert_eq!(a::DISCRETE.step(&x, &u), b::DISCRETE.step(&x, &u));
        // The sums are not empty: the model does something.
        assert!(ma.state_matrix().iter().flatten().any(|v| *v != 0.0));
    }};
}

#[test]
fn inline_quarter_car_is_the_generated_one_exactly() {
    same_names!(inline::qcm, generated::qcm);
    same_model!(inline::qcm, generated::qcm);
    same_model!(inline::qcm::f32, generated::qcm::f32);
}

#[test]
fn inline_full_car_is_the_generated_one_exactly() {
    same_names!(inline::fcm, generated::fcm);
    same_model!(inline::fcm, generated::fcm);
    same_model!(inline::fcm::f32, generated::fcm::f32);
}

#[test]
fn inline_coupled_mass_matrix_and_fixtures_are_the_generated_ones_exactly() {
    same_names!(more::bcm_front_reference, generated::bcm_front_reference);
    same_model!(more::bcm_front_reference, generated::bcm_front_reference);
    same_model!(
        more::bcm_front_reference::f32,
        generated::bcm_front_reference::f32
    );
    // The mass matrix is not diagonal: the solve path is the one compared.
    let p = more::bcm_front_reference::Params::default();
    assert!(p.mass_matrix()[0][1] != 0.0);
    same_names!(more::clash, generated::fixture_clash);
    same_model!(more::clash, generated::fixture_clash);
    same_model!(more::clash::f32, generated::fixture_clash::f32);
    same_names!(more::free, generated::fixture_free);
    same_model!(more::free, generated::fixture_free);
}

sprung::model! {
    //! Two masses on mounts: a machine on a frame, the frame on the floor, an actuator
    //! between them. Nobody has written this one as a file.
    model machine;

    /// Machine mass.
    param m1: kg = 40;
    /// Frame mass.
    param m2: kg = 160;
    /// Machine mount stiffness.
    param k1: N/m = 80000;
    /// Frame mount stiffness.
    param k2: N/m = 320000;
    /// Machine mount damping.
    param c1: N*s/m = 400;
    /// Frame mount damping (through the floor mount, a tyre with damping).
    param c2: N*s/m = 900;

    /// Machine displacement, up positive.
    mass x1 = m1;
    /// Frame displacement, up positive.
    mass x2 = m2;
    /// Floor displacement.
    road y;

    /// Machine mount spring.
    spring mount1: x1 -- x2 = k1;
    /// Machine mount damper.
    damper damp1: x1 -- x2 = c1;
    /// Floor mount.
    tyre mount2: x2 -- y = k2, damping c2;
    /// Active mount between machine and frame, extension positive.
    actuator push: x1 -- x2;

    /// Machine acceleration.
    output acc = accel(x1);
    /// Mount travel.
    output travel = disp(x1 - x2);
    /// Floor mount force.
    output floor = force(mount2);
}

#[test]
fn inline_model_nobody_wrote_works_end_to_end() {
    use machine::{Model, Params, INPUTS, STATES};
    assert_eq!(machine::NAME, "machine");
    assert_eq!(machine::COORDINATES, ["x1", "x2"]);
    // Inputs: the floor, its velocity (the floor mount has damping), the actuator.
    assert_eq!(machine::INPUT_NAMES, ["y", "y'", "push"]);
    assert_eq!((STATES, INPUTS, machine::OUTPUTS), (4, 3, 3));
    let p = Params::default();
    assert_eq!((p.m1, p.k2, p.c2), (40.0, 320000.0, 900.0));
    // By hand (Lagrange): K = [[k1, -k1], [-k1, k1 + k2]], C likewise, F = [0, k2]^T,
    // G = [0, c2]^T, E = [1, -1]^T.
    assert_eq!(
        p.stiffness_matrix(),
        [[80000.0, -80000.0], [-80000.0, 400000.0]]
    );
    assert_eq!(p.damping_matrix(), [[400.0, -400.0], [-400.0, 1300.0]]);
    assert_eq!(p.mass_matrix(), [[40.0, 0.0], [0.0, 160.0]]);
    assert_eq!(p.road_matrix(), [[0.0, 320000.0]]);
    assert_eq!(p.road_rate_matrix(), [[0.0, 900.0]]);
    assert_eq!(p.actuator_matrix(), [[1.0, -1.0]]);
    let model = Model::new(&p).unwrap();
    let a = model.state_matrix();
    // Lower block of A: -M^-1 K and -M^-1 C (column-major: a[col][row]).
    assert_eq!(a[0][2], -2000.0);
    assert_eq!(a[1][2], 2000.0);
    assert_eq!(a[0][3], 500.0);
    assert_eq!(a[1][3], -2500.0);
    assert_eq!(a[3][3], -1300.0 / 160.0);
    let b = model.input_matrix();
    assert_eq!(b[2][2], 1.0 / 40.0);
    assert_eq!(b[2][3], -1.0 / 160.0);
    // A constant actuator force F settles at travel F/k1, the frame where it started
    // (the actuator pushes both ways), and nothing through the floor.
    let d = model.discretize(1e-3).unwrap();
    let u = [0.0, 0.0, 100.0];
    let mut x = [0.0; STATES];
    for _ in 0..20_000 {
        x = d.step(&x, &u);
    }
    let y = model.outputs(&x, &u);
    assert!((y[1] - 100.0 / 80000.0).abs() < 1e-9, "travel {}", y[1]);
    assert!(x[1].abs() < 1e-9 && y[2].abs() < 1e-6, "{x:?} {y:?}");
    assert!(y[0].abs() < 1e-6);
    // RK4 agrees with the exact discretisation.
    let mut z = [0.0; STATES];
    let mut w = z;
    for _ in 0..200 {
        z = model.rk4_step(&z, &u, 1e-4);
    }
    for _ in 0..20 {
        w = d.step(&w, &u);
    }
    assert!((z[0] - w[0]).abs() < 1e-9, "{z:?} {w:?}");
    // Physically invalid parameters are refused before any number is produced.
    let bad = Params {
        m1: 0.0,
        ..Params::DEFAULT
    };
    assert!(Model::new(&bad).is_err());
    // The f32 copy is there too.
    let m32 = machine::f32::Model::new(&machine::f32::Params::default()).unwrap();
    assert_eq!(m32.state_matrix()[0][2], -2000.0f32);
}
