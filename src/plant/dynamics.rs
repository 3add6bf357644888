//! Equations of motion of the 2-DOF helicopter.
//!
//! State x = [theta, psi, theta_dot, psi_dot] (pitch and yaw in rad, rates in rad/s); input
//! u = [V_p, V_y], the effective motor voltages (after saturation, plus disturbance).
//! Pitch is 0 with the body horizontal and positive nose up.
//!
//! Nonlinear model (Lagrangian of a point mass m at distance l from the pitch pivot, plus the
//! inertias J_p and J_y):
//!
//! ```text
//! (J_p + m l^2) theta''            = K_pp V_p + K_py V_y - B_p theta'
//!                                    - m l^2 sin(theta) cos(theta) psi'^2 - m g l cos(theta)
//! (J_y + m l^2 cos^2(theta)) psi'' = K_yp V_p + K_yy V_y - B_y psi'
//!                                    + 2 m l^2 sin(theta) cos(theta) theta' psi'
//! ```
//!
//! Linear design model (about theta = psi = 0, rates 0, with the constant gravity torque
//! removed, so u is the deviation from the gravity feed-forward voltage):
//!
//! ```text
//! J_Tp theta'' = K_pp V_p + K_py V_y - B_p theta',   J_Tp = J_p + m l^2
//! J_Ty psi''   = K_yp V_p + K_yy V_y - B_y psi',     J_Ty = J_y + m l^2
//! ```

use crate::params::HeliParams;

/// Partial derivatives of x' = f(x, u) at one point: `a[i][j]` = df_i/dx_j, `b[i][k]` =
/// df_i/du_k (u the effective voltages).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jacobian {
    pub a: [[f64; 4]; 4],
    pub b: [[f64; 2]; 4],
}

/// x' = f(x, u): the one derivative function of the plant, the nonlinear model or (`linear`)
/// the linear design model. Model Exchange exposes it; the Co-Simulation step integrates it
/// (RK4 substeps of the nonlinear model, the exact solution of the linear one).
#[inline]
pub fn rhs(p: &HeliParams, x: &[f64; 4], u: [f64; 2], linear: bool) -> [f64; 4] {
    if linear {
        linear_rhs(p, x, u)
    } else {
        nonlinear_rhs(p, x, u)
    }
}

/// The linear model axis by axis as x'' = -a x' + b: (a, b) of pitch and of yaw, the
/// coefficients both [`linear_rhs`] and the exact step [`linear_step`] use.
fn linear_axes(p: &HeliParams, u: [f64; 2]) -> [(f64, f64); 2] {
    let (j_tp, j_ty) = (p.j_tp(), p.j_ty());
    [
        (p.b_p / j_tp, (p.k_pp * u[0] + p.k_py * u[1]) / j_tp),
        (p.b_y / j_ty, (p.k_yp * u[0] + p.k_yy * u[1]) / j_ty),
    ]
}

/// x' = f(x, u) of the linear design model.
pub fn linear_rhs(p: &HeliParams, x: &[f64; 4], u: [f64; 2]) -> [f64; 4] {
    let [(a_p, b_p), (a_y, b_y)] = linear_axes(p, u);
    [x[2], x[3], -a_p * x[2] + b_p, -a_y * x[3] + b_y]
}

/// The analytic Jacobian of [`rhs`] at (x, u).
pub fn jacobian(p: &HeliParams, x: &[f64; 4], u: [f64; 2], linear: bool) -> Jacobian {
    if linear {
        // The linear design model's own matrices (`linear_model.rs`): the Jacobian of
        // `linear_rhs` at every point.
        let m = super::linear_model::linear_design_model(p);
        let mut jac = Jacobian {
            a: [[0.0; 4]; 4],
            b: [[0.0; 2]; 4],
        };
        for i in 0..4 {
            for j in 0..4 {
                jac.a[i][j] = m.a[(i, j)];
            }
            for k in 0..2 {
                jac.b[i][k] = m.b[(i, k)];
            }
        }
        jac
    } else {
        nonlinear_jacobian(p, x, u)
    }
}

/// The analytic Jacobian of [`nonlinear_rhs`], differentiated by hand from its formulas.
fn nonlinear_jacobian(p: &HeliParams, x: &[f64; 4], u: [f64; 2]) -> Jacobian {
    let [theta, _psi, theta_dot, psi_dot] = *x;
    let (s, c) = theta.sin_cos();
    let ml2 = p.m * p.l * p.l;
    let j_tp = p.j_p + ml2;
    // Yaw: psi'' = N / D with D = J_y + m l^2 cos^2(theta), dD/dtheta = -2 m l^2 s c.
    let d = p.j_y + ml2 * c * c;
    let n =
        p.k_yp * u[0] + p.k_yy * u[1] - p.b_y * psi_dot + 2.0 * ml2 * s * c * theta_dot * psi_dot;
    // d(s c)/dtheta = c^2 - s^2.
    let dsc = c * c - s * s;
    Jacobian {
        a: [
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [
                (-ml2 * dsc * psi_dot * psi_dot + p.m * p.g * p.l * s) / j_tp,
                0.0,
                -p.b_p / j_tp,
                -2.0 * ml2 * s * c * psi_dot / j_tp,
            ],
            [
                2.0 * ml2 * dsc * theta_dot * psi_dot / d + n * 2.0 * ml2 * s * c / (d * d),
                0.0,
                2.0 * ml2 * s * c * psi_dot / d,
                (-p.b_y + 2.0 * ml2 * s * c * theta_dot) / d,
            ],
        ],
        b: [
            [0.0, 0.0],
            [0.0, 0.0],
            [p.k_pp / j_tp, p.k_py / j_tp],
            [p.k_yp / d, p.k_yy / d],
        ],
    }
}

/// x' = f(x, u) of the nonlinear model.
#[inline]
pub fn nonlinear_rhs(p: &HeliParams, x: &[f64; 4], u: [f64; 2]) -> [f64; 4] {
    let [theta, _psi, theta_dot, psi_dot] = *x;
    let (s, c) = theta.sin_cos();
    let ml2 = p.m * p.l * p.l;
    let pitch_torque = p.k_pp * u[0] + p.k_py * u[1]
        - p.b_p * theta_dot
        - ml2 * s * c * psi_dot * psi_dot
        - p.m * p.g * p.l * c;
    let yaw_torque =
        p.k_yp * u[0] + p.k_yy * u[1] - p.b_y * psi_dot + 2.0 * ml2 * s * c * theta_dot * psi_dot;
    [
        theta_dot,
        psi_dot,
        pitch_torque / (p.j_p + ml2),
        yaw_torque / (p.j_y + ml2 * c * c),
    ]
}

/// Exact solution of one axis of the linear model, x'' = -a x' + b with a > 0 or a = 0,
/// over a time `h`: returns (x(h), x'(h)).
///
/// x'(h) = x'0 e^{-ah} + (b/a)(1 - e^{-ah}),
/// x(h)  = x0 + (b/a) h + (x'0 - b/a)(1 - e^{-ah})/a.
/// Written with expm1 and a series for small a h, so that it stays accurate as a -> 0.
fn linear_axis(x0: f64, v0: f64, a: f64, b: f64, h: f64) -> (f64, f64) {
    let ah = a * h;
    // phi1 = (1 - e^{-ah})/(ah), phi2 = (ah - 1 + e^{-ah})/(ah)^2, both smooth at ah = 0.
    let (phi1, phi2) = if ah.abs() < 1e-2 {
        // Taylor series phi_j = sum_k (-ah)^k / (k + j)!; 9 terms reach 1e-20 at |ah| = 1e-2.
        let (mut phi1, mut phi2, mut term1, mut term2) = (0.0, 0.0, 1.0, 0.5);
        for k in 0..9 {
            phi1 += term1;
            phi2 += term2;
            term1 *= -ah / (k as f64 + 2.0);
            term2 *= -ah / (k as f64 + 3.0);
        }
        (phi1, phi2)
    } else {
        let one_minus_exp = -(-ah).exp_m1();
        (one_minus_exp / ah, (ah - one_minus_exp) / (ah * ah))
    };
    // v(h) = v0 (1 - ah phi1) + b h phi1;  x(h) = x0 + v0 h phi1 + b h^2 phi2.
    let v = v0 * (1.0 - ah * phi1) + b * h * phi1;
    let x = x0 + v0 * h * phi1 + b * h * h * phi2;
    (x, v)
}

/// Exact step of the linear model over `h` with the input held: the exact solution of
/// [`linear_rhs`] (the same coefficients).
pub fn linear_step(p: &HeliParams, x: &[f64; 4], u: [f64; 2], h: f64) -> [f64; 4] {
    let [(a_p, b_p), (a_y, b_y)] = linear_axes(p, u);
    let (theta, theta_dot) = linear_axis(x[0], x[2], a_p, b_p, h);
    let (psi, psi_dot) = linear_axis(x[1], x[3], a_y, b_y, h);
    [theta, psi, theta_dot, psi_dot]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hanging_equilibrium_is_at_rest() {
        // Nose straight down (theta = -pi/2): cos = 0, no gravity torque, no acceleration.
        let d = nonlinear_rhs(
            &HeliParams::PAPER,
            &[-std::f64::consts::FRAC_PI_2, 0.3, 0.0, 0.0],
            [0.0, 0.0],
        );
        // cos(fl(pi/2)) = 6.1e-17, not 0: a residual gravity acceleration of about 2e-15.
        assert!(d.iter().all(|v| v.abs() < 1e-14), "{d:?}");
    }

    #[test]
    fn feedforward_balances_gravity() {
        let p = HeliParams::PAPER;
        for theta in [-0.5, 0.0, 0.3] {
            let d = nonlinear_rhs(&p, &[theta, 0.0, 0.0, 0.0], p.gravity_feedforward(theta));
            assert!(d[2].abs() < 1e-12 && d[3].abs() < 1e-12, "{d:?}");
        }
    }

    #[test]
    fn linear_axis_matches_closed_form_and_small_a_limit() {
        let (a, b, h, x0, v0) = (9.303986, 2.0, 0.7, 0.1, -0.4);
        let (x, v) = linear_axis(x0, v0, a, b, h);
        let e = (-a * h).exp();
        let v_ref = v0 * e + b / a * (1.0 - e);
        let x_ref = x0 + b / a * h + (v0 - b / a) * (1.0 - e) / a;
        assert!((v - v_ref).abs() < 1e-14 && (x - x_ref).abs() < 1e-14);
        // a = 0: uniformly accelerated motion.
        let (x, v) = linear_axis(x0, v0, 0.0, b, h);
        assert!((v - (v0 + b * h)).abs() < 1e-15);
        assert!((x - (x0 + v0 * h + 0.5 * b * h * h)).abs() < 1e-15);
    }
}
