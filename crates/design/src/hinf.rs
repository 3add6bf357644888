//! H-infinity norm of a stable continuous-time system, ||G||_inf = sup_w sigma_max(G(j w)),
//! by the level-set method of Boyd-Balakrishnan with the quadratically convergent update of
//! Bruinsma-Steinbuch.
//!
//! For a level gamma > sigma_max(D), with R = D^T D - gamma^2 I and S = D D^T - gamma^2 I,
//!
//! ```text
//! H(gamma) = [[A - B R^-1 D^T C,      -gamma B R^-1 B^T      ],
//!             [gamma C^T S^-1 C,      -A^T + C^T D R^-1 B^T  ]]
//! ```
//!
//! has an eigenvalue j w exactly when gamma is a singular value of G(j w). Starting from a lower
//! bound (the gain at w = 0, at w = infinity, at the pole magnitudes and at an optional hint,
//! e.g. the peak frequency of a neighbouring system), each step takes the frequencies where
//! sigma_max(G) crosses the level (1 + 2 tol) gamma_lb, evaluates the gain at the (geometric)
//! midpoints of consecutive crossings and raises the lower bound to the largest value found.
//! When no crossing exists the norm lies in [gamma_lb, (1 + 2 tol) gamma_lb].
//!
//! How the work is organised ([`HinfSolver`], one per caller, reused between systems):
//!
//! - A is balanced (a diagonal similarity D^-1 A D) and brought to real Schur form
//!   T = Z^T D^-1 A D Z once per system; the poles are read from T, and every gain
//!   G(j w) = C D Z (j w I - T)^-1 Z^T D^-1 B + D is a quasi-triangular solve, O(n^2) instead of a
//!   dense LU. sigma_max of a matrix with two rows or two columns is the closed form of the
//!   largest eigenvalue of its 2x2 Gram matrix.
//! - Each new lower bound is polished: parabolic steps in log w climb to the local peak (to about
//!   1e-12 relative in the value), so the level set is usually empty at the first level, and the
//!   returned value is the local maximum itself rather than a point within the tolerance of it.
//!   Only attained gains enter the bound, so polishing never overstates the norm.
//! - The Hamiltonian's eigenvalues come from Van Loan's square-reduced method: W = H^2 is
//!   skew-Hamiltonian; an orthogonal symplectic (PVL) reduction brings it to
//!   [[W11, W12], [0, W11^T]] with W11 upper Hessenberg, and the eigenvalues of H are the square
//!   roots +-sqrt(mu) of the n eigenvalues mu of W11 (an n x n problem instead of a 2n x 2n one).
//!   An eigenvalue j w of H is mu = -w^2 < 0. The method loses accuracy only for eigenvalues
//!   small against ||H|| (error about eps ||H||^2 / |lambda|); the crossings only place probes,
//!   and the result is only ever an attained gain.
//! - `reject_at`: a caller that only needs to know whether the norm is below a bound (Nelder-Mead
//!   comparing a trial point with a vertex) stops as soon as an attained gain reaches it; the
//!   answer is then a lower bound >= `reject_at`, and the computation up to that point is the
//!   same as without the bound, so the full computation would have returned at least as much.

use nalgebra::{Complex, DMatrix};

use super::error::DesignError;
use super::linalg;
use super::state_space::StateSpace;

/// Default relative tolerance of [`hinf_norm`].
pub const DEFAULT_REL_TOL: f64 = 1e-10;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HinfNorm {
    /// The norm (a value sigma_max(G(j w)) actually attained at `peak_frequency`).
    pub value: f64,
    /// Frequency of the peak, rad/s; 0 for a peak at DC, infinity when the peak is the
    /// feed-through D (the gain approaches it as w grows).
    pub peak_frequency: f64,
}

/// What [`HinfSolver::norm`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HinfBound {
    /// The norm to the tolerance.
    Norm(HinfNorm),
    /// The computation stopped early: an attained gain (`value`, at `peak_frequency`) reached
    /// `reject_at`, so the norm is at least that.
    AtLeast(HinfNorm),
}

impl HinfBound {
    pub fn value(&self) -> HinfNorm {
        match *self {
            HinfBound::Norm(h) | HinfBound::AtLeast(h) => h,
        }
    }
}

/// Relative step (in log w) below which the polishing of a peak stops.
const POLISH_MIN_STEP: f64 = 1e-7;
/// The polishing stops when the parabola through the last three gains rises less than this
/// (relative) above the best one.
const POLISH_REL_RISE: f64 = 1e-15;
/// First relative step of the polishing.
const POLISH_FIRST_STEP: f64 = 0.02;
/// At most this many polishing rounds (three gains each) per peak.
const POLISH_ROUNDS: usize = 40;

/// The H-infinity norm's workspace: the loaded system in Schur coordinates and every buffer the
/// iteration needs, reused from one system to the next (no allocation per gain or per level,
/// except in the eigenvalue routines of nalgebra and for systems with a feed-through D).
#[derive(Debug, Clone, Default)]
pub struct HinfSolver {
    n: usize,
    m: usize,
    p: usize,
    /// Real Schur form of the balanced A.
    t: DMatrix<f64>,
    /// Z^T D^-1 B and C D Z.
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    d_is_zero: bool,
    /// B B^T and C^T C (for D = 0).
    bbt: DMatrix<f64>,
    ctc: DMatrix<f64>,
    poles: Vec<Complex<f64>>,
    /// Buffers of the gain evaluation.
    x: Vec<Complex<f64>>,
    g: DMatrix<Complex<f64>>,
    /// Buffers of the level set.
    h: DMatrix<f64>,
    w: DMatrix<f64>,
    v: Vec<f64>,
    dots: Vec<f64>,
    crossings: Vec<f64>,
    probes: Vec<f64>,
    /// Gains evaluated and Hamiltonian eigenvalue problems solved since the solver was made.
    pub gain_count: usize,
    pub hamiltonian_count: usize,
}

impl HinfSolver {
    pub fn new() -> HinfSolver {
        HinfSolver::default()
    }

    /// Loads `sys`: balances A, computes its real Schur form and the poles (the same values as
    /// [`StateSpace::poles`], bit for bit), which it returns.
    pub fn load(&mut self, sys: &StateSpace) -> Result<&[Complex<f64>], DesignError> {
        let (n, m, p) = (sys.n_states(), sys.n_inputs(), sys.n_outputs());
        self.n = n;
        self.m = m;
        self.p = p;
        self.d.clone_from(sys.d());
        self.d_is_zero = self.d.iter().all(|&v| v == 0.0);
        self.poles.clear();
        if n == 0 {
            self.t = DMatrix::zeros(0, 0);
            self.b = DMatrix::zeros(0, m);
            self.c = DMatrix::zeros(p, 0);
            return Ok(&self.poles);
        }
        let (z, t, scaling, poles) = linalg::balanced_schur(sys.a())?;
        self.poles = poles;
        // x = D z_b with z_b = Z xi: B -> Z^T D^-1 B, C -> C D Z.
        let mut db = sys.b().clone();
        for (i, mut row) in db.row_iter_mut().enumerate() {
            row /= scaling[i];
        }
        let mut cd = sys.c().clone();
        for (j, mut col) in cd.column_iter_mut().enumerate() {
            col *= scaling[j];
        }
        self.b = z.tr_mul(&db);
        self.c = cd * &z;
        self.t = t;
        self.bbt = &self.b * self.b.transpose();
        self.ctc = self.c.tr_mul(&self.c);
        self.x.resize(n * m, Complex::new(0.0, 0.0));
        self.g = DMatrix::zeros(p, m);
        self.h = DMatrix::zeros(2 * n, 2 * n);
        self.w = DMatrix::zeros(2 * n, 2 * n);
        self.v.resize(n, 0.0);
        self.dots.resize(2 * n, 0.0);
        Ok(&self.poles)
    }

    /// The poles of the loaded system.
    pub fn poles(&self) -> &[Complex<f64>] {
        &self.poles
    }

    /// sigma_max(G(j omega)) of the loaded system (omega may be infinite: sigma_max(D)).
    pub fn gain(&mut self, omega: f64) -> Result<f64, DesignError> {
        self.gain_count += 1;
        let (n, m, p) = (self.n, self.m, self.p);
        for (g, &d) in self.g.iter_mut().zip(self.d.iter()) {
            *g = Complex::new(d, 0.0);
        }
        if omega.is_infinite() || n == 0 {
            return Ok(sigma_max_small(&self.g));
        }
        // (j omega I - T) X = B by block back substitution: T is quasi-upper-triangular, its
        // 2x2 diagonal blocks (complex pole pairs) are solved by Gaussian elimination with
        // partial pivoting. T and X are column-major slices.
        let t = self.t.as_slice();
        let x = &mut self.x;
        for (xk, bk) in x.iter_mut().zip(self.b.as_slice()) {
            *xk = Complex::new(*bk, 0.0);
        }
        let jw = Complex::new(0.0, omega);
        let mut k = n;
        while k > 0 {
            let two = k >= 2 && t[(k - 2) * n + k - 1] != 0.0;
            let lo = if two { k - 2 } else { k - 1 };
            for col in 0..m {
                let xc = &mut x[col * n..(col + 1) * n];
                // Right-hand side of the block: b - (-T[block, k..]) x[k..].
                for i in lo..k {
                    let mut s = xc[i];
                    for j in k..n {
                        s += t[j * n + i] * xc[j];
                    }
                    xc[i] = s;
                }
                if two {
                    let (i0, i1) = (lo, lo + 1);
                    let mut a = [
                        [jw - t[i0 * n + i0], Complex::new(-t[i1 * n + i0], 0.0)],
                        [Complex::new(-t[i0 * n + i1], 0.0), jw - t[i1 * n + i1]],
                    ];
                    let mut r = [xc[i0], xc[i1]];
                    if a[1][0].norm_sqr() > a[0][0].norm_sqr() {
                        a.swap(0, 1);
                        r.swap(0, 1);
                    }
                    if a[0][0] == Complex::new(0.0, 0.0) {
                        return Err(on_a_pole());
                    }
                    let l = a[1][0] / a[0][0];
                    let u11 = a[1][1] - l * a[0][1];
                    if u11 == Complex::new(0.0, 0.0) {
                        return Err(on_a_pole());
                    }
                    let x1 = (r[1] - l * r[0]) / u11;
                    xc[i1] = x1;
                    xc[i0] = (r[0] - a[0][1] * x1) / a[0][0];
                } else {
                    let pivot = jw - t[lo * n + lo];
                    if pivot == Complex::new(0.0, 0.0) {
                        return Err(on_a_pole());
                    }
                    xc[lo] /= pivot;
                }
            }
            k = lo;
        }
        let c = self.c.as_slice();
        for j in 0..m {
            let xc = &x[j * n..(j + 1) * n];
            for i in 0..p {
                let mut s = self.g[(i, j)];
                for (kk, xk) in xc.iter().enumerate() {
                    s += c[kk * p + i] * xk;
                }
                self.g[(i, j)] = s;
            }
        }
        Ok(sigma_max_small(&self.g))
    }

    /// ||G||_inf of the loaded system to relative tolerance `rel_tol`, starting from the
    /// frequency `hint` (if any) besides 0, infinity and the pole magnitudes; stops early with
    /// [`HinfBound::AtLeast`] once an attained gain is >= `reject_at` (f64::INFINITY: never).
    /// Errors with [`DesignError::Unstable`] when a pole has Re >= 0.
    pub fn norm(
        &mut self,
        rel_tol: f64,
        hint: Option<f64>,
        reject_at: f64,
    ) -> Result<HinfBound, DesignError> {
        let abscissa = self
            .poles
            .iter()
            .map(|l| l.re)
            .fold(f64::NEG_INFINITY, f64::max);
        if abscissa >= 0.0 {
            return Err(DesignError::Unstable {
                spectral_abscissa: abscissa,
            });
        }
        let mut best = HinfNorm {
            value: self.gain(f64::INFINITY)?,
            peak_frequency: f64::INFINITY,
        };
        let rejected = |b: &HinfNorm| b.value >= reject_at;
        if rejected(&best) {
            return Ok(HinfBound::AtLeast(best));
        }
        self.consider(0.0, &mut best)?;
        if let Some(w) = hint.filter(|w| w.is_finite() && *w > 0.0) {
            // A neighbour's peak replaces the pole magnitudes as the first guess.
            self.consider(w, &mut best)?;
        } else {
            for k in 0..self.poles.len() {
                let l = self.poles[k];
                if l.im >= 0.0 {
                    self.consider(l.norm(), &mut best)?;
                }
            }
        }
        if rejected(&best) {
            return Ok(HinfBound::AtLeast(best));
        }
        if self.n == 0 || best.value == 0.0 {
            return Ok(HinfBound::Norm(best));
        }
        self.polish(&mut best, reject_at)?;
        if rejected(&best) {
            return Ok(HinfBound::AtLeast(best));
        }
        for _ in 0..100 {
            let level = (1.0 + 2.0 * rel_tol) * best.value;
            self.crossing_frequencies(level)?;
            if self.crossings.is_empty() {
                return Ok(HinfBound::Norm(best));
            }
            // Intervals where the gain may exceed the level: between consecutive crossings,
            // plus below the first and above the last one (covers a peak near 0 or beyond the
            // last crossing when roundoff hid its partner).
            let w = &self.crossings;
            self.probes.clear();
            self.probes.extend([w[0] * 0.5, w[w.len() - 1] * 2.0]);
            for pair in w.windows(2) {
                self.probes.push(if pair[0] > 0.0 {
                    (pair[0] * pair[1]).sqrt()
                } else {
                    0.5 * pair[1]
                });
            }
            let before = best.value;
            for k in 0..self.probes.len() {
                let omega = self.probes[k];
                self.consider(omega, &mut best)?;
            }
            if best.value <= level {
                // The crossings were roundoff artefacts of eigenvalues close to the axis: no
                // frequency beats the level, so the bound is within the tolerance.
                return Ok(HinfBound::Norm(best));
            }
            if best.value > before {
                self.polish(&mut best, reject_at)?;
            }
            if rejected(&best) {
                return Ok(HinfBound::AtLeast(best));
            }
        }
        Err(DesignError::NoConvergence("the H-infinity bisection"))
    }

    fn consider(&mut self, omega: f64, best: &mut HinfNorm) -> Result<(), DesignError> {
        let g = self.gain(omega)?;
        if g > best.value {
            *best = HinfNorm {
                value: g,
                peak_frequency: omega,
            };
        }
        Ok(())
    }

    /// Climbs from `best` to the local peak by parabolic steps in log w (three gains a round,
    /// the step shrinking tenfold a round until the parabola's rise is below rounding).
    fn polish(&mut self, best: &mut HinfNorm, reject_at: f64) -> Result<(), DesignError> {
        let w0 = best.peak_frequency;
        if !(w0.is_finite() && w0 > 0.0) {
            return Ok(());
        }
        let mut h = POLISH_FIRST_STEP;
        for _ in 0..POLISH_ROUNDS {
            if best.value >= reject_at || h < POLISH_MIN_STEP {
                break;
            }
            let w = best.peak_frequency;
            let g = best.value;
            let (wl, wr) = (w * (-h).exp(), w * h.exp());
            let gl = self.gain(wl)?;
            let gr = self.gain(wr)?;
            if gl > g || gr > g {
                // Uphill: move there and take a larger step.
                *best = if gr >= gl {
                    HinfNorm {
                        value: gr,
                        peak_frequency: wr,
                    }
                } else {
                    HinfNorm {
                        value: gl,
                        peak_frequency: wl,
                    }
                };
                h = (2.0 * h).min(0.5);
                continue;
            }
            let curvature = gl - 2.0 * g + gr;
            if curvature.is_nan() || curvature >= 0.0 {
                // Flat to rounding at this step: the peak is as good as found.
                break;
            }
            let delta = 0.5 * h * (gl - gr) / curvature;
            // The parabola's rise from the centre to its vertex: below rounding, the centre is
            // the peak.
            let rise = 0.25 * (gr - gl) * delta / h;
            if rise <= POLISH_REL_RISE * g {
                break;
            }
            self.consider(w * delta.exp(), best)?;
            h *= 0.1;
        }
        Ok(())
    }

    /// The positive frequencies w with j w (numerically) an eigenvalue of H(level), sorted, in
    /// `self.crossings`.
    fn crossing_frequencies(&mut self, gamma: f64) -> Result<(), DesignError> {
        self.hamiltonian_count += 1;
        let n = self.n;
        self.fill_hamiltonian(gamma)?;
        let scale = self.h.norm().max(1.0);
        self.w.gemm(1.0, &self.h, &self.h, 0.0);
        pvl_reduce(&mut self.w, n, &mut self.v, &mut self.dots);
        let w11 = self.w.view((0, 0), (n, n)).into_owned();
        let mu = linalg::eigenvalues(&w11)?;
        self.crossings.clear();
        for m in mu {
            // lambda = sqrt(mu) with Re >= 0; j w is lambda with a roundoff-sized real part.
            // Roundoff moves imaginary eigenvalues off the axis by about eps * ||H||; this
            // margin also accepts a few stable eigenvalues close to the axis, which costs one
            // extra gain evaluation but never a wrong result (the update only uses attained
            // gains).
            let l = m.sqrt();
            if l.re.abs() <= 1e-8 * scale {
                self.crossings.push(l.im.abs());
            }
        }
        self.crossings.sort_by(f64::total_cmp);
        Ok(())
    }

    /// H(gamma) of the loaded system (Schur coordinates) into `self.h`.
    fn fill_hamiltonian(&mut self, gamma: f64) -> Result<(), DesignError> {
        let n = self.n;
        let h = &mut self.h;
        if self.d_is_zero {
            // R = S = -gamma^2 I: H = [[T, B B^T / gamma], [-C^T C / gamma, -T^T]].
            for j in 0..n {
                for i in 0..n {
                    h[(i, j)] = self.t[(i, j)];
                    h[(i, n + j)] = self.bbt[(i, j)] / gamma;
                    h[(n + i, j)] = -self.ctc[(i, j)] / gamma;
                    h[(n + i, n + j)] = -self.t[(j, i)];
                }
            }
            return Ok(());
        }
        general_hamiltonian(&self.t, &self.b, &self.c, &self.d, gamma, h).ok_or(
            DesignError::NoConvergence("the H-infinity level set (singular R)"),
        )
    }
}

/// H(gamma) of (A, B, C, D) by the formula of the module header into `h` (2n x 2n); None when
/// R or S is singular (gamma = a singular value of D).
fn general_hamiltonian(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
    gamma: f64,
    h: &mut DMatrix<f64>,
) -> Option<()> {
    let (n, m, p) = (a.nrows(), b.ncols(), c.nrows());
    let g2 = gamma * gamma;
    let r = d.transpose() * d - DMatrix::<f64>::identity(m, m) * g2;
    let s = d * d.transpose() - DMatrix::<f64>::identity(p, p) * g2;
    // Both are negative definite for gamma > sigma_max(D): LU is enough.
    let r_inv = r.lu().try_inverse()?;
    let s_inv = s.lu().try_inverse()?;
    let br = b * &r_inv;
    h.view_mut((0, 0), (n, n))
        .copy_from(&(a - &br * d.transpose() * c));
    h.view_mut((0, n), (n, n))
        .copy_from(&(&br * b.transpose() * (-gamma)));
    h.view_mut((n, 0), (n, n))
        .copy_from(&(c.transpose() * &s_inv * c * gamma));
    h.view_mut((n, n), (n, n))
        .copy_from(&(-a.transpose() + c.transpose() * d * &br.transpose()));
    Some(())
}

/// j omega is a pole: only reachable for a system on the stability boundary, which the callers
/// reject first.
fn on_a_pole() -> DesignError {
    DesignError::Unstable {
        spectral_abscissa: 0.0,
    }
}

/// sigma_max of a small complex matrix: the Euclidean norm of a row or column, the closed-form
/// largest eigenvalue of the 2x2 Gram matrix for two rows or columns, an SVD otherwise.
fn sigma_max_small(g: &DMatrix<Complex<f64>>) -> f64 {
    let (p, m) = g.shape();
    if p == 0 || m == 0 {
        return 0.0;
    }
    if p == 1 || m == 1 {
        return g.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    }
    let gram =
        |a: &mut f64, b: &mut Complex<f64>, c: &mut f64, x: Complex<f64>, y: Complex<f64>| {
            *a += x.norm_sqr();
            *c += y.norm_sqr();
            *b += x.conj() * y;
        };
    let (mut a, mut b, mut c) = (0.0, Complex::new(0.0, 0.0), 0.0);
    if m == 2 {
        for i in 0..p {
            gram(&mut a, &mut b, &mut c, g[(i, 0)], g[(i, 1)]);
        }
    } else if p == 2 {
        for j in 0..m {
            gram(&mut a, &mut b, &mut c, g[(0, j)], g[(1, j)]);
        }
    } else {
        return linalg::sigma_max(g);
    }
    // Largest eigenvalue of [[a, b], [conj(b), c]]: the mean plus the half-spread, both >= 0,
    // so no cancellation.
    (0.5 * (a + c) + (0.5 * (a - c)).hypot(b.norm())).sqrt()
}

/// Applies the reflector I - tau v v^T (v[0] = 1) on the index set `start..start + v.len()` of
/// the rows and then of the columns of `w`, and the same on `n + start..`: the orthogonal
/// symplectic similarity (U (+) U) W (U (+) U). Columns before `first_col` are zero in the rows
/// the reflector touches and are skipped. `w` is column-major, 2n x 2n.
fn apply_double_reflector(
    w: &mut [f64],
    n: usize,
    start: usize,
    first_col: usize,
    v: &[f64],
    tau: f64,
    dots: &mut [f64],
) {
    let size = 2 * n;
    let len = v.len();
    for offset in [start, n + start] {
        // Rows: W[S, j] -= tau v (v^T W[S, j]) for every column j.
        for col in first_col..size {
            let c = &mut w[col * size + offset..col * size + offset + len];
            let dot: f64 = v.iter().zip(c.iter()).map(|(a, b)| a * b).sum();
            let s = tau * dot;
            if s != 0.0 {
                for (ck, vk) in c.iter_mut().zip(v) {
                    *ck -= s * vk;
                }
            }
        }
        // Columns: W[:, S] -= tau (W[:, S] v) v^T.
        let dots = &mut dots[..size];
        dots.fill(0.0);
        for (k, vk) in v.iter().enumerate() {
            let c = &w[(offset + k) * size..(offset + k + 1) * size];
            for (d, ck) in dots.iter_mut().zip(c) {
                *d += vk * ck;
            }
        }
        for (k, vk) in v.iter().enumerate() {
            let f = tau * vk;
            let c = &mut w[(offset + k) * size..(offset + k + 1) * size];
            for (ck, d) in c.iter_mut().zip(dots.iter()) {
                *ck -= f * d;
            }
        }
    }
}

/// The Householder reflector that maps x to (beta, 0, ..., 0): returns tau and writes v
/// (v[0] = 1) into `v`; tau = 0 when x is already of that form.
fn householder(x: &[f64], v: &mut [f64]) -> f64 {
    let alpha = x[0];
    let tail: f64 = x[1..].iter().map(|t| t * t).sum();
    if tail == 0.0 {
        return 0.0;
    }
    let norm = (alpha * alpha + tail).sqrt();
    let beta = if alpha >= 0.0 { -norm } else { norm };
    let v0 = alpha - beta;
    v[0] = 1.0;
    for (vk, xk) in v[1..].iter_mut().zip(&x[1..]) {
        *vk = xk / v0;
    }
    (beta - alpha) / beta
}

/// The PVL reduction of a 2n x 2n skew-Hamiltonian W by orthogonal symplectic similarities
/// (Van Loan 1984; Benner, Kressner, Mehrmann 2005, Algorithm 1): afterwards W[0..n, 0..n] is
/// upper Hessenberg and, up to roundoff, W[n.., 0..n] = 0, so the eigenvalues of W are those of
/// W[0..n, 0..n], each twice. `v` and `dots` are buffers of at least n and 2n entries.
fn pvl_reduce(wm: &mut DMatrix<f64>, n: usize, v: &mut [f64], dots: &mut [f64]) {
    let size = 2 * n;
    let w = wm.as_mut_slice();
    let mut x = vec![0.0; n];
    for j in 0..n.saturating_sub(1) {
        let len = n - j - 1;
        let xs = &mut x[..len];
        // 1. Annihilate W[n + j + 2.., j] against W[n + j + 1, j].
        xs.copy_from_slice(&w[j * size + n + j + 1..j * size + size]);
        let tau = householder(xs, &mut v[..len]);
        if tau != 0.0 {
            apply_double_reflector(w, n, j + 1, j, &v[..len], tau, dots);
        }
        // 2. A symplectic Givens rotation in the plane (j + 1, n + j + 1) annihilates
        // W[n + j + 1, j] against W[j + 1, j].
        let (k, l) = (j + 1, n + j + 1);
        let (a, b) = (w[j * size + k], w[j * size + l]);
        if b != 0.0 {
            let r = a.hypot(b);
            let (c, s) = (a / r, b / r);
            for col in j..size {
                let (wk, wl) = (w[col * size + k], w[col * size + l]);
                w[col * size + k] = c * wk + s * wl;
                w[col * size + l] = -s * wk + c * wl;
            }
            let (ck, cl) = w.split_at_mut(l * size);
            let ck = &mut ck[k * size..(k + 1) * size];
            let cl = &mut cl[..size];
            for (wk, wl) in ck.iter_mut().zip(cl.iter_mut()) {
                let (a, b) = (*wk, *wl);
                *wk = c * a + s * b;
                *wl = -s * a + c * b;
            }
        }
        // 3. Annihilate W[j + 2..n, j] against W[j + 1, j].
        xs.copy_from_slice(&w[j * size + j + 1..j * size + n]);
        let tau = householder(xs, &mut v[..len]);
        if tau != 0.0 {
            apply_double_reflector(w, n, j + 1, j, &v[..len], tau, dots);
        }
    }
}

/// The eigenvalues of the Hamiltonian H = [[A, G], [F, -A^T]] (n x n blocks, G and F
/// symmetric) by the square-reduced method of [`HinfSolver`]: n values with Re >= 0, each
/// standing for the pair +-lambda. For tests and the oracle interface.
pub fn hamiltonian_eigenvalues(h: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, DesignError> {
    let size = h.nrows();
    if !size.is_multiple_of(2) || h.ncols() != size {
        return Err(DesignError::Shape(format!(
            "a Hamiltonian is 2n x 2n, not {size}x{}",
            h.ncols()
        )));
    }
    let n = size / 2;
    let mut w = h * h;
    let (mut v, mut dots) = (vec![0.0; n], vec![0.0; size]);
    pvl_reduce(&mut w, n, &mut v, &mut dots);
    let w11 = w.view((0, 0), (n, n)).into_owned();
    Ok(linalg::eigenvalues(&w11)?
        .into_iter()
        .map(|m| {
            let l = m.sqrt();
            if l.re < 0.0 { -l } else { l }
        })
        .collect())
}

/// ||G||_inf of a stable system to relative tolerance `rel_tol` (use [`DEFAULT_REL_TOL`]).
/// Errors with [`DesignError::Unstable`] when a pole has Re >= 0.
pub fn hinf_norm(sys: &StateSpace, rel_tol: f64) -> Result<HinfNorm, DesignError> {
    let mut solver = HinfSolver::new();
    solver.load(sys)?;
    Ok(solver.norm(rel_tol, None, f64::INFINITY)?.value())
}

// The level-set iteration of the documented tuning, unchanged.

fn dense_gain(sys: &StateSpace, omega: f64) -> Result<f64, DesignError> {
    if omega.is_infinite() {
        return Ok(linalg::sigma_max(
            &sys.d().map(|v| nalgebra::Complex::new(v, 0.0)),
        ));
    }
    sys.frequency_response(omega)
        .map(|g| linalg::sigma_max(&g))
        .ok_or(DesignError::Unstable {
            spectral_abscissa: 0.0,
        })
}

fn dense_hamiltonian(sys: &StateSpace, gamma: f64) -> Option<DMatrix<f64>> {
    let n = sys.n_states();
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    general_hamiltonian(sys.a(), sys.b(), sys.c(), sys.d(), gamma, &mut h)?;
    Some(h)
}

/// Positive frequencies w with j w (numerically) an eigenvalue of H(gamma), sorted.
fn dense_crossing_frequencies(h: &DMatrix<f64>) -> Result<Vec<f64>, DesignError> {
    let scale = h.norm().max(1.0);
    let mut w: Vec<f64> = linalg::eigenvalues(h)?
        .iter()
        // Roundoff moves imaginary eigenvalues off the axis by about eps * ||H||; this margin
        // also accepts a few stable eigenvalues close to the axis, which costs one extra gain
        // evaluation but never a wrong result (the update only uses attained gains).
        .filter(|l| l.re.abs() <= 1e-8 * scale && l.im >= 0.0)
        .map(|l| l.im)
        .collect();
    w.sort_by(f64::total_cmp);
    Ok(w)
}

/// The level-set iteration as it was before [`HinfSolver`], with the poles (eigenvalues of A)
/// already computed by the caller: dense-LU gains, no hint, no polishing (the value is the best
/// probe, up to 2 `rel_tol` below the norm), nalgebra's Schur form of the 2n x 2n Hamiltonian.
/// It is kept bit for bit because the documented robustness tuning (`cargo xtask design`,
/// J = 1.115177) follows a Nelder-Mead path that depends on these values to the last bit
/// (docs/design.md, "Why the Rust and scipy searches differ"); [`HinfSolver`] is the
/// H-infinity norm everywhere else.
pub fn hinf_norm_with_poles(
    sys: &StateSpace,
    poles: &[nalgebra::Complex<f64>],
    rel_tol: f64,
) -> Result<HinfNorm, DesignError> {
    let abscissa = poles.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
    if abscissa >= 0.0 {
        return Err(DesignError::Unstable {
            spectral_abscissa: abscissa,
        });
    }
    let mut best = HinfNorm {
        value: dense_gain(sys, f64::INFINITY)?,
        peak_frequency: f64::INFINITY,
    };
    let consider = |omega: f64, best: &mut HinfNorm| -> Result<(), DesignError> {
        let g = dense_gain(sys, omega)?;
        if g > best.value {
            *best = HinfNorm {
                value: g,
                peak_frequency: omega,
            };
        }
        Ok(())
    };
    consider(0.0, &mut best)?;
    for l in poles {
        if l.im >= 0.0 {
            consider(l.norm(), &mut best)?;
        }
    }
    if sys.n_states() == 0 || best.value == 0.0 {
        return Ok(best);
    }
    for _ in 0..100 {
        let level = (1.0 + 2.0 * rel_tol) * best.value;
        let Some(h) = dense_hamiltonian(sys, level) else {
            return Err(DesignError::NoConvergence(
                "the H-infinity level set (singular R)",
            ));
        };
        let w = dense_crossing_frequencies(&h)?;
        if w.is_empty() {
            return Ok(best);
        }
        // Intervals where the gain may exceed the level: between consecutive crossings, plus
        // below the first and above the last one (covers a peak near 0 or beyond the last
        // crossing when roundoff hid its partner).
        let mut probes = vec![w[0] * 0.5, w[w.len() - 1] * 2.0];
        for pair in w.windows(2) {
            probes.push(if pair[0] > 0.0 {
                (pair[0] * pair[1]).sqrt()
            } else {
                0.5 * pair[1]
            });
        }
        for omega in probes {
            consider(omega, &mut best)?;
        }
        if best.value <= level {
            // The crossings were roundoff artefacts of eigenvalues close to the axis: no
            // frequency beats the level, so the bound is within the tolerance.
            return Ok(best);
        }
    }
    Err(DesignError::NoConvergence("the H-infinity bisection"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ss(a: &[f64], b: &[f64], c: &[f64], d: &[f64], n: usize, m: usize, p: usize) -> StateSpace {
        StateSpace::new(
            DMatrix::from_row_slice(n, n, a),
            DMatrix::from_row_slice(n, m, b),
            DMatrix::from_row_slice(p, n, c),
            DMatrix::from_row_slice(p, m, d),
        )
        .unwrap()
    }

    /// The gain by a dense LU and a full SVD, independently of the solver.
    fn gain_at(sys: &StateSpace, omega: f64) -> f64 {
        linalg::sigma_max(&sys.frequency_response(omega).unwrap())
    }

    fn mimo() -> StateSpace {
        let a = [
            -1.0, 2.0, 0.0, 0.5, -3.0, -0.2, 1.0, 0.0, 0.0, 0.3, -0.4, 4.0, 0.0, 0.0, -4.0, -0.4,
        ];
        let b = [1.0, 0.0, 0.5, 1.0, 0.0, -1.0, 2.0, 0.3];
        let c = [1.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.5, 0.5, 0.5, 0.5];
        let d = [0.1, 0.0, 0.0, 0.2, -0.3, 0.1];
        ss(&a, &b, &c, &d, 4, 2, 3)
    }

    #[test]
    fn first_order_is_b_c_over_a_at_dc() {
        // G(s) = b c / (s - a) with a < 0: the peak is |b c / a| at w = 0.
        let (a, b, c) = (-2.5, 3.0, -0.7);
        let r = hinf_norm(&ss(&[a], &[b], &[c], &[0.0], 1, 1, 1), 1e-10).unwrap();
        assert!((r.value - (b * c / a).abs()).abs() < 1e-12);
        assert_eq!(r.peak_frequency, 0.0);
    }

    #[test]
    fn peak_at_infinity_with_feedthrough() {
        // G(s) = 2 - 1 / (s + 1): |G(jw)| rises from 1 at DC to 2 as w grows.
        let r = hinf_norm(&ss(&[-1.0], &[1.0], &[-1.0], &[2.0], 1, 1, 1), 1e-10).unwrap();
        assert!((r.value - 2.0).abs() < 1e-12);
        assert!(r.peak_frequency.is_infinite());
    }

    #[test]
    fn lightly_damped_second_order_resonance() {
        // G(s) = w0^2 / (s^2 + 2 z w0 s + w0^2): peak 1 / (2 z sqrt(1 - z^2)) at
        // w0 sqrt(1 - 2 z^2).
        let (z, w0): (f64, f64) = (0.005, 3.0);
        let sys = ss(
            &[0.0, 1.0, -w0 * w0, -2.0 * z * w0],
            &[0.0, w0 * w0],
            &[1.0, 0.0],
            &[0.0],
            2,
            1,
            1,
        );
        let r = hinf_norm(&sys, 1e-10).unwrap();
        let peak = 1.0 / (2.0 * z * (1.0 - z * z).sqrt());
        assert!(
            (r.value - peak).abs() < 1e-12 * peak,
            "{} vs {peak}",
            r.value
        );
        let w_peak = w0 * (1.0 - 2.0 * z * z).sqrt();
        assert!((r.peak_frequency - w_peak).abs() < 1e-5 * w_peak);
    }

    #[test]
    fn mimo_with_feedthrough_bounds_a_dense_sweep() {
        // No frequency of a dense logarithmic sweep exceeds the norm, the best one comes within
        // the sweep's resolution, and the norm is attained at the reported frequency.
        let sys = mimo();
        let r = hinf_norm(&sys, 1e-10).unwrap();
        let mut sweep_max: f64 = 0.0;
        for k in 0..20_001 {
            let w = 10f64.powf(-3.0 + 6.0 * k as f64 / 20_000.0);
            sweep_max = sweep_max.max(gain_at(&sys, w));
        }
        assert!(sweep_max <= r.value * (1.0 + 1e-12));
        assert!(
            sweep_max >= r.value * (1.0 - 1e-5),
            "{sweep_max} vs {}",
            r.value
        );
        assert!((gain_at(&sys, r.peak_frequency) - r.value).abs() < 1e-13 * r.value);
    }

    #[test]
    fn schur_gains_match_dense_gains() {
        let sys = mimo();
        let mut s = HinfSolver::new();
        s.load(&sys).unwrap();
        for w in [0.0, 1e-3, 0.7, 3.9, 4.0, 55.0, 1e4] {
            let (fast, dense) = (s.gain(w).unwrap(), gain_at(&sys, w));
            assert!(
                (fast - dense).abs() <= 1e-13 * dense,
                "{w}: {fast} vs {dense}"
            );
        }
        assert_eq!(s.poles(), sys.poles().unwrap().as_slice());
    }

    #[test]
    fn hamiltonian_eigenvalues_match_the_dense_schur_form() {
        // The square-reduced eigenvalues against nalgebra's Schur form of H itself.
        let sys = mimo();
        let mut s = HinfSolver::new();
        s.load(&sys).unwrap();
        for gamma in [1.0, 2.5, 10.0] {
            s.fill_hamiltonian(gamma).unwrap();
            let fast = hamiltonian_eigenvalues(&s.h).unwrap();
            let dense = linalg::eigenvalues(&s.h).unwrap();
            assert_eq!(fast.len(), 4);
            let scale = s.h.norm();
            // Every computed lambda (standing for +-lambda) is an eigenvalue, and every
            // eigenvalue is one of the +-lambda.
            let near = |x: &Complex<f64>, set: &[Complex<f64>]| {
                set.iter()
                    .map(|y| (x - y).norm().min((x + y).norm()))
                    .fold(f64::INFINITY, f64::min)
            };
            for x in &fast {
                assert!(near(x, &dense) < 1e-10 * scale, "{gamma}: {x} in {dense:?}");
            }
            for y in &dense {
                assert!(near(y, &fast) < 1e-10 * scale, "{gamma}: {y} in {fast:?}");
            }
        }
    }

    #[test]
    fn a_bound_stops_early_with_a_lower_bound() {
        let sys = mimo();
        let full = hinf_norm(&sys, 1e-10).unwrap();
        let mut s = HinfSolver::new();
        s.load(&sys).unwrap();
        let r = s.norm(1e-10, None, 0.5 * full.value).unwrap();
        let HinfBound::AtLeast(lb) = r else {
            panic!("{r:?}")
        };
        assert!(lb.value >= 0.5 * full.value && lb.value <= full.value);
        assert_eq!(s.hamiltonian_count, 0);
        // A hint changes the path, not the norm.
        let r = s.norm(1e-10, Some(1.3), f64::INFINITY).unwrap();
        assert!((r.value().value - full.value).abs() < 1e-12 * full.value);
    }

    #[test]
    fn unstable_is_an_error() {
        let r = hinf_norm(&ss(&[0.1], &[1.0], &[1.0], &[0.0], 1, 1, 1), 1e-10);
        assert!(matches!(r, Err(DesignError::Unstable { .. })));
    }
}
