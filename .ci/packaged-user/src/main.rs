//! The same model twice, through the packaged crates: from its file by `sprung-build` in
//! `build.rs`, and inline by `sprung::model!`. Both must give the same numbers, and the
//! numbers must be the model's: A = [[0, 1], [-k/m, -c/m]].

mod from_file {
    include!(concat!(env!("OUT_DIR"), "/bounce.rs"));
}

sprung::model! {
    //! One mass on a spring and a damper, driven by the ground.
    model inline;
    /// Mass.
    param m: kg = 10;
    /// Stiffness.
    param k: N/m = 1000;
    /// Damping.
    param c: N*s/m = 20;
    /// Mass displacement, up positive.
    mass x = m;
    /// Ground.
    road y;
    /// Mount to the ground: a spring and a damper.
    tyre mount: x -- y = k, damping c;
    /// Mass acceleration.
    output acc = accel(x);
}

fn main() {
    let a = from_file::Model::new(&from_file::Params::default()).expect("defaults are valid");
    let b = inline::Model::new(&inline::Params::default()).expect("defaults are valid");
    let (sa, sb) = (a.state_matrix(), b.state_matrix());
    // Column-major: state_matrix()[column][row].
    let expected = [[0.0, -100.0], [1.0, -2.0]];
    if sa != expected || sb != expected {
        eprintln!("packaged-user: state matrices {sa:?} and {sb:?}, expected {expected:?}");
        std::process::exit(1);
    }
    println!("packaged-user: A = {sa:?} from the file and inline");
}
