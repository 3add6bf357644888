//! Small dense linear-algebra helpers the design tools share: eigenvalues that fail instead of
//! looping, the continuous Lyapunov equation, the PBH rank test.

use nalgebra::{Complex, DMatrix, DVector};

use super::error::DesignError;

/// Eigenvalues of a real square matrix, through a balanced real Schur form. Balancing
/// (Parlett-Reinsch, a diagonal similarity) leaves the eigenvalues unchanged and makes the QR
/// iteration far more accurate on badly scaled matrices such as Hamiltonians.
pub fn eigenvalues(m: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, DesignError> {
    if m.nrows() == 0 {
        return Ok(Vec::new());
    }
    Ok(balanced_schur(m)?.3)
}

/// The balanced real Schur form of `m`: (Z, T, d, eigenvalues) with D^-1 m D = Z T Z^T,
/// D = diag(d), T quasi-upper-triangular, and the eigenvalues read from T (those of
/// [`eigenvalues`]). `m` must not be empty.
pub fn balanced_schur(m: &DMatrix<f64>) -> Result<SchurForm, DesignError> {
    let n = m.nrows();
    if m.iter().any(|v| !v.is_finite()) {
        return Err(DesignError::NonFinite(
            "matrix passed to the eigenvalue solver",
        ));
    }
    let mut balanced = m.clone();
    let d = nalgebra::linalg::balancing::balance_parlett_reinsch(&mut balanced);
    // The iteration limit turns a (rare) QR stall into an error instead of an endless loop.
    let schur = nalgebra::linalg::Schur::try_new(balanced, f64::EPSILON, 200 * n.max(4))
        .ok_or(DesignError::NoConvergence("the real Schur (QR) iteration"))?;
    let values = schur.complex_eigenvalues().iter().copied().collect();
    let (z, t) = schur.unpack();
    Ok((z, t, d, values))
}

/// (Z, T, balancing diagonal, eigenvalues) of [`balanced_schur`].
pub type SchurForm = (DMatrix<f64>, DMatrix<f64>, DVector<f64>, Vec<Complex<f64>>);

/// Largest real part of the eigenvalues.
pub fn spectral_abscissa(m: &DMatrix<f64>) -> Result<f64, DesignError> {
    Ok(eigenvalues(m)?
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max))
}

/// Solves A^T X + X A + Q = 0 for X (Q symmetric gives X symmetric), through the Kronecker
/// form (I (x) A^T + A^T (x) I) vec(X) = -vec(Q) with a fully pivoted LU. Adequate for the
/// design tools' sizes (n <= 14, so at most 196 unknowns); errors when A has eigenvalues
/// l_i + l_j = 0 (the equation is then singular).
pub fn solve_lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, DesignError> {
    let n = a.nrows();
    let at = a.transpose();
    let mut big = DMatrix::<f64>::zeros(n * n, n * n);
    // Column-major vec: vec(A^T X) = (I (x) A^T) vec(X), vec(X A) = (A^T (x) I) vec(X).
    for j in 0..n {
        for i in 0..n {
            let row = j * n + i;
            for k in 0..n {
                big[(row, j * n + k)] += at[(i, k)];
                big[(row, k * n + i)] += a[(k, j)];
            }
        }
    }
    let rhs = DMatrix::from_iterator(n * n, 1, q.iter().map(|v| -v));
    let sol = big
        .full_piv_lu()
        .solve(&rhs)
        .ok_or(DesignError::NoConvergence(
            "the Lyapunov solve (singular operator)",
        ))?;
    let x = DMatrix::from_iterator(n, n, sol.iter().copied());
    Ok(symmetric_part(&x))
}

pub fn symmetric_part(x: &DMatrix<f64>) -> DMatrix<f64> {
    (x + x.transpose()) * 0.5
}

/// Largest singular value of a complex matrix (0 for an empty one).
pub fn sigma_max(m: &DMatrix<Complex<f64>>) -> f64 {
    if m.is_empty() {
        return 0.0;
    }
    m.clone()
        .svd(false, false)
        .singular_values
        .iter()
        .fold(0.0, |acc: f64, &s| acc.max(s))
}

/// Iteration limit of the SVD in [`sigma_min`]. nalgebra's `svd()` iterates without a limit
/// and, for some badly scaled matrices met by the design searches, never returns; a converging
/// SVD takes a few dozen iterations, so the limit changes no result that has one.
const MAX_SVD_ITERATIONS: usize = 10_000;

fn sigma_min(m: &DMatrix<Complex<f64>>) -> Result<f64, DesignError> {
    let svd =
        nalgebra::linalg::SVD::try_new(m.clone(), false, false, f64::EPSILON, MAX_SVD_ITERATIONS)
            .ok_or(DesignError::NoConvergence("the SVD of the PBH rank test"))?;
    Ok(svd
        .singular_values
        .iter()
        .fold(f64::INFINITY, |acc: f64, &s| acc.min(s)))
}

/// PBH test: the first eigenvalue l of A with Re(l) >= -margin for which [A - l I, B] (when
/// `stack_right`) or [A - l I; B] (otherwise) loses rank, relative to `rel_tol` times the
/// scale of the blocks. Returns that eigenvalue, or None when every such mode is reachable
/// (resp. observable).
pub fn pbh_defect(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    stack_right: bool,
    margin: f64,
    rel_tol: f64,
) -> Result<Option<Complex<f64>>, DesignError> {
    let n = a.nrows();
    let scale = a.norm().max(b.norm()).max(1.0);
    for l in eigenvalues(a)? {
        if l.re < -margin {
            continue;
        }
        let shifted = a.map(|v| Complex::new(v, 0.0)) - DMatrix::<Complex<f64>>::identity(n, n) * l;
        let bc = b.map(|v| Complex::new(v, 0.0));
        let stacked = if stack_right {
            let mut m = DMatrix::zeros(n, n + b.ncols());
            m.view_mut((0, 0), (n, n)).copy_from(&shifted);
            m.view_mut((0, n), (n, b.ncols())).copy_from(&bc);
            m
        } else {
            let mut m = DMatrix::zeros(n + b.nrows(), n);
            m.view_mut((0, 0), (n, n)).copy_from(&shifted);
            m.view_mut((n, 0), (b.nrows(), n)).copy_from(&bc);
            m
        };
        if sigma_min(&stacked)? <= rel_tol * scale {
            return Ok(Some(l));
        }
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lyapunov_residual_is_small() {
        let a = DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.0, 0.0, -3.0, 1.0, 0.5, 0.0, -2.0]);
        let q = DMatrix::from_row_slice(3, 3, &[2.0, 0.1, 0.0, 0.1, 1.0, 0.3, 0.0, 0.3, 4.0]);
        let x = solve_lyapunov(&a, &q).unwrap();
        let res = a.transpose() * &x + &x * &a + &q;
        assert!(res.norm() < 1e-12 * q.norm());
    }

    #[test]
    fn eigenvalues_of_a_rotation_block() {
        let m = DMatrix::from_row_slice(2, 2, &[-1.0, 3.0, -3.0, -1.0]);
        let mut e = eigenvalues(&m).unwrap();
        e.sort_by(|x, y| x.im.total_cmp(&y.im));
        assert!((e[0] - Complex::new(-1.0, -3.0)).norm() < 1e-14);
        assert!((e[1] - Complex::new(-1.0, 3.0)).norm() < 1e-14);
    }
}
