//! Nelder-Mead simplex minimisation with the defaults and rules of MATLAB's `fminsearch`
//! (Lagarias et al., SIAM J. Optim. 9(1), 1998), deterministic:
//!
//! - initial simplex: x0 and, for each coordinate j, x0 with x0_j scaled by 1.05 (or set to
//!   0.00025 when x0_j = 0);
//! - coefficients: reflection 1, expansion 2, contraction 0.5, shrink 0.5;
//! - each iteration reflects the worst vertex through the centroid of the others, then
//!   expands (if the reflection beats the best vertex and the expansion beats the reflection),
//!   accepts the reflection (if it beats the second worst), or contracts outside (reflection
//!   better than the worst; accepted when not worse than the reflection) or inside (accepted
//!   when better than the worst), else shrinks every vertex towards the best;
//! - vertices are kept sorted by value with a stable sort (ties keep their order);
//! - stop when max |f_i - f_best| <= TolFun and max |x_i - x_best| <= TolX (both 1e-4; each at
//!   least 10 eps of the best), or after 200 n evaluations, or 200 n iterations.
//!
//! [`minimise_with_restarts`] restarts from the best point with a fresh simplex while that
//! keeps improving the value, as one does by calling fminsearch again on its own result.

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    pub max_evaluations: usize,
    pub max_iterations: usize,
    pub tol_x: f64,
    pub tol_fun: f64,
}

impl Options {
    /// fminsearch's defaults for `n` variables.
    pub fn fminsearch(n: usize) -> Options {
        Options {
            max_evaluations: 200 * n,
            max_iterations: 200 * n,
            tol_x: 1e-4,
            tol_fun: 1e-4,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// Both tolerances met.
    Converged,
    MaxEvaluations,
    MaxIterations,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Minimum {
    pub x: Vec<f64>,
    pub value: f64,
    pub evaluations: usize,
    pub iterations: usize,
    pub stop: Stop,
    /// Number of Nelder-Mead runs (1 + restarts).
    pub runs: usize,
}

fn affine(a: &[f64], ca: f64, b: &[f64], cb: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| ca * x + cb * y).collect()
}

/// One fminsearch run from `x0`.
pub fn minimise<F: FnMut(&[f64]) -> f64>(mut f: F, x0: &[f64], opts: &Options) -> Minimum {
    minimise_bounded(|x, _| f(x), x0, opts)
}

/// [`minimise`] of an objective that may stop early: `f(x, bound)` returns f(x) exactly when
/// f(x) < bound, and otherwise any value v with bound <= v <= f(x). Nelder-Mead asks with a
/// finite bound only where its next step depends on nothing but the comparison with the
/// bound (the reflection against the worst vertex, the expansion against the reflection, the
/// contractions against the reflection or the worst vertex), and stores only values below
/// their bound, so every decision, vertex and count is the one `minimise` makes with the exact
/// values.
pub fn minimise_bounded<F: FnMut(&[f64], f64) -> f64>(
    mut f: F,
    x0: &[f64],
    opts: &Options,
) -> Minimum {
    const RHO: f64 = 1.0;
    const CHI: f64 = 2.0;
    const PSI: f64 = 0.5;
    const SIGMA: f64 = 0.5;
    const USUAL_DELTA: f64 = 0.05;
    const ZERO_TERM_DELTA: f64 = 0.00025;
    let n = x0.len();
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    simplex.push((x0.to_vec(), f(x0, f64::INFINITY)));
    for j in 0..n {
        let mut y = x0.to_vec();
        y[j] = if y[j] != 0.0 {
            (1.0 + USUAL_DELTA) * y[j]
        } else {
            ZERO_TERM_DELTA
        };
        let fy = f(&y, f64::INFINITY);
        simplex.push((y, fy));
    }
    // NaN sorts last: a failed evaluation is the worst possible vertex.
    let order = |a: &(Vec<f64>, f64), b: &(Vec<f64>, f64)| {
        let key = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
        key(a.1).total_cmp(&key(b.1))
    };
    simplex.sort_by(order);
    let mut evaluations = n + 1;
    let mut iterations = 1;
    let stop = loop {
        if evaluations >= opts.max_evaluations {
            break Stop::MaxEvaluations;
        }
        if iterations >= opts.max_iterations {
            break Stop::MaxIterations;
        }
        let (best_x, best_f) = (&simplex[0].0, simplex[0].1);
        let f_spread = simplex[1..]
            .iter()
            .map(|v| (v.1 - best_f).abs())
            .fold(0.0, f64::max);
        let x_spread = simplex[1..]
            .iter()
            .flat_map(|v| v.0.iter().zip(best_x).map(|(a, b)| (a - b).abs()))
            .fold(0.0, f64::max);
        let x_scale = best_x.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
        let eps_of = |v: f64| 10.0 * f64::EPSILON * v.abs().max(f64::MIN_POSITIVE);
        if f_spread <= opts.tol_fun.max(eps_of(best_f))
            && x_spread <= opts.tol_x.max(eps_of(x_scale))
        {
            break Stop::Converged;
        }
        let mut centroid = vec![0.0; n];
        for v in &simplex[..n] {
            for (c, x) in centroid.iter_mut().zip(&v.0) {
                *c += x / n as f64;
            }
        }
        let worst = simplex[n].0.clone();
        let f_worst = simplex[n].1;
        let xr = affine(&centroid, 1.0 + RHO, &worst, -RHO);
        // Only `fxr < f_worst` matters when it is not below the worst vertex.
        let fxr = f(&xr, f_worst);
        evaluations += 1;
        let mut shrink = false;
        if fxr < simplex[0].1 {
            let xe = affine(&centroid, 1.0 + RHO * CHI, &worst, -RHO * CHI);
            let fxe = f(&xe, fxr);
            evaluations += 1;
            simplex[n] = if fxe < fxr { (xe, fxe) } else { (xr, fxr) };
        } else if fxr < simplex[n - 1].1 {
            simplex[n] = (xr, fxr);
        } else if fxr < f_worst {
            let xc = affine(&centroid, 1.0 + PSI * RHO, &worst, -PSI * RHO);
            // Accepted when fxc <= fxr: the bound is the next number above fxr.
            let fxc = f(&xc, fxr.next_up());
            evaluations += 1;
            if fxc <= fxr {
                simplex[n] = (xc, fxc);
            } else {
                shrink = true;
            }
        } else {
            let xcc = affine(&centroid, 1.0 - PSI, &worst, PSI);
            let fxcc = f(&xcc, f_worst);
            evaluations += 1;
            if fxcc < f_worst {
                simplex[n] = (xcc, fxcc);
            } else {
                shrink = true;
            }
        }
        if shrink {
            let best = simplex[0].0.clone();
            for v in simplex[1..].iter_mut() {
                let x = affine(&best, 1.0 - SIGMA, &v.0, SIGMA);
                let fx = f(&x, f64::INFINITY);
                *v = (x, fx);
            }
            evaluations += n;
        }
        simplex.sort_by(order);
        iterations += 1;
    };
    let (x, value) = simplex.swap_remove(0);
    Minimum {
        x,
        value,
        evaluations,
        iterations,
        stop,
        runs: 1,
    }
}

/// fminsearch, then fminsearch again from its result, up to `max_restarts` more times, while a
/// run lowers the value by more than `opts.tol_fun`. Evaluations and iterations are totals.
pub fn minimise_with_restarts<F: FnMut(&[f64]) -> f64>(
    mut f: F,
    x0: &[f64],
    opts: &Options,
    max_restarts: usize,
) -> Minimum {
    minimise_bounded_with_restarts(|x, _| f(x), x0, opts, max_restarts)
}

/// [`minimise_with_restarts`] of an objective that may stop early (see [`minimise_bounded`]).
pub fn minimise_bounded_with_restarts<F: FnMut(&[f64], f64) -> f64>(
    mut f: F,
    x0: &[f64],
    opts: &Options,
    max_restarts: usize,
) -> Minimum {
    let mut best = minimise_bounded(&mut f, x0, opts);
    for _ in 0..max_restarts {
        let next = minimise_bounded(&mut f, &best.x, opts);
        let improved = next.value < best.value - opts.tol_fun;
        let (evaluations, iterations, runs) = (
            best.evaluations + next.evaluations,
            best.iterations + next.iterations,
            best.runs + 1,
        );
        if next.value < best.value {
            best = next;
        }
        best.evaluations = evaluations;
        best.iterations = iterations;
        best.runs = runs;
        if !improved {
            break;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rosenbrock(x: &[f64]) -> f64 {
        100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2)
    }

    #[test]
    fn rosenbrock_from_the_classic_start() {
        // fminsearch reaches (1, 1) from (-1.2, 1) to about the tolerances.
        let r = minimise(rosenbrock, &[-1.2, 1.0], &Options::fminsearch(2));
        assert_eq!(r.stop, Stop::Converged);
        assert!(
            (r.x[0] - 1.0).abs() < 1e-3 && (r.x[1] - 1.0).abs() < 2e-3,
            "{:?}",
            r.x
        );
        assert!(r.value < 1e-7);
        assert!(r.evaluations <= 400);
    }

    #[test]
    fn limits_are_respected_and_runs_are_deterministic() {
        let opts = Options {
            max_evaluations: 50,
            ..Options::fminsearch(2)
        };
        let r1 = minimise(rosenbrock, &[-1.2, 1.0], &opts);
        let r2 = minimise(rosenbrock, &[-1.2, 1.0], &opts);
        assert_eq!(r1.stop, Stop::MaxEvaluations);
        // A shrink step may overshoot the limit by n - 1 evaluations, as in fminsearch.
        assert!(r1.evaluations >= 50 && r1.evaluations <= 52);
        assert_eq!(r1, r2);
    }

    #[test]
    fn zero_coordinates_get_the_small_step() {
        // A quadratic with its minimum at the origin, started there: the other vertices sit
        // 0.00025 away, nothing beats the origin (strict comparisons), and the simplex shrinks
        // onto it until both tolerances hold.
        let r = minimise(
            |x| x[0] * x[0] + x[1] * x[1],
            &[0.0, 0.0],
            &Options::fminsearch(2),
        );
        assert_eq!(r.x, vec![0.0, 0.0]);
        assert_eq!(r.stop, Stop::Converged);
    }

    #[test]
    fn restarts_do_not_lose_the_best_point() {
        let opts = Options::fminsearch(4);
        let f = |x: &[f64]| {
            x.iter()
                .enumerate()
                .map(|(i, v)| (v - i as f64).powi(2))
                .sum()
        };
        let r = minimise_with_restarts(f, &[1.0, 1.0, 1.0, 1.0], &opts, 5);
        assert!(r.runs >= 1 && r.value < 1e-7, "{r:?}");
    }
}
