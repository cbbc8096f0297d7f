"""Reference for every input driven by its own signal, nonlinear: SciPy solve_ivp on the
quarter car of qcm-active-liftoff.sprung (a tyre that lifts off, a bump stop, a force
actuator), its equations written here by hand from that file (not from sprung's
derivation), driven by a road profile in time, an actuator chirp and a nonzero initial
state.

Model (deviations from static equilibrium under gravity, z up, compression positive):
  state x = [xs, xu, vs, vu], road y(t), actuator force u(t) (pushes body and wheel apart)
  d = xu - xs, v = vu - vs                      suspension compression and its rate
  Fs = ks d + cs v + k_bump max(0, d - gap_bump)
  F0 = (ms + mu) g                              static tyre load
  P  = F0 + kt (y - xu)                         Ft = max(0, P): the contact force
  ms xs'' = Fs + u,  mu xu'' = -Fs - u + Ft - F0
  outputs xs, xu, body_acc = xs'', travel = xs - xu, tyre_load = Ft

Signals, as `sprung simulate` is given them:
  --road y=file:road_nl_t.csv             a profile in time (header t,z), linear, ends held
  --actuator u=chirp:a=1500,f0=1,f1=6      from 0 to the run's end (1 s)
  --x0 xs=0.01 --x0 xu=-0.005 --x0 "xs'=0.1" --x0 "xu'=-0.2"
The road drops 60 mm over 10 ms at 0.1 s: the wheel leaves the road, lands, and the
stop engages when the road rises again.

Integration: DOP853, rtol 1e-11, atol 1e-13 (and a rerun at rtol 1e-13, atol 1e-15 to
measure the reference's own error), with every branch frozen between events: the
integration restarts at each road knot and at each zero of a switching function (P,
d - gap_bump), located by solve_ivp's terminal events. Samples on t_k = k dt (dt 1 ms).

Writes inputs_nonlinear.json and road_nl_t.csv beside this file (deterministic).
Rerun: python3 -m venv target/inputs-venv && target/inputs-venv/bin/pip install scipy control
       target/inputs-venv/bin/python analysis/tests/data/inputs_nonlinear.py
"""
import json
import os
import re
import sys

import numpy as np
from scipy.integrate import solve_ivp

HERE = os.path.dirname(os.path.abspath(__file__))
MODEL = "qcm-active-liftoff.sprung"
DT = 1e-3
T_END = 1.0
STORE_EVERY = 2
ROAD_T = [(0.0, 0.0), (0.1, 0.0), (0.11, -0.06), (0.4, -0.06), (0.45, 0.03), (1.5, 0.03)]
CHIRP = dict(a=1500.0, f0=1.0, f1=6.0)
X0 = [0.01, -0.005, 0.1, -0.2]
TOL = dict(rtol=1e-11, atol=1e-13)
TOL_FINE = dict(rtol=1e-13, atol=1e-15)
KEYS = ("xs", "xu", "body_acc", "travel", "tyre_load")


def read_params():
    text = open(os.path.join(HERE, MODEL)).read()
    out = {}
    for m in re.finditer(r"^param\s+(\w+)\s*:[^=]*=\s*([-0-9.eE+]+)\s*;", text, re.M):
        out[m.group(1)] = float(m.group(2))
    return out


P = read_params()
F0 = (P["ms"] + P["mu"]) * P["g"]


def road(t):
    tt, zz = zip(*ROAD_T)
    return float(np.interp(t, tt, zz))


def force(t):
    k = (CHIRP["f1"] - CHIRP["f0"]) / T_END
    ph = 2.0 * np.pi * (CHIRP["f0"] * t + 0.5 * k * t * t)
    return CHIRP["a"] * np.sin(ph) if 0.0 <= t <= T_END else 0.0


def switches(x, y):
    xs, xu, _, _ = x
    return np.array([F0 + P["kt"] * (y - xu), (xu - xs) - P["gap_bump"]])


def rhs_mode(t, x, mode):
    xs, xu, vs, vu = x
    d, v = xu - xs, vu - vs
    contact, engaged = mode
    y, u = road(t), force(t)
    fs = P["ks"] * d + P["cs"] * v
    if engaged:
        fs += P["k_bump"] * (d - P["gap_bump"])
    ft = F0 + P["kt"] * (y - xu) if contact else 0.0
    return np.array([vs, vu, (fs + u) / P["ms"], (-fs - u + ft - F0) / P["mu"]]), ft


def simulate(tol):
    knots = [t for t, _ in ROAD_T if 0.0 < t < T_END]
    cuts = [0.0] + knots + [T_END]
    grid = np.arange(int(round(T_END / DT)) + 1) * DT
    s = {k: np.full(len(grid), np.nan) for k in KEYS}
    x = np.array(X0)
    events = {"tyre": [], "bump": []}
    for ta, tb in zip(cuts[:-1], cuts[1:]):
        t = ta
        mode = tuple(bool(g > 0.0) for g in switches(x, road(t + 1e-12)))
        while True:
            def f(tt, xx, mode=mode):
                return rhs_mode(tt, xx, mode)[0]

            evs = []
            for i in range(2):
                def ev(tt, xx, i=i):
                    return switches(xx, road(tt))[i]
                ev.terminal = True
                ev.direction = -1.0 if mode[i] else 1.0
                evs.append(ev)
            sol = solve_ivp(f, (t, tb), x, method="DOP853", dense_output=True,
                            events=evs, **tol)
            assert sol.status >= 0, sol.message
            t1 = sol.t[-1]
            last = t1 >= T_END
            for k, tk in enumerate(grid):
                if tk >= t and (tk < t1 or (last and tk <= t1)) and np.isnan(s["xs"][k]):
                    xk = sol.sol(tk)
                    dxk, ft = rhs_mode(tk, xk, mode)
                    s["xs"][k], s["xu"][k] = xk[0], xk[1]
                    s["body_acc"][k] = dxk[2]
                    s["travel"][k] = xk[0] - xk[1]
                    s["tyre_load"][k] = ft
            x = sol.y[:, -1].copy()
            t = t1
            hit = [i for i in range(2) if len(sol.t_events[i]) > 0]
            if not hit:
                break
            i = min(hit, key=lambda j: sol.t_events[j][0])
            events["tyre" if i == 0 else "bump"].append(float(t))
            mode = tuple((not m) if j == i else m for j, m in enumerate(mode))
    assert not any(np.isnan(v).any() for v in s.values())
    return grid, s, x, events


def main():
    with open(os.path.join(HERE, "road_nl_t.csv"), "w") as fh:
        fh.write("t,z\n")
        for t, z in ROAD_T:
            fh.write("%r,%r\n" % (t, z))
    grid, s, xf, ev = simulate(TOL)
    _, s2, xf2, ev2 = simulate(TOL_FINE)
    peak = {k: float(np.max(np.abs(s[k]))) for k in KEYS}
    self_err = max(float(np.max(np.abs(s[k] - s2[k]))) / peak[k] for k in KEYS)
    ev_err = max([abs(a - b) for k in ev for a, b in zip(ev[k], ev2[k])] + [0.0])
    out = {
        "model": MODEL,
        "params": P,
        "dt": DT,
        "duration": T_END,
        "road": "y=file:road_nl_t.csv",
        "actuator": "u=chirp:a=1500,f0=1,f1=6",
        "x0": {"xs": X0[0], "xu": X0[1], "xs'": X0[2], "xu'": X0[3]},
        "solver": {"method": "DOP853", **TOL, "branches": "frozen between events"},
        "self_error": {"relative_to_peak": self_err, "event_s": ev_err},
        "events": ev,
        "peak": peak,
        "store_every": STORE_EVERY,
        "samples": {k: [float(v) for v in s[k][::STORE_EVERY]] for k in KEYS},
        "final_state": [float(v) for v in xf],
    }
    print("self error", out["self_error"], "events", ev, file=sys.stderr)
    assert len(ev["tyre"]) >= 2 and len(ev["bump"]) >= 1, ev
    with open(os.path.join(HERE, "inputs_nonlinear.json"), "w") as fh:
        json.dump(out, fh, indent=1, sort_keys=True)
        fh.write("\n")


if __name__ == "__main__":
    main()
