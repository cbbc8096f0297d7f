"""Reference for road edges under a damped tyre that lifts off: SciPy solve_ivp on the
quarter car of qcm-damped-liftoff.sprung, its equations written here by hand from that
file (not from sprung's derivation), over ramps of decreasing length and over the exact
step, for step down, step up, pothole, cleat and a step up under a wheel in the air.

Model (deviations from static equilibrium under gravity, z up, compression positive):
  state x = [xs, xu, vs, vu] (body, wheel), road y(t) and its rate y'(t)
  d = xu - xs, v = vu - vs                     suspension compression and its rate
  Fs = ks d + damper(v) + k_bump max(0, d - gap_bump)
       damper(v) = c_comp v (v > 0), c_reb v (v <= 0)
  F0 = (ms + mu) g                             static tyre load
  P  = F0 + kt (y - xu) + ct (y' - vu)         Ft = max(0, P): the contact force
  ms xs'' = Fs,  mu xu'' = -Fs + Ft - F0

Roads (speed 10 m/s, wheel at x = v t): a list of edges (x_i, dh_i). A ramp of length
eps (m) rises by dh_i linearly over [x_i, x_i + eps]; the exact step (eps = 0) jumps.
The step's rule, derived by hand as the limit of the ramps: over a ramp of duration tau
the tyre's rate is dh / tau + O(1), so P = ct dh / tau + O(1) and its impulse
integral max(0, P) dt -> max(0, ct dh): the wheel's velocity jumps by
max(0, ct dh) / mu (a push on a step up, whether or not the wheel touched the road; no
pull on a step down), positions do not jump.

Integration: DOP853, rtol 1e-10, atol 1e-12 (and a rerun at rtol 1e-12, atol 1e-14 to
measure the reference's own error), with every branch frozen between events: the
integration restarts at each road knot and at each zero of a switching function (P,
v, d - gap_bump), located by solve_ivp's terminal events, so no step straddles a kink.
Samples on t_k = k dt (dt = 1 ms) are right limits (a sample at an edge is after it).

Writes road_edges.json beside this file (deterministic: same bytes on a rerun).
Rerun: python3 -m venv target/scipy-venv && target/scipy-venv/bin/pip install numpy scipy
       target/scipy-venv/bin/python analysis/tests/data/road_edges.py
"""
import json
import os
import re
import sys

import numpy as np
from scipy.integrate import solve_ivp

HERE = os.path.dirname(os.path.abspath(__file__))
MODEL = "qcm-damped-liftoff.sprung"


def read_params():
    """The parameters' default values from the model file (numbers only)."""
    text = open(os.path.join(HERE, MODEL)).read()
    out = {}
    for m in re.finditer(r"^param\s+(\w+)\s*:[^=]*=\s*([-0-9.eE+]+)\s*;", text, re.M):
        out[m.group(1)] = float(m.group(2))
    return out


P = read_params()
SPEED = 10.0
DT = 1e-3
T_END = 0.4
STORE_EVERY = 5          # stored samples every 5 ms; peaks over every 1 ms sample
EPSILONS = [1e-3, 1e-4, 1e-5]
TOL = dict(rtol=1e-10, atol=1e-12)
TOL_FINE = dict(rtol=1e-12, atol=1e-14)

# name: edges (x, dh), m
CASES = {
    "step_down": [(0.1, -0.04)],
    "step_up": [(0.1, 0.04)],
    "pothole": [(0.1, -0.04), (0.25, 0.04)],
    "pothole_long": [(0.1, -0.04), (0.6, 0.04)],
    "cleat": [(0.1, 0.04), (0.4, -0.04)],
    # Down 40 mm, then up 10 mm 5 ms later under the wheel still in the air (its gap is
    # about 39 mm): the law pushes with ct dh all the same.
    "stairs_in_air": [(0.1, -0.04), (0.15, 0.01)],
}

F0 = (P["ms"] + P["mu"]) * P["g"]


def road(edges, eps, t):
    """y, y' at time t (right-continuous)."""
    x = SPEED * t
    y = yd = 0.0
    for xe, dh in edges:
        if eps == 0.0:
            if x >= xe:
                y += dh
        else:
            s = (x - xe) / eps
            if s >= 1.0:
                y += dh
            elif s >= 0.0:
                y += dh * s
                yd += dh / eps * SPEED
    return y, yd


def knots(edges, eps):
    """Times where the road is not smooth."""
    out = set()
    for xe, _ in edges:
        out.add(xe / SPEED)
        if eps > 0.0:
            out.add((xe + eps) / SPEED)
    return sorted(t for t in out if 0.0 < t < T_END)


def switches(x, y, yd):
    xs, xu, vs, vu = x
    return np.array([
        F0 + P["kt"] * (y - xu) + P["ct"] * (yd - vu),   # tyre: contact when > 0
        vu - vs,                                          # damper: compression when > 0
        (xu - xs) - P["gap_bump"],                        # stop: engaged when > 0
    ])


def rhs_mode(x, y, yd, mode):
    xs, xu, vs, vu = x
    d, v = xu - xs, vu - vs
    contact, comp, engaged = mode
    fs = P["ks"] * d + (P["c_comp"] if comp else P["c_reb"]) * v
    if engaged:
        fs += P["k_bump"] * (d - P["gap_bump"])
    ft = F0 + P["kt"] * (y - xu) + P["ct"] * (yd - vu) if contact else 0.0
    return np.array([vs, vu, fs / P["ms"], (-fs + ft - F0) / P["mu"]]), ft


def simulate(edges, eps, tol):
    """Returns grid samples, airborne intervals."""
    cuts = [0.0] + knots(edges, eps) + [T_END]
    grid = np.arange(int(round(T_END / DT)) + 1) * DT
    samples = {k: np.full(len(grid), np.nan) for k in
               ("xs", "xu", "vs", "vu", "body_acc", "travel", "tyre_load")}
    x = np.zeros(4)
    air = []          # airborne intervals
    t_off = None
    contact_prev = True
    for ta, tb in zip(cuts[:-1], cuts[1:]):
        if ta > 0.0 and eps == 0.0:
            # The exact step: the derived jump of the wheel's velocity.
            y0, _ = road(edges, eps, ta - 1e-12)
            y1, _ = road(edges, eps, ta)
            dh = y1 - y0
            x[3] += max(0.0, P["ct"] * dh) / P["mu"]
        tm = 0.5 * (ta + tb)
        # The road on this piece: y linear, y' constant (read at its middle).
        y_mid, yd = road(edges, eps, tm)

        def yr(t):
            return y_mid + yd * (t - tm)

        t = ta
        mode = tuple(bool(g > 0.0) for g in switches(x, yr(t), yd))
        if not x.any() and y_mid == 0.0 and yd == 0.0:
            # At rest on a flat road: the solution is x = 0 (and every switch of the
            # damper is identically zero, which an event would report everywhere).
            for k, tk in enumerate(grid):
                if ta <= tk < tb:
                    for key in samples:
                        samples[key][k] = F0 if key == "tyre_load" else 0.0
            continue
        flips_at = None
        while True:
            if mode[0] != contact_prev:
                if not mode[0]:
                    t_off = t
                else:
                    air.append([t_off, t])
                contact_prev = mode[0]

            def f(tt, xx, mode=mode):
                return rhs_mode(xx, yr(tt), yd, mode)[0]

            evs = []
            for i in range(3):
                def ev(tt, xx, i=i):
                    return switches(xx, yr(tt), yd)[i]
                ev.terminal = True
                # Leave the current side only.
                ev.direction = -1.0 if mode[i] else 1.0
                evs.append(ev)
            sol = solve_ivp(f, (t, tb), x, method="DOP853", dense_output=True,
                            events=evs, **tol)
            assert sol.status >= 0, sol.message
            t1 = sol.t[-1]
            hit = [i for i in range(3) if len(sol.t_events[i]) > 0]
            # Grid samples in [t, t1) (the last piece also takes T_END).
            last = t1 >= T_END
            for k, tk in enumerate(grid):
                if tk >= t and (tk < t1 or (last and tk <= t1)) and np.isnan(samples["xs"][k]):
                    xk = sol.sol(tk)
                    dxk, ft = rhs_mode(xk, yr(tk), yd, mode)
                    samples["xs"][k], samples["xu"][k] = xk[0], xk[1]
                    samples["vs"][k], samples["vu"][k] = xk[2], xk[3]
                    samples["body_acc"][k] = dxk[2]
                    samples["travel"][k] = xk[0] - xk[1]
                    samples["tyre_load"][k] = ft
            x = sol.y[:, -1].copy()
            t = t1
            if not hit:
                break
            i = min(hit, key=lambda j: sol.t_events[j][0])
            # A switch found again where it was just flipped: no progress.
            assert flips_at != (t, i), (t, i)
            flips_at = (t, i)
            mode = tuple((not m) if j == i else m for j, m in enumerate(mode))
    if not contact_prev:
        air.append([t_off, T_END])
    assert not any(np.isnan(v).any() for v in samples.values())
    return grid, samples, air


def summary(grid, s, air):
    peaks = {}
    for k in ("xs", "xu", "travel", "body_acc", "tyre_load", "vu"):
        i = int(np.argmax(np.abs(s[k])))
        peaks[k] = [float(s[k][i]), float(grid[i])]
    idx = slice(0, None, STORE_EVERY)
    return {
        "airborne": air,
        "peaks": peaks,
        "samples": {"t": [float(v) for v in grid[idx]],
                    **{k: [float(v) for v in s[k][idx]]
                       for k in ("xs", "xu", "vu", "tyre_load")}},
    }


def main():
    out = {
        "model": MODEL,
        "params": P,
        "speed": SPEED,
        "dt": DT,
        "duration": T_END,
        "solver": {"method": "DOP853", **TOL, "branches": "frozen between events"},
        "rule": "exact step: vu += max(0, ct dh) / mu at each edge",
        "cases": {},
    }
    for name, edges in CASES.items():
        case = {"edges": [list(e) for e in edges], "variants": {}}
        runs = {}
        for eps in [0.0] + EPSILONS:
            grid, s, air = simulate(edges, eps, TOL)
            key = "step" if eps == 0.0 else "ramp_%g" % eps
            v = summary(grid, s, air)
            v["eps"] = eps
            # The reference's own error: the same run at the fine tolerance.
            _, s2, air2 = simulate(edges, eps, TOL_FINE)
            peak = {k: max(np.max(np.abs(s[k])), 1e-300) for k in s}
            v["self_error"] = {
                "relative_to_peak": max(float(np.max(np.abs(s[k] - s2[k])) / peak[k])
                                        for k in ("xs", "xu", "travel", "tyre_load")),
                "event_s": max([abs(a - b) for p, q in zip(air, air2)
                                for a, b in zip(p, q)] + [0.0]),
            }
            runs[key] = s
            case["variants"][key] = v
        # Each ramp against the step: largest difference of xu relative to its peak.
        pk = np.max(np.abs(runs["step"]["xu"]))
        case["ramp_vs_step_xu"] = {
            k: float(np.max(np.abs(runs[k]["xu"] - runs["step"]["xu"])) / pk)
            for k in runs if k != "step"}
        out["cases"][name] = case
        print(name, case["ramp_vs_step_xu"],
              [case["variants"][k]["self_error"] for k in case["variants"]],
              case["variants"]["step"]["airborne"], file=sys.stderr)
    with open(os.path.join(HERE, "road_edges.json"), "w") as fh:
        json.dump(out, fh, indent=1, sort_keys=True)
        fh.write("\n")


if __name__ == "__main__":
    main()
