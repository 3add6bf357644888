//! The robustness tuning of the PI-SFB + PIO controller (the paper's method, made well posed):
//!
//! ```text
//! minimise  J(gains) = ||T_wu||_inf      (w at the plant input, u = v the controller output)
//! subject to  every closed-loop pole has Re <= POLE_BOUND = -1
//! ```
//!
//! over all 24 gains (K1 2x4, kp 2, ki 2, Lp 4x2, Li 2x2) with Nelder-Mead (fminsearch rules and
//! defaults, restarts). gamma = 1/J is the small-gain margin for input-multiplicative
//! uncertainty. T_wu(0) = -I because the integrators return u to -w, so J >= 1; without the
//! pole constraint the minimiser lets ki -> 0 and J -> 1 with poles at the origin.
//!
//! The constraint is an exact penalty: an infeasible point scores PENALTY + PENALTY (a + 1)
//! (a the spectral abscissa), above every feasible J of interest, and still ranks infeasible
//! points by how far they are from feasibility so the simplex can walk back.
//!
//! Initial guess ([`initial_guess`]): an LQI with prescribed decay for the controller part and
//! a dual (observer) Riccati design with prescribed decay for the proportional-integral
//! observer; see there for the weights.

use std::time::{Duration, Instant};

use heli_models::controller::PiSfbGains;
use heli_models::controller::gains::N_PI_SFB_GAINS;
use heli_models::params::HeliParams;
use heli_models::plant::linear_model::{LinearModel, linear_design_model};
use nalgebra::{Complex, DMatrix, DVector, Matrix2, Matrix2x4, Matrix4x2, Vector2};

use super::care::{lqi, lqr_with_decay};
use super::closed_loop::{dynamic_model, pi_sfb_pio};
use super::error::DesignError;
use super::hinf::{HinfBound, HinfSolver, hinf_norm_with_poles};
use super::linalg;
use super::nelder_mead::{self, Minimum, Options};

/// Every closed-loop pole must have Re <= POLE_BOUND.
pub const POLE_BOUND: f64 = -1.0;
/// Value of an infeasible point (and slope of the penalty in the spectral abscissa).
pub const PENALTY: f64 = 1e3;
/// Relative tolerance of the H-infinity norm inside the objective (far below TolFun = 1e-4).
pub const HINF_TOL: f64 = 1e-9;
/// Restarts of fminsearch after the first run.
pub const DEFAULT_RESTARTS: usize = 30;

/// The linear design model of `p` as dynamic matrices (A, B, C).
pub fn design_matrices(p: &HeliParams) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    dynamic_model(&linear_design_model(p))
}

/// What a gain set achieves on a plant.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// J = ||T_wu||_inf.
    pub j: f64,
    /// Frequency of the peak of ||T_wu(j w)||, rad/s.
    pub peak_frequency: f64,
    /// The 12 closed-loop poles.
    pub poles: Vec<Complex<f64>>,
    pub spectral_abscissa: f64,
}

#[derive(Debug, Clone)]
pub struct TuningProblem {
    /// The plant's linear model (the observer uses the same).
    pub model: LinearModel,
    pub pole_bound: f64,
}

/// Outputs y and inputs u of the helicopter's loops (p = m = 2).
const P: usize = 2;
const M: usize = 2;

impl TuningProblem {
    pub fn new(p: &HeliParams) -> TuningProblem {
        TuningProblem::of_model(linear_design_model(p))
    }

    /// The tuning on any linear model of the helicopter's size, for example the linearisation
    /// of a plant FMU ([`crate::plant_fmu`]); the observer of the design uses the same model.
    pub fn of_model(model: LinearModel) -> TuningProblem {
        TuningProblem {
            model,
            pole_bound: POLE_BOUND,
        }
    }

    /// J, its peak frequency and the closed-loop poles; an error when the loop is unstable
    /// (the values of [`TuningProblem::objective`]).
    pub fn evaluate(&self, g: &PiSfbGains) -> Result<Evaluation, DesignError> {
        let cl = pi_sfb_pio(&self.model, g)?;
        let poles = cl.poles()?;
        let spectral_abscissa = poles.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
        let (p, m) = (P, M);
        // Inputs [r, w, d], outputs [y, u]: T_wu is inputs p..p+m to outputs p..p+m.
        let t_wu = cl.channel(p, m, p, m)?;
        let h = hinf_norm_with_poles(&t_wu, &poles, HINF_TOL)?;
        Ok(Evaluation {
            j: h.value,
            peak_frequency: h.peak_frequency,
            poles,
            spectral_abscissa,
        })
    }

    /// The penalised objective of the gain vector `v` (layout of [`PiSfbGains::to_vector`]),
    /// with the level-set iteration the documented tuning follows bit for bit
    /// ([`hinf_norm_with_poles`]); [`TuningProblem::evaluator`] is the fast one.
    pub fn objective(&self, v: &[f64]) -> f64 {
        let Ok(v) = <&[f64; N_PI_SFB_GAINS]>::try_from(v) else {
            return f64::INFINITY;
        };
        let Ok(cl) = pi_sfb_pio(&self.model, &PiSfbGains::from_vector(v)) else {
            return f64::INFINITY;
        };
        let Ok(poles) = cl.poles() else {
            return 10.0 * PENALTY;
        };
        let abscissa = poles.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
        if abscissa > self.pole_bound {
            return PENALTY + PENALTY * (abscissa - self.pole_bound);
        }
        let (p, m) = (P, M);
        match cl
            .channel(p, m, p, m)
            .and_then(|t| hinf_norm_with_poles(&t, &poles, HINF_TOL))
        {
            Ok(h) => h.value,
            Err(_) => 10.0 * PENALTY,
        }
    }

    /// The objective with a reusable workspace and the warm start of the searches.
    pub fn evaluator(&self) -> Evaluator<'_> {
        Evaluator {
            problem: self,
            solver: HinfSolver::new(),
            hint: None,
            full: 0,
            stopped_early: 0,
        }
    }
}

/// The fast objective of a [`TuningProblem`] for a search: the same penalised J, with
/// [`HinfSolver`] (J to about 1e-12 instead of 2 HINF_TOL), one H-infinity workspace for every
/// evaluation, the level set of each evaluation warm-started at the peak frequency of the
/// previous one (neighbouring points of a search have nearby peaks), and an early stop when
/// the caller only needs to know that the value is at least a bound
/// ([`nelder_mead::minimise_bounded`]).
pub struct Evaluator<'a> {
    problem: &'a TuningProblem,
    solver: HinfSolver,
    hint: Option<f64>,
    /// Evaluations that computed J, and those stopped by the bound.
    pub full: usize,
    pub stopped_early: usize,
}

impl Evaluator<'_> {
    /// The penalised objective of `v` when it is below `bound`; otherwise a value >= `bound`
    /// that is at most the objective (a lower bound of J, or the penalty).
    pub fn value(&mut self, v: &[f64], bound: f64) -> f64 {
        let Ok(v) = <&[f64; N_PI_SFB_GAINS]>::try_from(v) else {
            return f64::INFINITY;
        };
        let Ok(cl) = pi_sfb_pio(&self.problem.model, &PiSfbGains::from_vector(v)) else {
            return f64::INFINITY;
        };
        let (p, m) = (P, M);
        let Ok(t_wu) = cl.channel(p, m, p, m) else {
            return 10.0 * PENALTY;
        };
        let Ok(poles) = self.solver.load(&t_wu) else {
            return 10.0 * PENALTY;
        };
        let abscissa = poles.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
        if abscissa > self.problem.pole_bound {
            return PENALTY + PENALTY * (abscissa - self.problem.pole_bound);
        }
        match self.solver.norm(HINF_TOL, self.hint, bound) {
            Ok(r) => {
                match r {
                    HinfBound::Norm(_) => self.full += 1,
                    HinfBound::AtLeast(_) => self.stopped_early += 1,
                }
                let h = r.value();
                self.hint = Some(h.peak_frequency);
                h.value
            }
            Err(_) => 10.0 * PENALTY,
        }
    }

    /// The peak frequency of the last evaluation that reached the norm (or its lower bound).
    pub fn peak_frequency(&self) -> f64 {
        self.hint.unwrap_or(f64::NAN)
    }

    /// Gains evaluated and Hamiltonian eigenvalue problems solved so far.
    pub fn work(&self) -> (usize, usize) {
        (self.solver.gain_count, self.solver.hamiltonian_count)
    }
}

/// The documented starting point of the tuning, stable with every pole left of -1:
///
/// - controller part: LQI on [x; z] (z the integral of r - y, u = -K_x x - K_z z) with
///   Q = diag(100, 100, 1, 1, 100, 100), R = I and decay 1.5 (poles left of -1.5, a margin for
///   the next step); ki = -diag(K_z) (the controller has diagonal integral gains, the
///   off-diagonal terms of K_z are small because the plant is nearly decoupled and are
///   dropped), kp = the position entries K_x(i, i), K1 = K_x - diag(kp) C (the position
///   feedback acts on the measurement, the rest on the estimate);
/// - observer: the dual Riccati design of the PIO, i.e. L = [Lp; Li] = K^T with K the LQR gain
///   of (A_o^T + I, C_o^T), A_o = [[A, B], [0, 0]], C_o = [C, 0], Q = 100 I, R = I, so that
///   [[A - Lp C, B], [-Li C, 0]] = A_o - L C_o has its poles left of -1.
pub fn initial_guess(problem: &TuningProblem) -> Result<PiSfbGains, DesignError> {
    let (n, p) = (4, P);
    let mut qd = vec![1.0; n + p];
    for (i, q) in qd.iter_mut().enumerate() {
        if i < p || i >= n {
            *q = 100.0;
        }
    }
    let weights = SynthesisWeights {
        q: DMatrix::from_diagonal(&DVector::from_vec(qd)),
        decay: 1.5,
        observer_weight: 100.0,
        observer_decay: 1.0,
    };
    lqi_with_dual_observer(problem, &weights)
}

/// Weights of [`lqi_with_dual_observer`].
pub struct SynthesisWeights {
    /// LQI state weight on [x; z] (R = I).
    pub q: DMatrix<f64>,
    /// Prescribed decay of the LQI loop (poles left of -decay).
    pub decay: f64,
    /// Observer weight: Q = observer_weight I, R = I in the dual Riccati design.
    pub observer_weight: f64,
    /// Prescribed decay of the observer error dynamics.
    pub observer_decay: f64,
}

/// PI-SFB + PIO gains from an LQI and a dual-Riccati observer (the structure documented at
/// [`initial_guess`]): ki = -diag(K_z), kp = diag of the position block of K_x,
/// K1 = K_x - diag(kp) C; [Lp; Li] = K^T of the LQR of (A_o^T, C_o^T) with
/// A_o = [[A, B], [0, 0]], C_o = [C, 0].
pub fn lqi_with_dual_observer(
    problem: &TuningProblem,
    w: &SynthesisWeights,
) -> Result<PiSfbGains, DesignError> {
    let (a, b, c) = dynamic_model(&problem.model);
    let (a, b, c) = (&a, &b, &c);
    let (n, m, p) = (a.nrows(), b.ncols(), c.nrows());
    let k = lqi(a, b, c, &w.q, &DMatrix::identity(m, m), w.decay)?;
    let kx = k.columns(0, n).into_owned();
    let kz = k.columns(n, p).into_owned();
    let kp = DVector::from_fn(p, |i, _| kx[(i, i)]);
    let ki = DVector::from_fn(p, |i, _| -kz[(i, i)]);
    let k1 = &kx - DMatrix::from_diagonal(&kp) * c;
    let mut ao = DMatrix::<f64>::zeros(n + m, n + m);
    ao.view_mut((0, 0), (n, n)).copy_from(a);
    ao.view_mut((0, n), (n, m)).copy_from(b);
    let mut co = DMatrix::<f64>::zeros(p, n + m);
    co.view_mut((0, 0), (p, n)).copy_from(c);
    let l = lqr_with_decay(
        &ao.transpose(),
        &co.transpose(),
        &(DMatrix::identity(n + m, n + m) * w.observer_weight),
        &DMatrix::identity(p, p),
        w.observer_decay,
    )?
    .transpose();
    let lp = l.rows(0, n);
    let li = l.rows(n, m);
    Ok(PiSfbGains {
        k1: Matrix2x4::from_fn(|i, j| k1[(i, j)]),
        kp: Vector2::from_fn(|i, _| kp[i]),
        ki: Vector2::from_fn(|i, _| ki[i]),
        lp: Matrix4x2::from_fn(|i, j| lp[(i, j)]),
        li: Matrix2::from_fn(|i, j| li[(i, j)]),
    })
}

#[derive(Debug, Clone)]
pub struct TuningResult {
    pub gains: PiSfbGains,
    pub evaluation: Evaluation,
    pub minimum: Minimum,
    pub elapsed: Duration,
}

/// Nelder-Mead (fminsearch defaults for 24 variables, `restarts` restarts) from `start`.
pub fn tune(
    problem: &TuningProblem,
    start: &PiSfbGains,
    restarts: usize,
) -> Result<TuningResult, DesignError> {
    let t0 = Instant::now();
    let x0 = start.to_vector();
    let opts = Options::fminsearch(x0.len());
    let minimum =
        nelder_mead::minimise_with_restarts(|v| problem.objective(v), &x0, &opts, restarts);
    let gains = PiSfbGains::from_vector(
        minimum
            .x
            .as_slice()
            .try_into()
            .map_err(|_| DesignError::Shape(format!("{} gains", minimum.x.len())))?,
    );
    let evaluation = problem.evaluate(&gains)?;
    if evaluation.spectral_abscissa > problem.pole_bound {
        return Err(DesignError::Unstable {
            spectral_abscissa: evaluation.spectral_abscissa,
        });
    }
    Ok(TuningResult {
        gains,
        evaluation,
        minimum,
        elapsed: t0.elapsed(),
    })
}

/// The paper-method set: the stable reference set of an independent run of the same method
/// (J = 1.12244), the controller FMU's default gains before the robust design; its one
/// definition is `experiments/paper_set.json` (the `paper` controller of the cases).
pub fn reference_gains() -> PiSfbGains {
    heli_models::cases::parameter_set(PAPER_SET)
        .ok()
        .and_then(|set| PiSfbGains::from_named(&set))
        .unwrap_or_else(|| panic!("experiments/{PAPER_SET} names every gain"))
}

/// The file of the paper-method set in `experiments/`.
pub const PAPER_SET: &str = "paper_set.json";

/// Largest real part of the poles of the loop on another plant (e.g. the +-20 % plants) with
/// the same gains.
pub fn spectral_abscissa_on(p: &HeliParams, g: &PiSfbGains) -> Result<f64, DesignError> {
    linalg::spectral_abscissa(pi_sfb_pio(&linear_design_model(p), g)?.a())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_set_is_reproduced() {
        // The reference set's J (printed to 6 digits with 5-decimal gains) and its poles.
        let prob = TuningProblem::new(&HeliParams::PAPER);
        let e = prob.evaluate(&reference_gains()).unwrap();
        assert!((e.j - 1.12244).abs() < 5e-5, "J = {}", e.j);
        assert!(
            e.spectral_abscissa <= -1.0 + 1e-3,
            "{}",
            e.spectral_abscissa
        );
    }

    #[test]
    fn early_stops_change_no_decision_of_the_search() {
        // One fminsearch run (4,800 evaluations) with the fast evaluator, once asked with
        // Nelder-Mead's bounds and once always in full: the same path (vertices and counts bit
        // for bit). The values may differ in the last bit: an evaluation stopped early hands
        // the next one a different warm start, and the polished peak depends on it only at
        // rounding level. The final value stays within the level set's tolerance of the
        // level-set value of `objective`.
        let prob = TuningProblem::new(&HeliParams::PAPER);
        let x0 = initial_guess(&prob).unwrap().to_vector();
        let opts = Options::fminsearch(x0.len());
        let mut bounded = prob.evaluator();
        let a = nelder_mead::minimise_bounded(|v, b| bounded.value(v, b), &x0, &opts);
        let mut full = prob.evaluator();
        let b = nelder_mead::minimise(|v| full.value(v, f64::INFINITY), &x0, &opts);
        assert_eq!(
            (&a.x, a.evaluations, a.iterations, a.stop),
            (&b.x, b.evaluations, b.iterations, b.stop)
        );
        assert!((a.value - b.value).abs() <= 4.0 * f64::EPSILON * b.value);
        assert!(bounded.stopped_early > 0 && full.stopped_early == 0);
        let reference = prob.objective(&a.x);
        assert!((a.value - reference).abs() <= 3.0 * HINF_TOL * reference);
    }

    #[test]
    fn initial_guess_is_feasible() {
        let prob = TuningProblem::new(&HeliParams::PAPER);
        let g = initial_guess(&prob).unwrap();
        let e = prob.evaluate(&g).unwrap();
        assert!(e.spectral_abscissa < -1.0, "{}", e.spectral_abscissa);
        assert!(e.j >= 1.0 - 1e-9);
        assert_eq!(prob.objective(&g.to_vector()), e.j);
    }
}
