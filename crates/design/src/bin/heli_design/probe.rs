//! The oracle interface of the design library: commands on stdin, one result line each on
//! stdout, for `python/tests/test_design_oracles.py` to compare with scipy / slycot / numpy.
//!
//! Input is a stream of whitespace-separated tokens; matrices are given row by row.
//!
//! ```text
//! care n m  A B Q R                 -> ok  P (n x n)  K (m x n)
//! lqi n m p  A B C Q R alpha        -> ok  K (m x (n + p))          (Q is (n + p) x (n + p))
//! hinf n m p  A B C D               -> ok  norm peak_frequency
//! pisfb 4 2 2  A B C  K1 kp ki Lp Li -> ok  N NI NO  A_cl B_cl C_cl D_cl
//! lqrloop 4 2 2  A B C K            -> ok  N NI NO  A_cl B_cl C_cl D_cl
//! lqiloop n m p  A B C K            -> ok  N NI NO  A_cl B_cl C_cl D_cl
//! tune restarts                     -> ok  J  gains (24: K1, kp, ki, Lp, Li row by row)
//! initial                           -> ok  J  gains (24)  (the documented initial guess)
//! hamiltonian n  H (2n x 2n)        -> ok  n eigenvalues (re im), Re >= 0, each one of +-lambda
//! path every                        -> ok  K  then K times: J  peak_frequency  gains (24)
//! ```
//!
//! `path` runs the first fminsearch run of the tuning (the one `--bench` times) and reports
//! every `every`-th evaluation that computed J in full (not stopped early, not penalised), in
//! the order of the search.
//!
//! A failure prints `error <Variant>: <message>`. Numbers are printed in Rust's shortest
//! round-trip form. The controller's loops (`pisfb`, `lqrloop`) are those of the controller
//! FMU, for the helicopter's sizes (n = 4, m = p = 2) only.

use std::io::{BufWriter, Read, Write};

use anyhow::{Context, Result, bail};
use heli_design::care::{lqi, solve_care};
use heli_design::closed_loop::{self, lqi_loop};
use heli_design::hinf::{DEFAULT_REL_TOL, hamiltonian_eigenvalues, hinf_norm};
use heli_design::nelder_mead::{Options, minimise_bounded};
use heli_design::tuning::{TuningProblem, initial_guess, tune};
use heli_design::{DesignError, StateSpace};
use heli_models::controller::PiSfbGains;
use heli_models::params::HeliParams;
use heli_models::plant::linear_model::LinearModel;
use nalgebra::{DMatrix, SMatrix, Vector2};

struct Tokens<I: Iterator<Item = String>>(I);

impl<I: Iterator<Item = String>> Tokens<I> {
    fn usize(&mut self) -> Result<usize> {
        let t = self.0.next().context("unexpected end of input")?;
        t.parse().with_context(|| format!("{t:?} is not a size"))
    }
    fn f64(&mut self) -> Result<f64> {
        let t = self.0.next().context("unexpected end of input")?;
        t.parse().with_context(|| format!("{t:?} is not a number"))
    }
    fn matrix(&mut self, rows: usize, cols: usize) -> Result<DMatrix<f64>> {
        let v = (0..rows * cols)
            .map(|_| self.f64())
            .collect::<Result<Vec<_>>>()?;
        Ok(DMatrix::from_row_slice(rows, cols, &v))
    }
}

fn push_matrix(out: &mut Vec<String>, m: &DMatrix<f64>) {
    for i in 0..m.nrows() {
        out.extend(m.row(i).iter().map(|v| format!("{v:?}")));
    }
}

fn push_system(out: &mut Vec<String>, s: &StateSpace) {
    out.extend([s.n_states(), s.n_inputs(), s.n_outputs()].map(|v| v.to_string()));
    for m in [s.a(), s.b(), s.c(), s.d()] {
        push_matrix(out, m);
    }
}

fn variant(e: &DesignError) -> String {
    let debug = format!("{e:?}");
    debug
        .split(|c: char| !c.is_alphanumeric())
        .next()
        .unwrap_or("")
        .to_string()
}

/// n, m, p, A, B, C of a plant read from the input.
type Plant = (
    usize,
    usize,
    usize,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
);

/// A dynamic matrix of the size R x C (checked by the caller's reading) as a static one.
fn fixed<const R: usize, const C: usize>(m: &DMatrix<f64>) -> SMatrix<f64, R, C> {
    SMatrix::from_fn(|i, j| m[(i, j)])
}

/// The plant (A, B, C) as the helicopter-sized linear model of the controller's loops.
fn helicopter_sized((n, m, p, a, b, c): Plant) -> Result<LinearModel> {
    if (n, m, p) != (4, 2, 2) {
        bail!("the controller's loops are for n = 4, m = p = 2, not {n} {m} {p}");
    }
    Ok(LinearModel {
        a: fixed::<4, 4>(&a),
        b: fixed::<4, 2>(&b),
        c: fixed::<2, 4>(&c),
    })
}

fn one_command<I: Iterator<Item = String>>(
    cmd: &str,
    t: &mut Tokens<I>,
) -> Result<std::result::Result<Vec<String>, DesignError>> {
    let mut out = Vec::new();
    let plant = |t: &mut Tokens<I>| -> Result<Plant> {
        let (n, m, p) = (t.usize()?, t.usize()?, t.usize()?);
        Ok((n, m, p, t.matrix(n, n)?, t.matrix(n, m)?, t.matrix(p, n)?))
    };
    let result: std::result::Result<(), DesignError> = match cmd {
        "care" => {
            let (n, m) = (t.usize()?, t.usize()?);
            let (a, b, q, r) = (
                t.matrix(n, n)?,
                t.matrix(n, m)?,
                t.matrix(n, n)?,
                t.matrix(m, m)?,
            );
            solve_care(&a, &b, &q, &r).map(|s| {
                push_matrix(&mut out, &s.p);
                push_matrix(&mut out, &s.k);
            })
        }
        "lqi" => {
            let (n, m, p, a, b, c) = plant(t)?;
            let (q, r, alpha) = (t.matrix(n + p, n + p)?, t.matrix(m, m)?, t.f64()?);
            lqi(&a, &b, &c, &q, &r, alpha).map(|k| push_matrix(&mut out, &k))
        }
        "hinf" => {
            let (_, m, p, a, b, c) = plant(t)?;
            let d = t.matrix(p, m)?;
            StateSpace::new(a, b, c, d)
                .and_then(|s| hinf_norm(&s, DEFAULT_REL_TOL))
                .map(|h| out.extend([format!("{:?}", h.value), format!("{:?}", h.peak_frequency)]))
        }
        "pisfb" => {
            let model = helicopter_sized(plant(t)?)?;
            let g = PiSfbGains {
                k1: fixed::<2, 4>(&t.matrix(2, 4)?),
                kp: Vector2::from_column_slice(t.matrix(2, 1)?.as_slice()),
                ki: Vector2::from_column_slice(t.matrix(2, 1)?.as_slice()),
                lp: fixed::<4, 2>(&t.matrix(4, 2)?),
                li: fixed::<2, 2>(&t.matrix(2, 2)?),
            };
            closed_loop::pi_sfb_pio(&model, &g).map(|s| push_system(&mut out, &s))
        }
        "lqrloop" => {
            let model = helicopter_sized(plant(t)?)?;
            let k = fixed::<2, 4>(&t.matrix(2, 4)?);
            closed_loop::lqr(&model, &k).map(|s| push_system(&mut out, &s))
        }
        "lqiloop" => {
            let (n, m, p, a, b, c) = plant(t)?;
            let k = t.matrix(m, n + p)?;
            lqi_loop(&a, &b, &c, &k).map(|s| push_system(&mut out, &s))
        }
        "tune" | "initial" => {
            let problem = TuningProblem::new(&HeliParams::PAPER);
            let restarts = if cmd == "tune" { t.usize()? } else { 0 };
            initial_guess(&problem)
                .and_then(|g0| {
                    if cmd == "tune" {
                        tune(&problem, &g0, restarts).map(|r| (r.evaluation.j, r.gains))
                    } else {
                        problem.evaluate(&g0).map(|e| (e.j, g0))
                    }
                })
                .map(|(j, g)| {
                    out.push(format!("{j:?}"));
                    out.extend(g.to_vector().iter().map(|v| format!("{v:?}")));
                })
        }
        "hamiltonian" => {
            let n = t.usize()?;
            let h = t.matrix(2 * n, 2 * n)?;
            hamiltonian_eigenvalues(&h).map(|l| {
                for z in l {
                    out.extend([format!("{:?}", z.re), format!("{:?}", z.im)]);
                }
            })
        }
        "path" => {
            let every = t.usize()?.max(1);
            let problem = TuningProblem::new(&HeliParams::PAPER);
            initial_guess(&problem).map(|g0| {
                let x0 = g0.to_vector();
                let mut ev = problem.evaluator();
                let mut points: Vec<String> = Vec::new();
                let mut count = 0;
                let mut full = 0;
                minimise_bounded(
                    |v, bound| {
                        let before = ev.full;
                        let f = ev.value(v, bound);
                        if ev.full > before {
                            if full % every == 0 {
                                count += 1;
                                points.push(format!("{f:?}"));
                                points.push(format!("{:?}", ev.peak_frequency()));
                                points.extend(v.iter().map(|x| format!("{x:?}")));
                            }
                            full += 1;
                        }
                        f
                    },
                    &x0,
                    &Options::fminsearch(x0.len()),
                );
                out.push(count.to_string());
                out.append(&mut points);
            })
        }
        other => bail!("unknown probe command {other:?}"),
    };
    Ok(result.map(|_| out))
}

pub fn run() -> Result<()> {
    let mut input = String::new();
    std::io::stdin().read_to_string(&mut input)?;
    let mut tokens = Tokens(input.split_whitespace().map(str::to_string));
    let stdout = std::io::stdout();
    let mut w = BufWriter::new(stdout.lock());
    while let Some(cmd) = tokens.0.next() {
        match one_command(&cmd, &mut tokens)? {
            Ok(values) => writeln!(w, "ok {}", values.join(" "))?,
            Err(e) => writeln!(w, "error {}: {e}", variant(&e))?,
        }
    }
    w.flush()?;
    Ok(())
}
