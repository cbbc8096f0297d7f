"""Reference for every input driven by its own signal, linear: scipy.signal.lsim and
python-control's forced_response on the roll-plane half car of hcm-active.sprung, its
matrices written here by hand from that file (not from sprung's derivation), with two
road inputs of different profiles, an actuator driven by a chirp and a nonzero initial
state.

Model (deviations from static equilibrium, z up, ISO 8855: z = heave + y * roll):
  q = [x, phi, x1, x2], state [q; q'], inputs [y1, y2, u]
  zl = x + b1 phi, zr = x - b2 phi                 the body's mounts
  Fl = k1 (zl - x1) + c1 (zl' - x1')              left suspension, extension positive
  Fr = k2 (zr - x2) + c2 (zr' - x2')
  m x''    = -Fl - Fr + u                           u pushes the left mount and wheel apart
  Ix phi'' = -b1 Fl + b2 Fr + b1 u
  m1 x1''  =  Fl - u - kt (x1 - y1)
  m2 x2''  =  Fr - kt (x2 - y2)
  outputs x, phi, x1, x2, body_acc = x''

Signals, as `sprung simulate` is given them (speed 10 m/s):
  --road y1=harmonic:h=0.05,l=2,x0=3      (H/2)(1 - cos(2 pi s/L)), s = v t - 3 on [0, L]
  --road y2=file:road_t.csv               a profile in time (header t,z), linear, ends held
  --actuator u=chirp:a=300,f0=0.5,f1=12,t0=0.2,t1=2.5
  --x0 x=0.01 --x0 phi=-0.02 --x0 "phi'=0.1" --x0 "x1'=0.3"
Sampled at t_k = k dt (dt 1 ms, 3 s). ZOH: lsim(interp=False) (inputs held over each
step); FOH: lsim(interp=True) (linear between samples), and control.forced_response
(linear between samples) as a second FOH reference.

Writes inputs_linear.json and road_t.csv beside this file (deterministic).
Rerun: python3 -m venv target/inputs-venv && target/inputs-venv/bin/pip install scipy control
       target/inputs-venv/bin/python analysis/tests/data/inputs_linear.py
"""
import json
import os
import re

import numpy as np
from scipy import signal

HERE = os.path.dirname(os.path.abspath(__file__))
MODEL = "hcm-active.sprung"
SPEED = 10.0
DT = 1e-3
T_END = 3.0
STORE_EVERY = 5
ROAD_T = [(0.0, 0.0), (0.5, 0.0), (0.52, 0.03), (1.2, 0.03), (1.25, -0.02), (2.0, 0.0),
          (3.5, 0.0)]
CHIRP = dict(a=300.0, f0=0.5, f1=12.0, t0=0.2, t1=2.5)
X0 = {"x": 0.01, "phi": -0.02, "phi'": 0.1, "x1'": 0.3}
STATES = ["x", "phi", "x1", "x2", "x'", "phi'", "x1'", "x2'"]
OUTPUTS = ["x", "phi", "x1", "x2", "body_acc"]


def read_params():
    text = open(os.path.join(HERE, MODEL)).read()
    out = {}
    for m in re.finditer(r"^param\s+(\w+)\s*:[^=]*=\s*([-0-9.eE+]+)\s*;", text, re.M):
        out[m.group(1)] = float(m.group(2))
    return out


P = read_params()


def matrices():
    m, ix, m1, m2 = P["m"], P["Ix"], P["m1"], P["m2"]
    k1, k2, c1, c2, kt, b1, b2 = (P[k] for k in ("k1", "k2", "c1", "c2", "kt", "b1", "b2"))
    M = np.diag([m, ix, m1, m2])

    def stiff(a1, a2, t):
        return np.array([
            [a1 + a2, a1 * b1 - a2 * b2, -a1, -a2],
            [a1 * b1 - a2 * b2, a1 * b1 ** 2 + a2 * b2 ** 2, -a1 * b1, a2 * b2],
            [-a1, -a1 * b1, a1 + t, 0.0],
            [-a2, a2 * b2, 0.0, a2 + t],
        ])

    K = stiff(k1, k2, kt)
    C = stiff(c1, c2, 0.0)
    F = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, b1], [kt, 0.0, -1.0], [0.0, kt, 0.0]])
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((4, 4)), np.eye(4)], [-Mi @ K, -Mi @ C]])
    B = np.vstack([np.zeros((4, 3)), Mi @ F])
    Cy = np.vstack([np.hstack([np.eye(4), np.zeros((4, 4))]), A[4:5, :]])
    Dy = np.vstack([np.zeros((4, 3)), B[4:5, :]])
    return A, B, Cy, Dy


def y1(t):
    s = SPEED * t - 3.0
    h, l = 0.05, 2.0
    return np.where((s >= 0.0) & (s <= l), 0.5 * h * (1.0 - np.cos(2.0 * np.pi * s / l)), 0.0)


def y2(t):
    tt, zz = zip(*ROAD_T)
    return np.interp(t, tt, zz)


def chirp(t):
    c = CHIRP
    s = t - c["t0"]
    length = c["t1"] - c["t0"]
    k = (c["f1"] - c["f0"]) / length
    ph = 2.0 * np.pi * (c["f0"] * s + 0.5 * k * s * s)
    return np.where((s >= 0.0) & (s <= length), c["a"] * np.sin(ph), 0.0)


def main():
    with open(os.path.join(HERE, "road_t.csv"), "w") as fh:
        fh.write("t,z\n")
        for t, z in ROAD_T:
            fh.write("%r,%r\n" % (t, z))
    A, B, Cy, Dy = matrices()
    n = int(round(T_END / DT))
    t = np.arange(n + 1) * DT
    U = np.column_stack([y1(t), y2(t), chirp(t)])
    x0 = np.array([X0.get(s, 0.0) for s in STATES])
    sys_ = signal.StateSpace(A, B, Cy, Dy)
    _, yz, xz = signal.lsim(sys_, U, t, X0=x0, interp=False)
    _, yf, xf = signal.lsim(sys_, U, t, X0=x0, interp=True)
    out = {
        "model": MODEL,
        "params": P,
        "speed": SPEED,
        "dt": DT,
        "duration": T_END,
        "roads": ["y1=harmonic:h=0.05,l=2,x0=3", "y2=file:road_t.csv"],
        "actuator": "u=chirp:a=300,f0=0.5,f1=12,t0=0.2,t1=2.5",
        "x0": X0,
        "store_every": STORE_EVERY,
        "outputs": OUTPUTS,
        "states": STATES,
        "peak": {o: float(np.max(np.abs(yz[:, i]))) for i, o in enumerate(OUTPUTS)},
        "zoh": {o: [float(v) for v in yz[::STORE_EVERY, i]] for i, o in enumerate(OUTPUTS)},
        "foh": {o: [float(v) for v in yf[::STORE_EVERY, i]] for i, o in enumerate(OUTPUTS)},
        "zoh_final_state": [float(v) for v in xz[-1]],
        "foh_final_state": [float(v) for v in xf[-1]],
    }
    try:
        import control
        r = control.forced_response(control.ss(A, B, Cy, Dy), T=t, U=U.T, X0=x0,
                                    return_x=True)
        yc = np.asarray(r.outputs).T
        out["control_version"] = control.__version__
        out["control_vs_lsim_foh"] = float(max(
            np.max(np.abs(yc[:, i] - yf[:, i])) / out["peak"][o] for i, o in enumerate(OUTPUTS)))
        print("control.forced_response vs lsim (FOH), relative to peak:",
              out["control_vs_lsim_foh"])
    except ImportError:
        pass
    with open(os.path.join(HERE, "inputs_linear.json"), "w") as fh:
        json.dump(out, fh, indent=1, sort_keys=True)
        fh.write("\n")


if __name__ == "__main__":
    main()
