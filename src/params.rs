//! Physical parameters of the Quanser 2-DOF helicopter and the quantities derived from them.
//!
//! Units: SI throughout (N.m/V, N.m.s/rad, kg.m2, kg, m, m/s2). Defaults are the values of the
//! paper's eq. (9): Mohammed et al., Al-Khawarizmi Eng. J. 20(3), 2024,
//! doi:10.22153/kej.2024.04.001.

use fmu_model::Number;

/// How many of [`HeliParams::NAMES`] are the physical parameters of the rig, which the paper's
/// uncertainty cases scale and the sweep draws: all but the last, g.
pub const UNCERTAIN: usize = 10;

/// The eleven physical parameters (the plant's and, as nominal values, the controller's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeliParams {
    /// Pitch torque per volt of the pitch motor, N.m/V.
    pub k_pp: f64,
    /// Pitch torque per volt of the yaw motor, N.m/V.
    pub k_py: f64,
    /// Yaw torque per volt of the pitch motor, N.m/V.
    pub k_yp: f64,
    /// Yaw torque per volt of the yaw motor, N.m/V.
    pub k_yy: f64,
    /// Viscous damping of pitch, N.m.s/rad.
    pub b_p: f64,
    /// Viscous damping of yaw, N.m.s/rad.
    pub b_y: f64,
    /// Moment of inertia about the pitch axis, kg.m2.
    pub j_p: f64,
    /// Moment of inertia about the yaw axis, kg.m2.
    pub j_y: f64,
    /// Moving mass, kg.
    pub m: f64,
    /// Pivot to centre of mass, m.
    pub l: f64,
    /// Gravity, m/s2.
    pub g: f64,
}

impl HeliParams {
    /// The variable names of the parameters (the same in both FMUs), in the order of
    /// [`to_array`](Self::to_array).
    pub const NAMES: [&'static str; 11] = [
        "K_pp", "K_py", "K_yp", "K_yy", "B_p", "B_y", "J_p", "J_y", "m", "l", "g",
    ];

    /// The parameters in the order of [`NAMES`](Self::NAMES).
    pub fn to_array(&self) -> [f64; 11] {
        [
            self.k_pp, self.k_py, self.k_yp, self.k_yy, self.b_p, self.b_y, self.j_p, self.j_y,
            self.m, self.l, self.g,
        ]
    }

    /// The inverse of [`to_array`](Self::to_array).
    pub fn from_array(v: [f64; 11]) -> HeliParams {
        let [k_pp, k_py, k_yp, k_yy, b_p, b_y, j_p, j_y, m, l, g] = v;
        HeliParams {
            k_pp,
            k_py,
            k_yp,
            k_yy,
            b_p,
            b_y,
            j_p,
            j_y,
            m,
            l,
            g,
        }
    }

    /// The parameters stored in a model's Real array at `positions` (in the order of
    /// [`NAMES`](Self::NAMES); a model computes them once from its generated names with
    /// `fmu_model::positions`).
    pub fn from_storage(real: &[f64], positions: &[usize; 11]) -> HeliParams {
        Self::from_array(positions.map(|i| real[i]))
    }

    /// Writes the parameters into a model's Real array at `positions`.
    pub fn to_storage(&self, real: &mut [f64], positions: &[usize; 11]) {
        for (i, v) in positions.iter().zip(self.to_array()) {
            real[*i] = v;
        }
    }

    /// The paper's values (eq. 9).
    pub const PAPER: HeliParams = HeliParams {
        k_pp: 0.204,
        k_py: 0.0068,
        k_yp: 0.0219,
        k_yy: 0.072,
        b_p: 0.800,
        // The measured damping happens to be close to 1/pi; it is not meant to be 1/pi.
        #[allow(clippy::approx_constant)]
        b_y: 0.318,
        j_p: 0.038,
        j_y: 0.043,
        m: 1.387,
        l: 0.186,
        g: 9.81,
    };

    /// Every physical parameter except g multiplied by `factor` (the paper's +-20 % cases).
    pub fn scaled(&self, factor: f64) -> HeliParams {
        let mut v = self.to_array();
        for x in &mut v[..UNCERTAIN] {
            *x *= factor;
        }
        Self::from_array(v)
    }

    /// The uncertain (physical) parameters, the first [`UNCERTAIN`] of [`to_array`](Self::to_array).
    pub fn uncertain(&self) -> [f64; UNCERTAIN] {
        let v = self.to_array();
        std::array::from_fn(|i| v[i])
    }

    /// These parameters with the uncertain ones replaced by `values`.
    pub fn with_uncertain(&self, values: [f64; UNCERTAIN]) -> HeliParams {
        let mut v = self.to_array();
        v[..UNCERTAIN].copy_from_slice(&values);
        Self::from_array(v)
    }

    /// Pitch inertia including the point mass: J_Tp = J_p + m l^2.
    pub fn j_tp(&self) -> f64 {
        self.j_p + self.m * self.l * self.l
    }

    /// Yaw inertia at pitch = 0 including the point mass: J_Ty = J_y + m l^2.
    pub fn j_ty(&self) -> f64 {
        self.j_y + self.m * self.l * self.l
    }

    /// Check what the equations need: positive inertias, mass and length (they divide by the
    /// total inertias), non-negative damping, finite values, an invertible torque matrix.
    /// The error names the first offending parameter.
    pub fn validate(&self) -> Result<(), String> {
        let named = Self::NAMES.into_iter().zip(self.to_array());
        if let Some((name, v)) = named.into_iter().find(|(_, v)| !v.is_finite()) {
            return Err(format!("parameter {name} = {} is not finite", Number(v)));
        }
        for (name, v) in [
            ("J_p", self.j_p),
            ("J_y", self.j_y),
            ("m", self.m),
            ("l", self.l),
        ] {
            if v <= 0.0 {
                return Err(format!("parameter {name} = {} must be positive", Number(v)));
            }
        }
        for (name, v) in [("B_p", self.b_p), ("B_y", self.b_y)] {
            if v < 0.0 {
                return Err(format!(
                    "parameter {name} = {} must not be negative",
                    Number(v)
                ));
            }
        }
        let det = self.k_pp * self.k_yy - self.k_py * self.k_yp;
        let scale = (self.k_pp * self.k_yy)
            .abs()
            .max((self.k_py * self.k_yp).abs());
        if det.abs() <= 1e-12 * scale.max(f64::MIN_POSITIVE) || det.is_nan() {
            return Err(format!(
                "the torque matrix [[K_pp, K_py], [K_yp, K_yy]] is singular (determinant {})",
                Number(det)
            ));
        }
        Ok(())
    }

    /// Voltages that hold the body at pitch `theta` against gravity with no yaw torque:
    /// u_ff = [[K_pp, K_py], [K_yp, K_yy]]^-1 [m g l cos(theta); 0], in V.
    pub fn gravity_feedforward(&self, theta: f64) -> [f64; 2] {
        let det = self.k_pp * self.k_yy - self.k_py * self.k_yp;
        let tau = self.m * self.g * self.l * theta.cos();
        [self.k_yy * tau / det, -self.k_yp * tau / det]
    }

    /// d u_ff / d theta = [[K_pp, K_py], [K_yp, K_yy]]^-1 [-m g l sin(theta); 0], in V/rad: the
    /// slope of [`gravity_feedforward`](Self::gravity_feedforward), for directional derivatives.
    pub fn gravity_feedforward_slope(&self, theta: f64) -> [f64; 2] {
        let det = self.k_pp * self.k_yy - self.k_py * self.k_yp;
        let dtau = -self.m * self.g * self.l * theta.sin();
        [self.k_yy * dtau / det, -self.k_yp * dtau / det]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn feedforward_at_zero_matches_hand_computation() {
        // m g l / det * [K_yy, -K_yp] with det = 0.204*0.072 - 0.0068*0.0219.
        let det: f64 = 0.204 * 0.072 - 0.0068 * 0.0219;
        let tau: f64 = 1.387 * 9.81 * 0.186;
        let u = HeliParams::PAPER.gravity_feedforward(0.0);
        assert!((u[0] - 0.072 * tau / det).abs() < 1e-12);
        assert!((u[1] + 0.0219 * tau / det).abs() < 1e-12);
        assert!((u[0] - 12.53297).abs() < 1e-5 && (u[1] + 3.812112).abs() < 1e-6);
    }

    #[test]
    fn feedforward_slope_is_its_derivative() {
        let p = HeliParams::PAPER;
        for theta in [-1.2, -0.3, 0.0, 0.4, 1.5] {
            let h = 1e-6;
            let (plus, minus) = (
                p.gravity_feedforward(theta + h),
                p.gravity_feedforward(theta - h),
            );
            let slope = p.gravity_feedforward_slope(theta);
            for i in 0..2 {
                let fd = (plus[i] - minus[i]) / (2.0 * h);
                assert!(
                    (slope[i] - fd).abs() < 1e-7 * fd.abs().max(1.0),
                    "{theta}: {slope:?}"
                );
            }
        }
        assert_eq!(p.gravity_feedforward_slope(0.0), [-0.0, 0.0]);
    }

    #[test]
    fn scaling_leaves_g_alone() {
        let p = HeliParams::PAPER.scaled(1.2);
        assert_eq!(p.g, HeliParams::PAPER.g);
        assert_eq!(p.m, HeliParams::PAPER.m * 1.2);
        assert_eq!(HeliParams::from_array(p.to_array()), p);
        // g is the one parameter after the uncertain ones.
        assert_eq!(HeliParams::NAMES[UNCERTAIN..], ["g"]);
    }

    #[test]
    fn validation_names_the_parameter() {
        let mut p = HeliParams::PAPER;
        p.j_y = 0.0;
        assert!(p.validate().unwrap_err().contains("J_y"));
        let mut p = HeliParams::PAPER;
        p.m = -1.0;
        assert!(p.validate().unwrap_err().contains("parameter m "));
        assert!(HeliParams::PAPER.validate().is_ok());
    }
}
