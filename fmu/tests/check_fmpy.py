#!/usr/bin/env python3
"""FMPy checks of `sprung fmu` (run by .ci/run in its FMPy virtual environment).

For qcm, qcm-tyre-damping, fcm (and qcm-active, with an actuator input), in FMI 3.0 and 2.0:
  - fmpy.validation.validate_fmu reports no problem;
  - Co-Simulation on a 0.1 m road step matches `sprung simulate --method zoh` at every
    sample to 1e-9 (relative to the largest peak of the signals in the same unit);
  - Model Exchange (CVode, relative tolerance 1e-10) matches it to 1e-6 of the peak;
  - a parameter set through start_values changes the result exactly as --set does;
  - Co-Simulation with a communication step that changes at every step matches it too;
  - the directional derivatives are the exact held-form [[A, B_h], [C, D_h]] of
    `sprung derive --numeric`, and ModelStructure's dependencies cover their non-zeros;
  - a tunable parameter can be changed between steps;
  - the README's FMPy example prints what `sprung simulate` gives;
  - bad calls through ctypes (unknown value references, calls out of order, a NaN
    parameter, a null instance) return the error status and log a message, and the
    process lives on to simulate again;
  - qcm's extreme values: `ks = -5` (refused by `--set`) is refused with the error status
    and a logged message naming `ks` and the rule, keeping 21000; `cs = -100` is accepted,
    as `--set` accepts it (with a warning: an active damper); `ks = 1e308` with `ms = 1`
    passes the checks but, with the body 2 m up, overflows the derivatives: a Model
    Exchange run raises FMPy's error (status 3, a logged message), never NaN with OK; a
    Co-Simulation step whose state would overflow raises too.

For the nonlinear quarter car (qcm-nonlinear on a 0.1 m step down: the tyre lifts off, the
rebound and bump stops engage) and the quarter car with a damped lift-off tyre
(analysis/tests/data/qcm-damped-liftoff on a 0.05 m step up) and the nonlinear full car
(fcm-nonlinear, its front wheels on a 0.08 m step down), in FMI 3.0 and 2.0:
  - validate_fmu reports no problem;
  - Model Exchange (CVode, relative tolerance 1e-10, state events on the switching functions)
    matches `sprung simulate` (Dormand-Prince, rtol 1e-12) to 1e-6 of the peak at every sample,
    and every start and end of a lift-off or stop interval is an event of the run to 1e-5 s;
  - Co-Simulation at 1 ms (RK4 substeps with events located) matches it to 1e-4 of the peak;
  - there are no directional derivatives (the call is refused).
For every exported model: FMU state get/set and serialisation (a run rolled back and run again
gives the same numbers, bit for bit). For qcm-tyre-damping: outputs read the road velocity input `y'` (every
output is `Cy x + Dy u` of `sprung derive --numeric` with `u = [y, y']`, the tyre's `cu y'`
included).

Usage: check_fmpy.py SPRUNG_BINARY OUT_DIR
"""

import csv
import ctypes
import io
import json
import os
import shutil
import subprocess
import sys
import time

import numpy as np
from fmpy import read_model_description, simulate_fmu, extract
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DT = 0.001

# model file, road spec, inputs of the FMU (constant from t = 0), duration, parameter to change.
# fcm: the front wheels meet the step at t = 0 and the rear ones at 0.28 s (wheelbase 2.8 m at
# 10 m/s), so a run of 0.25 s sees a constant input on each wheel.
CASES = [
    ("qcm", "step:0.1", {"y": 0.1}, 1.0, ("ks", 30000.0)),
    # The road velocity y' is an input too, 0 on a step (held still after its edge).
    ("qcm-tyre-damping", "step:0.1", {"y": 0.1, "y'": 0.0}, 1.0, ("cu", 900.0)),
    # An actuator force is an input too (zero here: sprung simulate drives roads only; its
    # column of B is checked by the directional derivatives).
    ("qcm-active", "step:0.1", {"y": 0.1, "u": 0.0}, 1.0, ("cs", 500.0)),
    ("fcm", "step:0.1", {"y1": 0.1, "y2": 0.1, "y3": 0.0, "y4": 0.0}, 0.25, ("kf", 26000.0)),
    ("fcm", "step:h=0.1,track=left", {"y1": 0.1, "y2": 0.0, "y3": 0.0, "y4": 0.0}, 0.25, ("cf", 2500.0)),
]

# Nonlinear models: name, file, road, inputs, duration, how many starts and ends of lift-off
# and stop intervals `sprung simulate` finds. qcm-nonlinear on a step down: the tyre airborne
# at once, its touchdown, the rebound stop, the bump stop; qcm-damped-liftoff (a damped tyre:
# its road velocity y' is an input, 0 on a held step) on a step up.
NL_CASES = [
    ("qcm-nonlinear", f"{ROOT}/models/qcm-nonlinear.sprung", "step:-0.1", {"y": -0.1}, 1.0, 10),
    ("qcm-damped-liftoff", f"{ROOT}/analysis/tests/data/qcm-damped-liftoff.sprung", "step:0.05",
     {"y": 0.05, "y'": 0.0}, 1.0, 5),
    # The full car, its front wheels over a 0.08 m step down (the rear ones meet it at 0.28 s).
    ("fcm-nonlinear", f"{ROOT}/models/fcm-nonlinear.sprung", "step:-0.08",
     {"y1": -0.08, "y2": -0.08, "y3": 0.0, "y4": 0.0}, 0.25, 3),
]

failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


def sprung(*args):
    r = subprocess.run([SPRUNG, *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"sprung {' '.join(args)} failed ({r.returncode}):\n{r.stderr}")
    return r


def reference(model, road, duration, sets=()):
    args = ["simulate", f"{ROOT}/models/{model}.sprung", "--road", road, "--method", "zoh",
            "--dt", str(DT), "--duration", str(duration)]
    for s in sets:
        args += ["--set", s]
    rows = list(csv.reader(io.StringIO(sprung(*args).stdout)))
    names = rows[0]
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    return names, data


def error(fmu_result, names, ref, units):
    """Largest error over the signals, each relative to the largest peak of the signals in its
    unit (a roll that is zero by symmetry is measured against the pitch, not against its own
    rounding noise)."""
    worst, where = 0.0, ""
    scale = {}
    for j, n in enumerate(names[1:], start=1):
        scale[units[n]] = max(scale.get(units[n], 0.0), np.max(np.abs(ref[:, j])))
    if len(fmu_result) != len(ref):
        return float("inf"), f"{len(fmu_result)} samples against {len(ref)}"
    if np.max(np.abs(fmu_result["time"] - ref[:, 0])) > 1e-12:
        return float("inf"), "sample times differ"
    for j, n in enumerate(names[1:], start=1):
        e = np.max(np.abs(fmu_result[n] - ref[:, j])) / scale[units[n]]
        if e > worst:
            worst, where = e, n
    return worst, where


def run(path, kind, inputs, duration, start_values=None, logger=None):
    signal = np.array([(0.0, *inputs.values()), (duration, *inputs.values())],
                      dtype=[("time", np.float64)] + [(k, np.float64) for k in inputs])
    md = read_model_description(path)
    outputs = [v.name for v in md.modelVariables
               if v.causality == "output" or (v.causality == "local" and v.derivative is None
                                              and not v.name.endswith("'") and not v.name.endswith("~"))]
    opts = dict(fmi_type=kind, stop_time=duration, output_interval=DT, input=signal,
                output=outputs, start_values=start_values or {}, logger=logger)
    if kind == "ModelExchange":
        opts.update(solver="CVode", relative_tolerance=1e-10)
    return simulate_fmu(path, **opts)


def bad_calls(path, fmi):
    """Wrong calls through FMPy's ctypes bindings: error status, a log message, no crash."""
    from fmpy import instantiate_fmu
    md = read_model_description(path)
    unzipped = extract(path)
    messages = []
    n_vr = len(md.modelVariables)
    param = next(v for v in md.modelVariables if v.causality == "parameter")
    state = next(v for v in md.modelVariables if v.derivative is not None).derivative
    output = next(v for v in md.modelVariables if v.causality == "output")

    def expect_error(what, f):
        """`f` raises FMPy's exception, or (a raw ctypes call) returns the status."""
        before = len(messages)
        try:
            status = f()
        except FMICallException as e:
            status = e.status
        ok = status == 3 and len(messages) > before
        check(ok, f"FMI {fmi} {md.modelName}: {what}: status {status}, message {messages[before:]}")

    if fmi == 3:
        from fmpy.fmi3 import FMU3Slave, FMU3Model, fmi3LogMessageCallback

        def logger(env, status, category, message):
            messages.append(message.decode())

        cs = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier)
        cs.instantiate(logMessage=logger)
        expect_error("get of an unknown value reference", lambda: cs.getFloat64([n_vr + 7]))
        expect_error("set of an output", lambda: cs.setFloat64([output.valueReference], [1.0]))
        expect_error("doStep before initialisation", lambda: cs.doStep(0.0, DT))
        expect_error("NaN parameter", lambda: cs.setFloat64([param.valueReference], [float("nan")]))
        expect_error("zero mass", lambda: cs.setFloat64([md.modelVariables[1].valueReference], [0.0]))
        expect_error("Model Exchange call on Co-Simulation", lambda: cs.dll.fmi3GetContinuousStateDerivatives(ctypes.c_void_p(cs.component), (ctypes.c_double * 4)(), ctypes.c_size_t(4)))
        cs.enterInitializationMode(startTime=0.0)
        cs.exitInitializationMode()
        expect_error("state set after initialisation", lambda: cs.setFloat64([state.valueReference], [1.0]))
        expect_error("negative step", lambda: cs.doStep(0.0, -DT))
        expect_error("wrong communication point", lambda: cs.doStep(5.0, DT))
        cs.doStep(0.0, DT)
        check(abs(cs.getFloat64([0])[0] - DT) < 1e-15, f"FMI 3 {md.modelName}: a good step after the errors")
        new = float(param.start) * 1.1
        cs.setFloat64([param.valueReference], [new])
        cs.doStep(DT, DT)
        check(cs.getFloat64([param.valueReference])[0] == new, f"FMI 3 {md.modelName}: tunable {param.name} set in step mode")
        status = cs.dll.fmi3GetFloat64(None, None, ctypes.c_size_t(0), None, ctypes.c_size_t(0))
        check(status == 3, f"FMI 3 {md.modelName}: null instance gives status {status}")
        cs.terminate()
        cs.freeInstance()
        me = FMU3Model(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.modelExchange.modelIdentifier)
        me.instantiate(logMessage=logger)
        expect_error("setContinuousStates in instantiated mode", lambda: me.dll.fmi3SetContinuousStates(ctypes.c_void_p(me.component), (ctypes.c_double * 1)(0.0), ctypes.c_size_t(1)))
        expect_error("doStep on Model Exchange", lambda: me.dll.fmi3DoStep(ctypes.c_void_p(me.component), ctypes.c_double(0.0), ctypes.c_double(DT), ctypes.c_bool(False), None, None, None, None))
        me.enterInitializationMode()
        me.exitInitializationMode()
        expect_error("enterInitializationMode twice", lambda: me.enterInitializationMode())
        me.terminate()
        me.freeInstance()
    else:
        from fmpy.fmi2 import FMU2Slave, FMU2Model, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
        from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
        from fmpy.logging import addLoggerProxy
        from fmpy import calloc, free

        def logger(env, name, status, category, message):
            messages.append(message.decode())

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        # The logger is variadic: FMPy's C proxy formats the message before Python sees it.
        addLoggerProxy(ctypes.byref(callbacks))

        cs = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier)
        cs.instantiate(callbacks=callbacks)
        expect_error("get of an unknown value reference", lambda: cs.getReal([n_vr + 7]))
        expect_error("set of an output", lambda: cs.setReal([output.valueReference], [1.0]))
        expect_error("doStep before initialisation", lambda: cs.doStep(0.0, DT))
        expect_error("NaN parameter", lambda: cs.setReal([param.valueReference], [float("nan")]))
        expect_error("Model Exchange call on Co-Simulation", lambda: cs.dll.fmi2GetDerivatives(ctypes.c_void_p(cs.component), (ctypes.c_double * 4)(), ctypes.c_size_t(4)))
        cs.setupExperiment(startTime=0.0)
        cs.enterInitializationMode()
        cs.exitInitializationMode()
        expect_error("negative step", lambda: cs.doStep(0.0, -DT))
        cs.doStep(0.0, DT)
        check(abs(cs.getReal([0])[0] - DT) < 1e-15, f"FMI 2 {md.modelName}: a good step after the errors")
        new = float(param.start) * 1.1
        cs.setReal([param.valueReference], [new])
        cs.doStep(DT, DT)
        check(cs.getReal([param.valueReference])[0] == new, f"FMI 2 {md.modelName}: tunable {param.name} set in step mode")
        status = cs.dll.fmi2GetReal(None, None, ctypes.c_size_t(0), None)
        check(status == 3, f"FMI 2 {md.modelName}: null instance gives status {status}")
        cs.terminate()
        cs.freeInstance()
        me = FMU2Model(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.modelExchange.modelIdentifier)
        me.instantiate(callbacks=callbacks)
        expect_error("setContinuousStates in instantiated mode", lambda: me.dll.fmi2SetContinuousStates(ctypes.c_void_p(me.component), (ctypes.c_double * 1)(0.0), ctypes.c_size_t(1)))
        me.setupExperiment(startTime=0.0)
        me.enterInitializationMode()
        me.exitInitializationMode()
        expect_error("doStep on Model Exchange", lambda: me.dll.fmi2DoStep(ctypes.c_void_p(me.component), ctypes.c_double(0.0), ctypes.c_double(DT), ctypes.c_int(0)))
        me.terminate()
        me.freeInstance()
    shutil.rmtree(unzipped, ignore_errors=True)


def extreme_values(path, fmi):
    """qcm's extreme parameter values, as `--set` judges them, and a run that overflows."""
    from fmpy import instantiate_fmu
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    messages = []
    if fmi == 3:
        def logger(env, status, category, message):
            messages.append((status, message.decode()))
    else:
        def logger(env, name, status, category, message):
            messages.append((status, message.decode()))
    # The premises, from the CLI: ks = -5 refused, cs = -100 accepted with a warning, and
    # ks = 1e308 with ms = 1 accepted.
    model = f"{ROOT}/models/qcm.sprung"
    refused = subprocess.run([SPRUNG, "derive", model, "--set", "ks=-5"], capture_output=True, text=True)
    warned = subprocess.run([SPRUNG, "derive", model, "--set", "cs=-100"], capture_output=True, text=True)
    large = subprocess.run([SPRUNG, "derive", model, "--numeric", "--set", "ks=1e308", "--set", "ms=1"],
                           capture_output=True, text=True)
    check(refused.returncode == 1 and warned.returncode == 0 and "warning" in warned.stderr
          and large.returncode == 0,
          f"FMI {fmi}: sprung --set refuses ks=-5 ({refused.returncode}), accepts cs=-100 with a warning "
          f"({warned.returncode}) and ks=1e308 with ms=1 ({large.returncode})")

    fmu = instantiate_fmu(extract(path), md, fmi_type="CoSimulation", logger=logger)
    get, set_ = (fmu.getFloat64, fmu.setFloat64) if fmi == 3 else (fmu.getReal, fmu.setReal)
    before = len(messages)
    try:
        set_([vr["ks"]], [-5.0])
        status = 0
    except FMICallException as e:
        status = e.status
    logged = [m for s, m in messages[before:] if s == 3]
    check(status == 3 and get([vr["ks"]])[0] == 21000.0
          and any("parameter `ks` = -5" in m and "negative stiffness" in m for m in logged),
          f"FMI {fmi}: ks = -5 refused with status {status}, ks kept at {get([vr['ks']])[0]}, logged {logged}")
    set_([vr["cs"]], [-100.0])
    check(get([vr["cs"]])[0] == -100.0, f"FMI {fmi}: cs = -100 accepted, as by --set")
    # Far up and moving up fast: the step's new state overflows.
    set_([vr[n] for n in ("xs", "xu", "xs'", "xu'")], [1.7976e308, 1.7976e308, 1e308, 1e308])
    if fmi == 2:
        fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    before = len(messages)
    try:
        fmu.doStep(0.0, DT)
        status = 0
    except FMICallException as e:
        status = e.status
    logged = [m for s, m in messages[before:] if s == 3]
    check(status == 3 and get([0])[0] == 0.0 and get([vr["xs"]])[0] == 1.7976e308
          and any("the state `xs` is inf" in m for m in logged),
          f"FMI {fmi}: an overflowing step is refused (status {status}) and not taken, logged {logged}")
    fmu.terminate()
    fmu.freeInstance()

    before = len(messages)
    try:
        r = run(path, "ModelExchange", {"y": 0.0}, 0.01, {"ks": 1e308, "ms": 1.0, "xs": 2.0}, logger)
        outcome = f"no error: {len(r)} samples, body_acc {r['body_acc'][:3]}"
    except FMICallException as e:
        outcome = f"{e.function} status {e.status}"
    logged = [m for s, m in messages[before:] if s == 3]
    check(outcome.endswith("status 3") and any(" is -inf: the model overflows" in m for m in logged),
          f"FMI {fmi}: Model Exchange with ks = 1e308, ms = 1, xs = 2 m: {outcome}, logged {logged[:2]}")


def variable_step(path, fmi, model, road, inputs):
    """Co-Simulation with a communication step that changes at every step (re-discretised
    each time): at t = 2k ms, after the steps h and 2 ms - h, the state is the ZOH
    reference's (exact for a held input, whatever the steps)."""
    from fmpy import instantiate_fmu
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    units = {v.name: v.unit for v in md.modelVariables}
    names, ref = reference(model, road, 0.2)
    fmu = instantiate_fmu(extract(path), md, fmi_type="CoSimulation")
    get, set_ = (fmu.getFloat64, fmu.setFloat64) if fmi == 3 else (fmu.getReal, fmu.setReal)
    set_([vr[k] for k in inputs], list(inputs.values()))
    if fmi == 2:
        fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    t, rows = 0.0, [get([vr[n] for n in names[1:]])]
    splits = [0.5e-3, 1.3e-3, 1e-3, 0.2e-3, 1.9e-3]
    for k in range(100):
        h = splits[k % len(splits)]
        fmu.doStep(t, h)
        t += h
        fmu.doStep(t, 2e-3 - h)
        t = 2e-3 * (k + 1)
        rows.append(get([vr[n] for n in names[1:]]))
    fmu.terminate()
    fmu.freeInstance()
    got = np.array(rows)
    want = ref[::2][: len(got), 1:]
    scale = {}
    for j, n in enumerate(names[1:]):
        scale[units[n]] = max(scale.get(units[n], 0.0), np.max(np.abs(want[:, j])))
    e = max(np.max(np.abs(got[:, j] - want[:, j])) / scale[units[n]] for j, n in enumerate(names[1:]))
    check(len(got) == len(want) and e < 1e-9,
          f"FMI {fmi} {model}: variable communication steps against sprung simulate: {e:.1e}")
    return e


def tunable(path, fmi, model, inputs, pname, pvalue):
    """A parameter changed between steps acts at once (the cached discretisation is made
    again): run A changes it after 100 steps; run B starts from A's state at that time with
    the new value; the two agree for the next 100 steps."""
    from fmpy import instantiate_fmu
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    states = [v.derivative.valueReference for v in md.modelVariables if v.derivative is not None]
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    runs = []
    for _ in range(2):
        fmu = instantiate_fmu(extract(path), md, fmi_type="CoSimulation")
        get, set_ = (fmu.getFloat64, fmu.setFloat64) if fmi == 3 else (fmu.getReal, fmu.setReal)
        set_([vr[k] for k in inputs], list(inputs.values()))
        runs.append((fmu, get, set_))
    (a, get_a, set_a), (b, get_b, set_b) = runs
    for f in (a, b):
        if fmi == 2:
            f.setupExperiment(startTime=0.0)
    a.enterInitializationMode()
    a.exitInitializationMode()
    for k in range(100):
        a.doStep(k * DT, DT)
    set_a([vr[pname]], [pvalue])
    set_b([vr[pname]], [pvalue])  # first: a parameter change keeps the physical state
    set_b(states, get_a(states))
    b.enterInitializationMode()
    b.exitInitializationMode()
    worst = 0.0
    for k in range(100):
        a.doStep((100 + k) * DT, DT)
        b.doStep(k * DT, DT)
        ya, yb = np.array(get_a(outputs)), np.array(get_b(outputs))
        worst = max(worst, np.max(np.abs(ya - yb)) / max(np.max(np.abs(ya)), 1e-300))
    for f in (a, b):
        f.terminate()
        f.freeInstance()
    check(worst < 1e-12, f"FMI {fmi} {model}: {pname} changed between steps acts at once ({worst:.1e})")
    return worst


def held_continuity(path, fmi):
    """Changing the tyre damping mid-run keeps the physical wheel velocity: the held state
    x~ = x - B_v y moves by (B_v,old - B_v,new) y, here (cu_old - cu_new) / mu * y."""
    from fmpy import instantiate_fmu
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = instantiate_fmu(extract(path), md, fmi_type="CoSimulation")
    get, set_ = (fmu.getFloat64, fmu.setFloat64) if fmi == 3 else (fmu.getReal, fmu.setReal)
    set_([vr["y"]], [0.1])
    if fmi == 2:
        fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    for k in range(10):
        fmu.doStep(k * DT, DT)
    before = get([vr["xu'~"]])[0]
    set_([vr["cu"]], [900.0])
    after = get([vr["xu'~"]])[0]
    fmu.terminate()
    fmu.freeInstance()
    want = (300.0 - 900.0) / 50.0 * 0.1
    check(abs((after - before) - want) < 1e-12,
          f"FMI {fmi}: a damping change keeps the physical velocity (held state moved {after - before:.6g}, expected {want:.6g})")


def jacobian(path, fmi, model):
    """The directional derivatives are the exact held-form matrices from `sprung derive
    --numeric`: A, B_h = B_y + A B_v (B_f for actuators), C, D_h = D_y + C B_v."""
    from fmpy import instantiate_fmu
    md = read_model_description(path)
    d = json.loads(sprung("derive", "--numeric", "--format", "json", f"{ROOT}/models/{model}.sprung").stdout)
    a, b, c, dd = (np.array(d[k]) for k in ("A", "B", "Cy", "Dy"))
    cols = d["state_inputs"]
    inputs = [v for v in md.modelVariables if v.causality == "input"]
    bh = np.zeros((a.shape[0], len(inputs)))
    dh = np.zeros((c.shape[0], len(inputs)))
    for k, v in enumerate(inputs):
        j = cols.index(v.name)
        bh[:, k], dh[:, k] = b[:, j], dd[:, j]
        if v.name.endswith("'"):
            # A road velocity: the held state's derivative does not read it, the outputs do.
            bh[:, k] = 0.0
        elif v.name + "'" in cols:
            jv = cols.index(v.name + "'")
            bh[:, k] += a @ b[:, jv]
            dh[:, k] += c @ b[:, jv]
    want = np.block([[a, bh], [c, dh]])
    states = [v.derivative.valueReference for v in md.modelVariables if v.derivative is not None]
    ders = [v.valueReference for v in md.modelVariables if v.derivative is not None]
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    knowns = states + [v.valueReference for v in inputs]
    fmu = instantiate_fmu(extract(path), md, fmi_type="ModelExchange")
    if fmi == 2:
        fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    got = np.array([fmu.getDirectionalDerivative(ders + outputs, [k], [1.0]) for k in knowns]).T
    # A seed along two knowns at once is the sum of the columns (the maps are linear).
    two = fmu.getDirectionalDerivative(ders + outputs, knowns[:2], [2.0, -3.0])
    fmu.exitInitializationMode()
    fmu.terminate()
    fmu.freeInstance()
    # ModelStructure names every known a row depends on (at these values, at least).
    deps = {u.variable.valueReference: {v.valueReference for v in u.dependencies}
            for u in md.outputs + md.derivatives}
    missing = [(r, k) for i, r in enumerate(ders + outputs) for j, k in enumerate(knowns)
               if want[i, j] != 0.0 and k not in deps[r]]
    check(not missing, f"FMI {fmi} {model}: dependencies in ModelStructure cover the non-zeros ({missing[:3]} missing)")
    e = np.max(np.abs(got - want)) / np.max(np.abs(want))
    e2 = np.max(np.abs(np.array(two) - (2.0 * want[:, 0] - 3.0 * want[:, 1]))) / np.max(np.abs(want))
    check(e < 1e-12 and e2 < 1e-12,
          f"FMI {fmi} {model}: directional derivatives are [[A, B_h], [C, D_h]] to {max(e, e2):.1e}")


def reference_nl(file, road, duration):
    """`sprung simulate` of a nonlinear model at a tight tolerance: the samples and the summary
    (the elements' active intervals)."""
    args = ["simulate", file, "--road", road, "--rtol", "1e-12",
            "--dt", str(DT), "--duration", str(duration)]
    rows = list(csv.reader(io.StringIO(sprung(*args).stdout)))
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    summary = json.loads(sprung(*args, "--format", "json").stdout)["summary"]
    return rows[0], data, summary


def on_grid(result):
    """The samples of a result at the output grid (FMPy adds a row before and after each event)."""
    t = result["time"]
    keep = np.abs(t / DT - np.round(t / DT)) < 1e-6
    _, first = np.unique(np.round(t[keep] / DT), return_index=True)
    return result[keep][first]


def nonlinear(path, fmi, model, file, road, inputs, duration, n_events):
    """A nonlinear FMU against `sprung simulate`: Model Exchange with state events, and
    Co-Simulation at 1 ms. Returns (ME error, worst event time error, CS error)."""
    md = read_model_description(path)
    units = {v.name: v.unit for v in md.modelVariables}
    names, ref, summary = reference_nl(file, road, duration)
    me = run(path, "ModelExchange", inputs, duration)
    e_me, w_me = error(on_grid(me), names, ref, units)
    check(e_me < 1e-6, f"FMI {fmi} {model} {road}: Model Exchange (CVode, state events) against sprung simulate: {e_me:.1e} ({w_me})")
    t = me["time"]
    events = t[np.abs(t / DT - np.round(t / DT)) > 1e-6]
    want = sorted({x for e in summary["elements"] for iv in e["intervals_s"] for x in iv
                   if 0.0 < x < duration})
    worst = max(np.min(np.abs(events - x)) if len(events) else float("inf") for x in want)
    check(len(want) == n_events and worst < 1e-5,
          f"FMI {fmi} {model} {road}: the {len(want)} lift-off and stop times are Model Exchange events to {worst:.1e} s")
    cs = run(path, "CoSimulation", inputs, duration)
    e_cs, w_cs = error(cs, names, ref, units)
    check(e_cs < 1e-4, f"FMI {fmi} {model} {road}: Co-Simulation at 1 ms against sprung simulate: {e_cs:.1e} ({w_cs})")
    from fmpy import instantiate_fmu
    messages = []
    if fmi == 3:
        def logger(env, status, category, message):
            messages.append(message.decode())
    else:
        def logger(env, name, status, category, message):
            messages.append(message.decode())
    fmu = instantiate_fmu(extract(path), md, fmi_type="ModelExchange", logger=logger)
    if fmi == 2:
        fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    der = next(v for v in md.modelVariables if v.derivative is not None).valueReference
    state = next(v for v in md.modelVariables if v.derivative is not None).derivative.valueReference
    try:
        fmu.getDirectionalDerivative([der], [state], [1.0])
        status = 0
    except FMICallException as e:
        status = e.status
    check(status == 3 and any("providesDirectionalDerivative" in m for m in messages),
          f"FMI {fmi} {model}: no directional derivatives for a nonlinear model (status {status}, {messages})")
    fmu.exitInitializationMode()
    fmu.terminate()
    fmu.freeInstance()
    return e_me, worst, e_cs


def fmu_state(path, fmi, inputs):
    """FMU state get/set in Co-Simulation: 50 steps, the state taken, 50 steps recorded, the
    state set back, the same 50 steps again, then the state serialised, freed, de-serialised
    and set, the same 50 steps a third time: the same outputs bit for bit (and they moved)."""
    from fmpy import instantiate_fmu
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    fmu = instantiate_fmu(extract(path), md, fmi_type="CoSimulation")
    get, set_ = (fmu.getFloat64, fmu.setFloat64) if fmi == 3 else (fmu.getReal, fmu.setReal)
    set_([vr[k] for k in inputs], list(inputs.values()))
    if fmi == 2:
        fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    for k in range(50):
        fmu.doStep(k * DT, DT)
    state = fmu.getFMUState() if fmi == 3 else fmu.getFMUstate()
    at = get(outputs)

    def fifty():
        rows = []
        for k in range(50, 100):
            fmu.doStep(k * DT, DT)
            rows.append(get(outputs))
        return rows
    first = fifty()
    (fmu.setFMUState if fmi == 3 else fmu.setFMUstate)(state)
    back = get(outputs) == at and get([0])[0] == 50 * DT
    second = fifty()
    # Serialised, freed, de-serialised into a new state: the same run again.
    blob = fmu.serializeFMUState(state) if fmi == 3 else fmu.serializeFMUstate(state)
    (fmu.freeFMUState if fmi == 3 else fmu.freeFMUstate)(state)
    state = fmu.deserializeFMUState(blob) if fmi == 3 else fmu.deSerializeFMUstate(blob)
    (fmu.setFMUState if fmi == 3 else fmu.setFMUstate)(state)
    third = fifty()
    (fmu.freeFMUState if fmi == 3 else fmu.freeFMUstate)(state)
    fmu.terminate()
    fmu.freeInstance()
    check(back and first == second == third and first[-1] != at,
          f"FMI {fmi} {md.modelName}: FMU state set back (and serialised, {len(blob)} bytes) gives the same run bit for bit ({back}, {first == second}, {first == third})")


def road_velocity(path, fmi):
    """qcm-tyre-damping's outputs read the road velocity input y': after 20 steps on a 0.1 m
    road moving at 0.3 m/s, every output is `Cy x + Dy u` of `sprung derive --numeric` at the
    physical state x = x~ + B_v y and u = [y, y'] (to 1e-12 of the largest output), the
    term Dy y' (the tyre's damping force cu y') being more than 1 % of the tyre force."""
    from fmpy import instantiate_fmu
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    check(inputs == ["y", "y'"], f"FMI {fmi} qcm-tyre-damping: the road velocity is an input ({inputs})")
    d = json.loads(sprung("derive", "--numeric", "--format", "json", f"{ROOT}/models/qcm-tyre-damping.sprung").stdout)
    b, c, dd = (np.array(d[k]) for k in ("B", "Cy", "Dy"))
    cols = d["state_inputs"]
    fmu = instantiate_fmu(extract(path), md, fmi_type="CoSimulation")
    get, set_ = (fmu.getFloat64, fmu.setFloat64) if fmi == 3 else (fmu.getReal, fmu.setReal)
    y, yd = 0.1, 0.3
    set_([vr["y"], vr["y'"]], [y, yd])
    if fmi == 2:
        fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    for k in range(20):
        fmu.doStep(k * DT, DT)
    states = [v for v in md.modelVariables if v.derivative is not None]
    held = np.array(get([v.derivative.valueReference for v in states]))
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    got = np.array(get([v.valueReference for v in outputs]))
    fmu.terminate()
    fmu.freeInstance()
    u = np.zeros(len(cols))
    u[cols.index("y")], u[cols.index("y'")] = y, yd
    x = held + b[:, cols.index("y'")] * y
    want = c @ x + dd @ u
    rate = dd[:, cols.index("y'")] * yd
    e = np.max(np.abs(got - want)) / np.max(np.abs(want))
    tyre = [v.name for v in outputs].index("tyre_force")
    share = abs(rate[tyre]) / abs(want[tyre])
    check(e < 1e-12 and share > 0.01,
          f"FMI {fmi} qcm-tyre-damping: outputs include the road velocity ({e:.1e} from Cy x + Dy u; cu y' is {100 * share:.1f} % of the tyre force)")
    return e


def readme_example(out):
    """The README's FMPy example runs on `sprung fmu models/fcm.sprung --out fcm.fmu` and prints
    the peak that `sprung simulate` gives."""
    text = open(os.path.join(ROOT, "README.md")).read()
    section = text[text.index("## FMUs for"):]
    code = section[section.index("```python") + len("```python"):]
    code = code[: code.index("```")]
    sprung("fmu", f"{ROOT}/models/fcm.sprung", "--out", os.path.join(out, "fcm.fmu"), "--force")
    r = subprocess.run([sys.executable, "-c", code], cwd=out, capture_output=True, text=True)
    names, ref = reference("fcm", "step:0.1", 2.0, ["kf=26000"])
    peak = np.max(ref[:, names.index("body_acc")])
    want = f"peak body acceleration {peak:.3f} m/s^2"
    check(r.returncode == 0 and r.stdout.strip() == want,
          f"README example prints {r.stdout.strip()!r} {r.stderr.strip()} (sprung simulate: {want!r})")


def main():
    global SPRUNG
    SPRUNG, out = sys.argv[1], sys.argv[2]
    os.makedirs(out, exist_ok=True)
    figures = []
    nl_figures = []
    readme_example(out)
    for fmi in (3, 2):
        exported = {}
        for model, road, inputs, duration, (pname, pvalue) in CASES:
            path = os.path.join(out, f"{model}-fmi{fmi}.fmu")
            if model not in exported:
                t0 = time.time()
                sprung("fmu", f"{ROOT}/models/{model}.sprung", "--out", path, "--fmi", str(fmi), "--force")
                exported[model] = time.time() - t0
                problems = validate_fmu(path)
                check(problems == [], f"FMI {fmi} {model}: validate_fmu: {problems or 'no problem'}")
                jacobian(path, fmi, model)
                bad_calls(path, fmi)
                variable_step(path, fmi, model, road, inputs)
                tunable(path, fmi, model, inputs, pname, pvalue)
                if model == "qcm-tyre-damping":
                    held_continuity(path, fmi)
                if model == "qcm":
                    extreme_values(path, fmi)
            units = {v.name: v.unit for v in read_model_description(path).modelVariables}
            names, ref = reference(model, road, duration)
            cs = run(path, "CoSimulation", inputs, duration)
            e_cs, w_cs = error(cs, names, ref, units)
            check(e_cs < 1e-9, f"FMI {fmi} {model} {road}: Co-Simulation against sprung simulate: {e_cs:.1e} ({w_cs})")
            me = run(path, "ModelExchange", inputs, duration)
            e_me, w_me = error(me, names, ref, units)
            check(e_me < 1e-6, f"FMI {fmi} {model} {road}: Model Exchange (CVode) against sprung simulate: {e_me:.1e} ({w_me})")
            names_p, ref_p = reference(model, road, duration, [f"{pname}={pvalue}"])
            cs_p = run(path, "CoSimulation", inputs, duration, {pname: pvalue})
            e_p, w_p = error(cs_p, names_p, ref_p, units)
            moved, _ = error(cs_p, names, ref, units)
            check(e_p < 1e-9 and moved > 1e-3,
                  f"FMI {fmi} {model} {road}: start_values {pname}={pvalue} against --set: {e_p:.1e} ({w_p}); "
                  f"{moved:.1e} away from the default run")
            figures.append((fmi, model, road, e_cs, e_me, e_p, exported[model]))
            if model == "qcm-tyre-damping" and road == "step:0.1":
                road_velocity(path, fmi)
            fmu_state(path, fmi, inputs)
        for model, file, road, inputs, duration, n_events in NL_CASES:
            path = os.path.join(out, f"{model}-fmi{fmi}.fmu")
            sprung("fmu", file, "--out", path, "--fmi", str(fmi), "--force")
            problems = validate_fmu(path)
            check(problems == [], f"FMI {fmi} {model}: validate_fmu: {problems or 'no problem'}")
            fmu_state(path, fmi, inputs)
            nl_figures.append((fmi, model, road, *nonlinear(path, fmi, model, file, road, inputs, duration, n_events)))
    print("\nFMI  model             road                      CS error  ME error  start_values  export s")
    for fmi, model, road, e_cs, e_me, e_p, t in figures:
        print(f"{fmi}.0  {model:17} {road:25} {e_cs:8.1e}  {e_me:8.1e}  {e_p:12.1e}  {t:7.2f}")
    print("\nFMI  nonlinear model       road        ME error  event times  CS error (1 ms)")
    for fmi, model, road, e_me, e_t, e_cs in nl_figures:
        print(f"{fmi}.0  {model:19} {road:11} {e_me:8.1e}  {e_t:9.1e} s  {e_cs:8.1e}")
    if failures:
        print(f"\n{len(failures)} check(s) failed", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
