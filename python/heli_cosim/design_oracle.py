"""Independent numpy/scipy/slycot counterparts of the Rust design library (``crates/design``).

Used by ``python/tests/test_design_oracles.py`` as oracles and by ``heli_design --bench``
(``cargo xtask design --bench``) for the Python side of the benchmark. Nothing here calls the
Rust code.

Conventions (the same as the Rust side, restated):

- linear design model of the helicopter about theta = psi = 0, x = [theta, psi, theta', psi'],
  u = [V_p, V_y], y = [theta, psi]; J_Tp = J_p + m l^2, J_Ty = J_y + m l^2,
  A = [[0,0,1,0],[0,0,0,1],[0,0,-B_p/J_Tp,0],[0,0,0,-B_y/J_Ty]],
  B = [[0,0],[0,0],[K_pp/J_Tp, K_py/J_Tp],[K_yp/J_Ty, K_yy/J_Ty]], C = [I 0];
- closed loops have inputs [r, w, d] and outputs [y, u]; the plant sees u + w + d;
- PI-SFB + PIO controller: z' = r - y, u = Kp (r - y) + Ki z - K1 xh,
  xh' = A xh + B u + Lp (y - C xh) + E dh, dh' = Li (y - C xh), E = B;
- tuning objective: J = ||T_wu||_inf if every closed-loop pole has Re <= -1, else
  1000 + 1000 (a + 1) with a the spectral abscissa.

The closed loop is built here as a generic feedback interconnection of a plant and a controller
state-space model, not by writing out the 12 x 12 blocks as the Rust code does.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.optimize
import slycot

from heli_cosim.plant_oracle import PlantParams, linear_matrices

Array = npt.NDArray[np.float64]

POLE_BOUND = -1.0
PENALTY = 1e3


def design_model(params: PlantParams) -> tuple[Array, Array, Array]:
    """(A, B, C) of the linear design model (plant_oracle.linear_matrices) with the measured
    outputs [pitch, yaw]: states [pitch, yaw, pitch_rate, yaw_rate], inputs [V_p, V_y]."""
    a, b = linear_matrices(params)
    c = np.hstack([np.eye(2), np.zeros((2, 2))])
    return a, b, c


def heli_matrices(scale: float = 1.0) -> tuple[Array, Array, Array]:
    """(A, B, C) of the linear design model with the paper's ten physical parameters (eq. 9)
    multiplied by ``scale``."""
    return design_model(PlantParams().scaled(scale))


@dataclass(frozen=True)
class StateSpace:
    """x' = a x + b u, y = c x + d u."""

    a: Array
    b: Array
    c: Array
    d: Array


@dataclass(frozen=True)
class Controller:
    """A dynamic controller with inputs r (reference) and y (measurement), output u:
    xc' = a xc + b_r r + b_y y,  u = c xc + d_r r + d_y y."""

    a: Array
    b_r: Array
    b_y: Array
    c: Array
    d_r: Array
    d_y: Array


def close_loop(a: Array, b: Array, c: Array, k: Controller) -> StateSpace:
    """The feedback loop of the plant (a, b, c) (seeing u + w + d) with the controller ``k``,
    inputs [r, w, d], outputs [y, u], state [x, xc]."""
    m = b.shape[1]
    p = c.shape[0]
    nc = k.a.shape[0]
    n_r = k.d_r.shape[1]
    a_cl = np.block([[a + b @ k.d_y @ c, b @ k.c], [k.b_y @ c, k.a]])
    b_cl = np.block([[b @ k.d_r, b, b], [k.b_r, np.zeros((nc, 2 * m))]])
    c_cl = np.block([[c, np.zeros((p, nc))], [k.d_y @ c, k.c]])
    d_cl = np.block([[np.zeros((p, n_r + 2 * m))], [k.d_r, np.zeros((m, 2 * m))]])
    return StateSpace(a_cl, b_cl, c_cl, d_cl)


def pi_sfb_pio_controller(a: Array, b: Array, c: Array, k1: Array, kp: Array, ki: Array,
                          lp: Array, li: Array) -> Controller:
    """The PI-SFB + PIO controller as a state-space model, state [z, xh, dh]."""
    n, m = b.shape
    p = c.shape[0]
    kp_m, ki_m = np.diag(kp), np.diag(ki)
    e = b
    # u = Ki z - K1 xh + Kp r - Kp y, substituted into the observer equation.
    ac = np.block([
        [np.zeros((p, p)), np.zeros((p, n)), np.zeros((p, m))],
        [b @ ki_m, a - b @ k1 - lp @ c, e],
        [np.zeros((m, p)), -li @ c, np.zeros((m, m))],
    ])
    b_r = np.vstack([np.eye(p), b @ kp_m, np.zeros((m, p))])
    b_y = np.vstack([-np.eye(p), lp - b @ kp_m, li])
    cc = np.hstack([ki_m, -k1, np.zeros((m, m))])
    return Controller(ac, b_r, b_y, cc, kp_m, -kp_m)


def lqr_controller(n: int, m: int, p: int, k: Array) -> Controller:
    """u = -K (x - [r; 0]) as a static controller reading the full state: only valid with
    C = I, so the caller passes the state as the measurement (see :func:`lqr_loop`)."""
    s = np.vstack([np.eye(p), np.zeros((n - p, p))])
    empty = np.zeros((0, 0))
    return Controller(empty, np.zeros((0, p)), np.zeros((0, n)), np.zeros((m, 0)), k @ s, -k)


def lqr_loop(a: Array, b: Array, c: Array, k: Array) -> StateSpace:
    """LQR loop with inputs [r, w, d], outputs [y, u] (the controller measures the state)."""
    n, m = b.shape
    p = c.shape[0]
    full = close_loop(a, b, np.eye(n), lqr_controller(n, m, p, k))
    # The loop above outputs [x, u] and takes [r, w, d]; keep y = C x.
    c_out = np.vstack([c @ full.c[:n], full.c[n:]])
    d_out = np.vstack([c @ full.d[:n], full.d[n:]])
    return StateSpace(full.a, full.b, c_out, d_out)


def lqi_loop(a: Array, b: Array, c: Array, k: Array) -> StateSpace:
    """LQI loop u = -K_x x - K_z z, z' = r - y, from a controller with state z that reads x."""
    n, m = b.shape
    p = c.shape[0]
    kx, kz = k[:, :n], k[:, n:]
    ctrl = Controller(np.zeros((p, p)), np.eye(p), -c, -kz, np.zeros((m, p)), -kx)
    full = close_loop(a, b, np.eye(n), ctrl)
    c_out = np.vstack([c @ full.c[:n], full.c[n:]])
    d_out = np.vstack([c @ full.d[:n], full.d[n:]])
    return StateSpace(full.a, full.b, c_out, d_out)


def gains_from_vector(v: Array) -> tuple[Array, Array, Array, Array, Array]:
    """K1 (2x4), kp, ki, Lp (4x2), Li (2x2) from the 24-vector (rows of K1, kp, ki, rows of Lp,
    rows of Li)."""
    return (v[0:8].reshape(2, 4), v[8:10], v[10:12], v[12:20].reshape(4, 2), v[20:24].reshape(2, 2))


def hinf_ab13dd(sys: StateSpace) -> tuple[float, float]:
    """(||G||_inf, peak frequency) by slycot ``ab13dd`` (continuous, E = I)."""
    n, m = sys.b.shape
    p = sys.c.shape[0]
    gpeak, fpeak = slycot.ab13dd("C", "I", "N", "D", n, m, p, sys.a, np.eye(n), sys.b, sys.c,
                                 sys.d, 1e-10)
    return float(gpeak), float(fpeak)


def pi_sfb_pio_loop(v: Array, plant: tuple[Array, Array, Array]) -> StateSpace:
    """The PI-SFB + PIO closed loop of the 24 gains ``v`` on ``plant`` = (A, B, C)."""
    a, b, c = plant
    return close_loop(a, b, c, pi_sfb_pio_controller(a, b, c, *gains_from_vector(v)))


def t_wu(cl: StateSpace) -> StateSpace:
    """The channel w -> u of a loop with inputs [r, w, d] and outputs [y, u] (2 each)."""
    return StateSpace(cl.a, cl.b[:, 2:4], cl.c[2:4], cl.d[2:4, 2:4])


def objective(v: Array, plant: tuple[Array, Array, Array]) -> float:
    """The penalised tuning objective (see the module docstring)."""
    cl = pi_sfb_pio_loop(v, plant)
    abscissa = float(np.max(np.linalg.eigvals(cl.a).real))
    if abscissa > POLE_BOUND:
        return PENALTY + PENALTY * (abscissa - POLE_BOUND)
    return hinf_ab13dd(t_wu(cl))[0]


def fminsearch_simplex(x0: Array) -> Array:
    """fminsearch's initial simplex: x0 and x0 with one coordinate scaled by 1.05 (0.00025 if 0)."""
    vertices = [x0.copy()]
    for j in range(x0.size):
        y = x0.copy()
        y[j] = 1.05 * y[j] if y[j] != 0.0 else 0.00025
        vertices.append(y)
    return np.array(vertices)


def bench(x0: Array) -> tuple[int, float, float, float]:
    """One Nelder-Mead run with fminsearch's defaults: (evaluations, seconds, best value, CPU
    seconds of the process)."""
    plant = heli_matrices()
    n = x0.size
    start, cpu = time.perf_counter(), time.process_time()
    res = scipy.optimize.minimize(
        objective, x0, args=(plant,), method="Nelder-Mead",
        options={"maxfev": 200 * n, "maxiter": 200 * n, "xatol": 1e-4, "fatol": 1e-4,
                 "initial_simplex": fminsearch_simplex(x0), "adaptive": False},
    )
    return (int(res.nfev), time.perf_counter() - start, float(res.fun),
            time.process_time() - cpu)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    sub = parser.add_subparsers(dest="command", required=True)
    b = sub.add_parser("bench", help="time one Nelder-Mead run of the tuning from --x0")
    b.add_argument("--x0", required=True, help="the 24 starting gains, comma separated")
    args = parser.parse_args(argv)
    x0 = np.array([float(s) for s in args.x0.split(",")])
    evals, secs, best, cpu = bench(x0)
    print(f"evaluations {evals} seconds {secs:.6f} J {best:.6f} cpu {cpu:.6f}")


if __name__ == "__main__":
    main()
