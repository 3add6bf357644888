"""Oracle tests of the Rust design library (``crates/design``) through its probe interface
(``heli_design --probe``, built here with ``cargo build --release -p heli_design``; see
``crates/design/src/bin/heli_design/probe.rs`` for the protocol).

Oracles: ``scipy.linalg.solve_continuous_are`` for the Riccati equation (1e-9 relative), slycot
``ab13dd`` and ``control.linfnorm`` for the H-infinity norm (1e-6 relative), the numpy
interconnection of :mod:`heli_cosim.design_oracle` for the closed-loop matrices, numpy
eigenvalues for the stability of the tuned design on the nominal and the +-20 % plants.
"""

from __future__ import annotations

import subprocess
from collections.abc import Callable
from pathlib import Path

import control
import numpy as np
import numpy.typing as npt
import pytest
import scipy.linalg

from heli_cosim import design_oracle as do
from heli_cosim.rust_binaries import design_binary

Array = npt.NDArray[np.float64]
Probe = Callable[[str], list[str]]

#: J of the stable reference set of an independent run of the same tuning (project docs).
REFERENCE_J = 1.12244


@pytest.fixture(scope="session")
def probe(project_root: Path) -> Probe:
    """Runs probe commands; builds heli_design first (a no-op when it is up to date)."""
    exe = design_binary(project_root)

    def run(commands: str) -> list[str]:
        out = subprocess.run([str(exe), "--probe"], input=commands,
                             capture_output=True, text=True, timeout=600, check=True)
        return out.stdout.splitlines()

    return run


def fmt(*ms: Array | float | int) -> str:
    parts: list[str] = []
    for m in ms:
        parts.extend(repr(float(v)) if isinstance(m, np.ndarray) else str(m)
                     for v in (np.asarray(m).ravel() if isinstance(m, np.ndarray) else [m]))
    return " ".join(parts)


def values(line: str) -> Array:
    assert line.startswith("ok "), line
    return np.array([float(t) for t in line.split()[1:]])


def rel_err(x: Array, y: Array) -> float:
    return float(np.linalg.norm(x - y) / np.linalg.norm(y))


def _rng_system(seed: int, n: int, m: int, shift: float) -> tuple[Array, Array]:
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((n, n)) - shift * np.eye(n)
    return a, rng.standard_normal((n, m))


def care_cases() -> list[tuple[str, Array, Array, Array, Array]]:
    a_h, b_h, _ = do.heli_matrices()
    a_u, b_u = _rng_system(1, 4, 2, -0.5)  # unstable random system
    a_s, b_s = _rng_system(2, 5, 1, 3.0)
    osc = np.array([[0.0, 1.0], [-25.0, -2 * 1e-3 * 5.0]])  # zeta = 1e-3
    # Near-singular: an unstable mode reached only through a 1e-4 input coefficient, and an
    # input weight with condition number 1e8.
    a_ns = np.array([[0.5, 0.0, 0.0], [0.0, -1.0, 1.0], [0.0, 0.0, -2.0]])
    b_ns = np.array([[1e-4, 0.0], [0.0, 1.0], [1.0, 1.0]])
    return [
        ("heli", a_h, b_h, np.diag([100.0, 100.0, 1.0, 1.0]), np.eye(2)),
        ("random unstable", a_u, b_u, np.eye(4), np.diag([1.0, 2.0])),
        ("random stable", a_s, b_s, np.diag(np.arange(1.0, 6.0)), np.array([[0.3]])),
        ("lightly damped", osc, np.array([[0.0], [1.0]]), np.eye(2), np.array([[1.0]])),
        ("near singular", a_ns, b_ns, np.eye(3), np.diag([1.0, 1e-8])),
    ]


@pytest.mark.parametrize("case", care_cases(), ids=lambda c: c[0])
def test_care_matches_scipy(probe: Probe, case: tuple[str, Array, Array, Array, Array]) -> None:
    _, a, b, q, r = case
    n, m = b.shape
    out = values(probe(f"care {n} {m} {fmt(a, b, q, r)}")[0])
    p_rust, k_rust = out[: n * n].reshape(n, n), out[n * n:].reshape(m, n)
    p_ref = scipy.linalg.solve_continuous_are(a, b, q, r)
    k_ref = np.linalg.solve(r, b.T @ p_ref)
    assert rel_err(p_rust, p_ref) < 1e-9
    # K = R^-1 B^T P in the form that does not divide by R: well conditioned in every case.
    assert rel_err(r @ k_rust, b.T @ p_ref) < 1e-9
    # Forward error of K: a relative error e in P becomes up to e ||R^-1|| ||B|| ||P|| / ||K||
    # in K. That factor is 6 to 25 here except in the near-singular case (R with condition
    # number 1e8: factor 2.8e9, so two solutions that agree to 1e-11 in P, as scipy's and ours
    # do, may differ by 1e-9 in K); there the well-conditioned form above is the test.
    amplification = (np.linalg.norm(np.linalg.inv(r), 2) * np.linalg.norm(b, 2)
                     * np.linalg.norm(p_ref, 2) / np.linalg.norm(k_ref, 2))
    if amplification < 1e3:
        assert rel_err(k_rust, k_ref) < 1e-9
    assert np.max(np.linalg.eigvals(a - b @ k_rust).real) < 0


def test_lqi_matches_scipy_on_the_augmented_system(probe: Probe) -> None:
    a, b, c = do.heli_matrices()
    q, r, alpha = np.diag([100.0, 100.0, 1.0, 1.0, 100.0, 100.0]), np.eye(2), 1.5
    k = values(probe(f"lqi 4 2 2 {fmt(a, b, c, q, r, alpha)}")[0]).reshape(2, 6)
    # z = integral of (r - y): z' = -C x at r = 0.
    aa = np.block([[a, np.zeros((4, 2))], [-c, np.zeros((2, 2))]])
    ba = np.vstack([b, np.zeros((2, 2))])
    p = scipy.linalg.solve_continuous_are(aa + alpha * np.eye(6), ba, q, r)
    assert rel_err(k, np.linalg.solve(r, ba.T @ p)) < 1e-9
    assert np.max(np.linalg.eigvals(aa - ba @ k).real) < -alpha


def test_care_typed_errors(probe: Probe) -> None:
    a = np.diag([1.0, -1.0])
    out = probe(f"care 2 1 {fmt(a, np.array([0.0, 1.0]), np.eye(2), np.eye(1))}"
                f" care 2 1 {fmt(a, np.array([1.0, 1.0]), np.diag([0.0, 1.0]), np.eye(1))}")
    assert out[0].startswith("error NotStabilisable"), out[0]
    assert out[1].startswith("error NotDetectable"), out[1]


def reference_gains() -> Array:
    return np.array([
        0.00262, 5.20078, 10.36229, 1.49228, -16.01040, 0.00647, -0.83035, 33.42511,
        89.10174, 83.87256, 61.56476, 51.21282,
        11.89823, 0.87423, 0.27222, 9.19735, 96.33820, 6.91934, 8.29535, 108.08992,
        75.41991, 15.20329, -14.19610, 167.93117])


def hinf_cases() -> list[tuple[str, do.StateSpace]]:
    def ss(a: Array, b: Array, c: Array, d: Array) -> do.StateSpace:
        return do.StateSpace(np.atleast_2d(a), np.atleast_2d(b), np.atleast_2d(c),
                             np.atleast_2d(d))

    w0, z = 3.0, 0.002
    a_h, b_h, c_h = do.heli_matrices()
    cl = do.pi_sfb_pio_loop(reference_gains(), (a_h, b_h, c_h))
    rng = np.random.default_rng(7)
    a_r = rng.standard_normal((6, 6))
    a_r -= (np.max(np.linalg.eigvals(a_r).real) + 0.3) * np.eye(6)
    return [
        ("first order", ss(np.array([[-2.5]]), np.array([[3.0]]), np.array([[-0.7]]),
                           np.zeros((1, 1)))),
        ("lightly damped", ss(np.array([[0.0, 1.0], [-w0**2, -2 * z * w0]]),
                              np.array([[0.0], [w0**2]]), np.array([[1.0, 0.0]]),
                              np.zeros((1, 1)))),
        ("random MIMO with D", ss(a_r, rng.standard_normal((6, 2)), rng.standard_normal((3, 6)),
                                  0.3 * rng.standard_normal((3, 2)))),
        ("peak at infinity", ss(np.array([[-1.0]]), np.array([[1.0]]), np.array([[-1.0]]),
                                np.array([[2.0]]))),
        # Near-singular: a pole at -1e-4 (DC gain 1e4) next to a fast one.
        ("near singular", ss(np.diag([-1e-4, -50.0]), np.array([[1.0], [1.0]]),
                             np.array([[1.0, 1.0]]), np.zeros((1, 1)))),
        ("T_wu of the reference set", do.t_wu(cl)),
    ]


@pytest.mark.parametrize("case", hinf_cases(), ids=lambda c: c[0])
def test_hinf_matches_slycot_and_control(probe: Probe, case: tuple[str, do.StateSpace]) -> None:
    _, s = case
    n, m = s.b.shape
    p = s.c.shape[0]
    value, freq = values(probe(f"hinf {n} {m} {p} {fmt(s.a, s.b, s.c, s.d)}")[0])
    g_ref, f_ref = do.hinf_ab13dd(s)
    assert abs(value - g_ref) <= 1e-6 * g_ref
    lin = float(control.linfnorm(control.ss(s.a, s.b, s.c, s.d))[0])
    assert abs(value - lin) <= 1e-6 * lin
    # The peak frequency: the gain there equals the norm (a robust check of the frequency even
    # where the peak is flat).
    if np.isfinite(freq):
        g = s.c @ np.linalg.solve(1j * freq * np.eye(n) - s.a, s.b) + s.d
        assert abs(np.linalg.norm(g, 2) - g_ref) <= 1e-6 * g_ref
    else:
        assert not np.isfinite(f_ref) or f_ref > 1e6


def test_hinf_of_an_unstable_system_is_an_error(probe: Probe) -> None:
    line = probe("hinf 1 1 1 0.1 1 1 0")[0]
    assert line.startswith("error Unstable"), line


def _system(values_: Array) -> do.StateSpace:
    n, ni, no = (int(v) for v in values_[:3])
    rest = values_[3:]
    sizes = [(n, n), (n, ni), (no, n), (no, ni)]
    mats: list[Array] = []
    for r, c in sizes:
        mats.append(rest[: r * c].reshape(r, c))
        rest = rest[r * c:]
    return do.StateSpace(*mats)


def _assert_same_system(x: do.StateSpace, y: do.StateSpace) -> None:
    for name in ("a", "b", "c", "d"):
        xm, ym = getattr(x, name), getattr(y, name)
        assert xm.shape == ym.shape, name
        assert np.allclose(xm, ym, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(ym).max())), name


def test_closed_loops_match_numpy_interconnection(probe: Probe) -> None:
    a, b, c = do.heli_matrices()
    v = reference_gains()
    k_lqr = np.array([[30.1, 1.1, 6.6, -0.2], [-0.05, 3.1, -1.5, 5.0]])
    k_lqi = np.hstack([k_lqr, np.array([[-10.0, 0.5], [0.3, -8.0]])])
    out = probe(f"pisfb 4 2 2 {fmt(a, b, c, v)} lqrloop 4 2 2 {fmt(a, b, c, k_lqr)} "
                f"lqiloop 4 2 2 {fmt(a, b, c, k_lqi)}")
    _assert_same_system(_system(values(out[0])), do.close_loop(
        a, b, c, do.pi_sfb_pio_controller(a, b, c, *do.gains_from_vector(v))))
    _assert_same_system(_system(values(out[1])), do.lqr_loop(a, b, c, k_lqr))
    _assert_same_system(_system(values(out[2])), do.lqi_loop(a, b, c, k_lqi))


def test_reference_set_reproduces_the_documented_j() -> None:
    # The set is printed to 5 decimals, which leaves its slowest pole at -0.999998: on the
    # constraint's boundary, so compare the unpenalised norm.
    cl = do.pi_sfb_pio_loop(reference_gains(), do.heli_matrices())
    assert abs(do.hinf_ab13dd(do.t_wu(cl))[0] - REFERENCE_J) < 5e-6
    assert abs(np.max(np.linalg.eigvals(cl.a).real) + 1.0) < 1e-5


def test_initial_guess_matches_an_independent_construction(probe: Probe) -> None:
    a, b, c = do.heli_matrices()
    out = values(probe("initial")[0])
    # LQI with decay 1.5, Q = diag(100, 100, 1, 1, 100, 100), R = I.
    aa = np.block([[a, np.zeros((4, 2))], [-c, np.zeros((2, 2))]])
    ba = np.vstack([b, np.zeros((2, 2))])
    p = scipy.linalg.solve_continuous_are(aa + 1.5 * np.eye(6), ba,
                                          np.diag([100.0, 100, 1, 1, 100, 100]), np.eye(2))
    k = ba.T @ p
    kp = np.diag(k[:, :2]).copy()
    ki = -np.diag(k[:, 4:])
    k1 = k[:, :4] - np.diag(kp) @ c
    # Dual Riccati design of the PIO with decay 1, Q = 100 I, R = I.
    ao = np.block([[a, b], [np.zeros((2, 6))]])
    co = np.hstack([c, np.zeros((2, 2))])
    po = scipy.linalg.solve_continuous_are(ao.T + np.eye(6), co.T, 100 * np.eye(6), np.eye(2))
    lo = po @ co.T
    expected = np.concatenate([k1.ravel(), kp, ki, lo[:4].ravel(), lo[4:].ravel()])
    assert rel_err(out[1:], expected) < 1e-9
    assert abs(out[0] - do.objective(expected, (a, b, c))) < 1e-6 * out[0]


def test_tuned_design_is_robustly_stable(probe: Probe) -> None:
    out = values(probe("tune 30")[0])
    j, v = out[0], out[1:]
    a, b, c = do.heli_matrices()
    # J recomputed with slycot on the numpy loop; at least as good as the reference run.
    assert abs(do.objective(v, (a, b, c)) - j) <= 1e-6 * j
    assert j <= REFERENCE_J
    for scale, bound in ((1.0, -1.0 + 1e-6), (0.8, 0.0), (1.2, 0.0)):
        a, b, c = do.heli_matrices(scale)
        cl = do.pi_sfb_pio_loop(v, (a, b, c))
        assert np.max(np.linalg.eigvals(cl.a).real) < bound, scale


def _hamiltonian(s: do.StateSpace, gamma: float) -> Array:
    """H(gamma) of a strictly proper system: [[A, B B^T / gamma], [-C^T C / gamma, -A^T]]."""
    return np.block([[s.a, s.b @ s.b.T / gamma], [-s.c.T @ s.c / gamma, -s.a.T]])


def hamiltonian_cases() -> list[tuple[str, Array, float]]:
    """(name, H, relative tolerance): random Hamiltonians, and H(gamma) of T_wu of the
    reference set below, just above and at its peak (imaginary-axis eigenvalues, a pair about
    to leave the axis, a double eigenvalue on the axis)."""
    rng = np.random.default_rng(11)
    cases: list[tuple[str, Array, float]] = []
    for n in (3, 6, 12):
        a = rng.standard_normal((n, n))
        g = rng.standard_normal((n, n))
        f = rng.standard_normal((n, n))
        h = np.block([[a, g + g.T], [f + f.T, -a.T]])
        cases.append((f"random {n}", h, 1e-10))
    s = do.t_wu(do.pi_sfb_pio_loop(reference_gains(), do.heli_matrices()))
    peak = do.hinf_ab13dd(s)[0]
    cases.append(("T_wu, gamma = 0.9 J", _hamiltonian(s, 0.9 * peak), 1e-10))
    cases.append(("T_wu, gamma = (1 + 1e-6) J", _hamiltonian(s, (1 + 1e-6) * peak), 1e-10))
    # At the peak the crossing is a double eigenvalue j w: a perturbation eps ||H|| of the
    # matrix moves it by about sqrt(eps) ||H|| in any backward-stable method, numpy's included.
    cases.append(("T_wu, gamma = J", _hamiltonian(s, peak), 1e-8))
    return cases


@pytest.mark.parametrize("case", hamiltonian_cases(), ids=lambda c: c[0])
def test_hamiltonian_eigenvalues_match_numpy(probe: Probe,
                                             case: tuple[str, Array, float]) -> None:
    # The square-reduced (PVL) eigenvalues of the H-infinity solver against LAPACK's dense ones:
    # each Rust value stands for the pair +-lambda.
    _, h, tol = case
    n = h.shape[0] // 2
    out = values(probe(f"hamiltonian {n} {fmt(h)}")[0])
    ours = out[0::2] + 1j * out[1::2]
    ref = np.linalg.eigvals(h)
    scale = np.linalg.norm(h)
    both = np.concatenate([ours, -ours])
    for lam in ref:
        assert np.min(np.abs(both - lam)) <= tol * scale, lam
    for lam in ours:
        assert np.min(np.minimum(np.abs(ref - lam), np.abs(ref + lam))) <= tol * scale, lam


def test_each_evaluation_of_the_search_agrees_with_slycot(probe: Probe) -> None:
    # Every 40th evaluation of the fast evaluator along its own fminsearch path (the run that
    # `cargo xtask design --bench` times), recomputed with slycot ab13dd on the numpy
    # interconnection of the same gains: the same J to 1e-9, attained at the reported frequency.
    out = values(probe("path 40")[0])
    count = int(out[0])
    rows = out[1:].reshape(count, 26)
    assert count >= 50
    plant = do.heli_matrices()
    worst = 0.0
    for j_rust, w_peak, *v in rows:
        s = do.t_wu(do.pi_sfb_pio_loop(np.array(v), plant))
        j_ref = do.hinf_ab13dd(s)[0]
        worst = max(worst, abs(j_rust - j_ref) / j_ref)
        n = s.a.shape[0]
        g = s.c @ np.linalg.solve(1j * w_peak * np.eye(n) - s.a, s.b) + s.d
        assert abs(np.linalg.norm(g, 2) - j_rust) <= 1e-12 * j_rust
    assert worst <= 1e-9, worst
