//! The registry of live instances, through the FMI 3.0 and 2.0 functions of the fixture
//! (the quarter car with tyre damping): a freed, unknown or null instance is the error
//! status and never touched, a slot used again does not revive an old handle, and a call
//! from the importer's logger into its own instance is refused rather than aliased.
#![allow(clippy::unwrap_used)]

use std::ffi::{c_char, c_void, CString};
use std::sync::atomic::{AtomicI32, AtomicUsize, Ordering};

use sprung_fmi::common::{ERROR, OK, VR_TIME};
use sprung_fmi::constants::INSTANTIATION_TOKEN;
use sprung_fmi::fmi2::{
    fmi2DoStep, fmi2FreeInstance, fmi2GetReal, fmi2Instantiate, CallbackFunctions,
};
use sprung_fmi::fmi3::*;

/// The instance the logger calls back into, and the status that call returned.
static INNER: AtomicUsize = AtomicUsize::new(0);
static INNER_STATUS: AtomicI32 = AtomicI32::new(-1);

unsafe extern "C" fn reentrant(_env: *mut c_void, _s: i32, _c: *const c_char, _m: *const c_char) {
    let inst = INNER.load(Ordering::SeqCst) as *mut c_void;
    let mut v = 0.0;
    let s = unsafe { fmi3GetFloat64(inst, &VR_TIME, 1, &mut v, 1) };
    INNER_STATUS.store(s, Ordering::SeqCst);
}

fn token() -> CString {
    CString::new(INSTANTIATION_TOKEN).unwrap()
}

fn cs3() -> *mut c_void {
    let t = token();
    let log: Option<LogMessage> = Some(reentrant);
    unsafe {
        fmi3InstantiateCoSimulation(
            c"registry".as_ptr(),
            t.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            log,
            std::ptr::null(),
        )
    }
}

fn time3(i: *mut c_void) -> (i32, f64) {
    let mut v = f64::NAN;
    let s = unsafe { fmi3GetFloat64(i, &VR_TIME, 1, &mut v, 1) };
    (s, v)
}

fn step3(i: *mut c_void) -> i32 {
    let n = std::ptr::null_mut();
    unsafe { fmi3DoStep(i, 0.0, 1e-3, false, n, n, n, std::ptr::null_mut()) }
}

#[test]
fn fmi3_freed_and_unknown_instances_are_errors() {
    let a = cs3();
    let b = cs3();
    assert!(!a.is_null() && !b.is_null() && a != b);
    assert_eq!(time3(a), (OK, 0.0));
    assert_eq!(
        fmi3EnterInitializationMode(b, false, 0.0, 0.0, false, 0.0),
        OK
    );
    assert_eq!(fmi3ExitInitializationMode(b), OK);
    fmi3FreeInstance(a);
    assert_eq!(time3(a).0, ERROR);
    assert_eq!(step3(a), ERROR);
    assert_eq!(fmi3Terminate(a), ERROR);
    fmi3FreeInstance(a); // a no-op
                         // The other instance lives on.
    assert_eq!(step3(b), OK);
    assert_eq!(time3(b), (OK, 1e-3));
    // A new instance may take the freed slot: the old handle stays dead.
    let c = cs3();
    assert!(!c.is_null() && c != a);
    assert_eq!(time3(a).0, ERROR);
    assert_eq!(time3(c), (OK, 0.0));
    // Null and addresses that never were instances.
    for bad in [0usize, 8, 12345, usize::MAX, b as usize ^ 1] {
        let p = bad as *mut c_void;
        assert_eq!(time3(p).0, ERROR, "{bad:#x}");
        fmi3FreeInstance(p);
    }
    assert_eq!(time3(b), (OK, 1e-3));
    fmi3FreeInstance(b);
    fmi3FreeInstance(c);
    assert_eq!(time3(c).0, ERROR);
}

#[test]
fn a_call_from_the_logger_into_its_own_instance_is_refused() {
    let a = cs3();
    INNER.store(a as usize, Ordering::SeqCst);
    // An unknown value reference: logged, and the logger asks the same instance for its
    // time while the call is running.
    let vr = 100_000u32;
    let mut v = 0.0;
    assert_eq!(unsafe { fmi3GetFloat64(a, &vr, 1, &mut v, 1) }, ERROR);
    assert_eq!(INNER_STATUS.load(Ordering::SeqCst), ERROR);
    // After the call, the instance is usable again.
    assert_eq!(time3(a), (OK, 0.0));
    fmi3FreeInstance(a);
}

#[test]
fn fmi2_freed_instances_are_errors() {
    let t = token();
    let f = CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    let a = unsafe {
        fmi2Instantiate(
            c"registry".as_ptr(),
            1,
            t.as_ptr(),
            std::ptr::null(),
            &f,
            0,
            0,
        )
    };
    assert!(!a.is_null());
    let mut v = f64::NAN;
    assert_eq!(unsafe { fmi2GetReal(a, &VR_TIME, 1, &mut v) }, OK);
    fmi2FreeInstance(a);
    assert_eq!(unsafe { fmi2GetReal(a, &VR_TIME, 1, &mut v) }, ERROR);
    assert_eq!(fmi2DoStep(a, 0.0, 1e-3, 0), ERROR);
    fmi2FreeInstance(a);
}
