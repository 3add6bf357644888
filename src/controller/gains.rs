//! The controller's gains, and the one mapping between them and the FMU's variables.
//!
//! Gain matrices are stored as one FMI variable per entry, 1-based and row-major (`K1[i,j]` is
//! row i, column j): row i = 1 is the pitch motor, i = 2 the yaw motor; state columns follow
//! x = [pitch, yaw, pitch_rate, yaw_rate], output columns y = [pitch, yaw]. The storage index
//! arrays (`real::K1`, ...) are generated from the model description, so a gain's variable is
//! found through its name in `modelDescription/heli_controller.xml` and nowhere else.
//!
//! Sign conventions (the same as in the model description):
//! - PI-SFB: `u = Kp (b .* r - y) + Ki z - K1 xh` with `Kp = diag(kp)`, `Ki = diag(ki)` and the
//!   setpoint weights `b` (default 1, which is `u = Kp e + Ki z - K1 xh`, `e = r - y`);
//! - observer: `xh' = A xh + B u + Lp (y - C xh) + B dh`, `dh' = Li (y - C xh)`;
//! - LQR: `u = -K_lqr (x - [r; 0])`.

use nalgebra::{Matrix2, Matrix2x4, Matrix4x2, Vector2};

use crate::generated::heli_controller::{INFO, real};

/// The gains of the PI + state-feedback controller with the proportional-integral observer:
/// the 24 numbers the paper's tuning chooses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PiSfbGains {
    /// State feedback on the observer estimate, V per unit of the state.
    pub k1: Matrix2x4<f64>,
    /// Proportional gains on the tracking error, V/rad (Kp = diag(kp)).
    pub kp: Vector2<f64>,
    /// Integral gains on the integrated tracking error, V/(rad.s) (Ki = diag(ki)).
    pub ki: Vector2<f64>,
    /// Proportional observer gain (output error to state-estimate derivative).
    pub lp: Matrix4x2<f64>,
    /// Integral observer gain (output error to disturbance-estimate derivative), V/(rad.s).
    pub li: Matrix2<f64>,
}

/// Number of PI-SFB + PIO gains: K1 (8), kp (2), ki (2), Lp (8), Li (4).
pub const N_PI_SFB_GAINS: usize = 24;

/// Storage of every gain of [`PiSfbGains`] in the order of [`PiSfbGains::to_vector`].
fn pi_sfb_storage() -> [usize; N_PI_SFB_GAINS] {
    let mut out = [0; N_PI_SFB_GAINS];
    let all = real::K1
        .iter()
        .flatten()
        .chain(&real::KP)
        .chain(&real::KI)
        .chain(real::LP.iter().flatten())
        .chain(real::LI.iter().flatten());
    for (slot, index) in out.iter_mut().zip(all) {
        *slot = *index;
    }
    out
}

impl PiSfbGains {
    /// The gains stored in the controller's Real array.
    pub fn from_values(r: &[f64]) -> PiSfbGains {
        PiSfbGains {
            k1: Matrix2x4::from_fn(|i, j| r[real::K1[i][j]]),
            kp: Vector2::from_fn(|i, _| r[real::KP[i]]),
            ki: Vector2::from_fn(|i, _| r[real::KI[i]]),
            lp: Matrix4x2::from_fn(|i, j| r[real::LP[i][j]]),
            li: Matrix2::from_fn(|i, j| r[real::LI[i][j]]),
        }
    }

    /// Writes the gains into the controller's Real array.
    pub fn write_values(&self, r: &mut [f64]) {
        for (index, value) in pi_sfb_storage().iter().zip(self.to_vector()) {
            r[*index] = value;
        }
    }

    /// The gains as one vector: K1 row by row, kp, ki, Lp row by row, Li row by row (the
    /// decision vector of the tuning).
    pub fn to_vector(&self) -> [f64; N_PI_SFB_GAINS] {
        // nalgebra iterates column by column: the transposes give the rows.
        let all = self
            .k1
            .transpose()
            .iter()
            .chain(self.kp.iter())
            .chain(self.ki.iter())
            .chain(self.lp.transpose().iter())
            .chain(self.li.transpose().iter())
            .copied()
            .collect::<Vec<f64>>();
        let mut v = [0.0; N_PI_SFB_GAINS];
        v.copy_from_slice(&all);
        v
    }

    /// The inverse of [`to_vector`](Self::to_vector).
    pub fn from_vector(v: &[f64; N_PI_SFB_GAINS]) -> PiSfbGains {
        PiSfbGains {
            k1: Matrix2x4::from_row_slice(&v[0..8]),
            kp: Vector2::from_column_slice(&v[8..10]),
            ki: Vector2::from_column_slice(&v[10..12]),
            lp: Matrix4x2::from_row_slice(&v[12..20]),
            li: Matrix2::from_row_slice(&v[20..24]),
        }
    }

    /// The gains as start values of `heli_controller.fmu`, by variable name (`K1[1,1]`, ...,
    /// `Li[2,2]`), in the order of [`to_vector`](Self::to_vector).
    pub fn start_values(&self) -> Vec<(&'static str, f64)> {
        pi_sfb_storage()
            .iter()
            .zip(self.to_vector())
            .map(|(index, value)| (variable_name(*index), value))
            .collect()
    }

    /// The gains of a parameter set: start values by variable name (every gain named).
    pub fn from_named(values: &std::collections::BTreeMap<String, f64>) -> Option<PiSfbGains> {
        let mut r = default_reals();
        for index in pi_sfb_storage() {
            r[index] = *values.get(variable_name(index))?;
        }
        Some(PiSfbGains::from_values(&r))
    }

    /// The FMU's default gains (the start values of its model description).
    pub fn default_values() -> PiSfbGains {
        PiSfbGains::from_values(&default_reals())
    }
}

/// The LQR gain stored in the controller's Real array.
pub fn k_lqr_from_values(r: &[f64]) -> Matrix2x4<f64> {
    Matrix2x4::from_fn(|i, j| r[real::K_LQR[i][j]])
}

/// The FMU's default LQR gain: the paper's, `[[30.1, 1.1, 6.6, -0.2], [-0.05, 3.1, -1.5, 5]]`
/// (its single definition is the model description).
pub fn default_k_lqr() -> Matrix2x4<f64> {
    k_lqr_from_values(&default_reals())
}

/// The setpoint weights stored in the controller's Real array.
pub fn setpoint_weights_from_values(r: &[f64]) -> Vector2<f64> {
    Vector2::from_fn(|i, _| r[real::B[i]])
}

/// The start values of every Real of the controller.
fn default_reals() -> Vec<f64> {
    let mut r = vec![0.0; crate::generated::heli_controller::N_REAL];
    for v in INFO.variables {
        if let (fmu_model::VarKind::Real, fmu_model::Start::Real(x)) = (v.kind, v.start) {
            r[v.index] = x;
        }
    }
    r
}

/// The name of the Real stored at `index` (every gain index comes from the generated table).
fn variable_name(index: usize) -> &'static str {
    INFO.real_at(index).map_or("?", |v| v.name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vector_layout_round_trips_and_names_follow_it() {
        let v: [f64; N_PI_SFB_GAINS] = std::array::from_fn(|i| i as f64 * 0.5 - 3.0);
        let g = PiSfbGains::from_vector(&v);
        assert_eq!(g.k1[(1, 0)], v[4]);
        assert_eq!(g.lp[(3, 1)], v[19]);
        assert_eq!(g.li[(1, 1)], v[23]);
        assert_eq!(g.to_vector(), v);
        let names: Vec<&str> = g.start_values().iter().map(|(n, _)| *n).collect();
        assert_eq!(names[0], "K1[1,1]");
        assert_eq!(names[4], "K1[2,1]");
        assert_eq!(names[7], "K1[2,4]");
        assert_eq!(names[8], "kp[1]");
        assert_eq!(names[11], "ki[2]");
        assert_eq!(names[12], "Lp[1,1]");
        assert_eq!(names[13], "Lp[1,2]");
        assert_eq!(names[23], "Li[2,2]");
        // Written into storage and read back.
        let mut r = vec![0.0; crate::generated::heli_controller::N_REAL];
        g.write_values(&mut r);
        assert_eq!(PiSfbGains::from_values(&r), g);
    }

    /// The start attribute of variable `name` in the text of the model description.
    fn start_in_text(name: &str) -> f64 {
        let xml = include_str!("../../modelDescription/heli_controller.xml");
        let at = xml.find(&format!("name=\"{name}\"")).unwrap();
        let rest = &xml[at..];
        let start = rest.find("start=\"").unwrap() + 7;
        let end = start + rest[start..].find('"').unwrap();
        rest[start..end].parse().unwrap()
    }

    /// The defaults as printed in the model description (checked against the text, so that
    /// the layout cannot transpose a matrix silently).
    #[test]
    fn defaults_come_from_the_model_description() {
        let k = default_k_lqr();
        assert_eq!(k[(0, 0)], 30.1);
        assert_eq!(k[(1, 0)], -0.05);
        assert_eq!(k[(1, 3)], 5.0);
        let g = PiSfbGains::default_values();
        assert_eq!(g.k1[(0, 1)], start_in_text("K1[1,2]"));
        assert_eq!(g.k1[(1, 0)], start_in_text("K1[2,1]"));
        assert_eq!(g.lp[(2, 0)], start_in_text("Lp[3,1]"));
        assert_eq!(g.lp[(0, 1)], start_in_text("Lp[1,2]"));
        assert_eq!(g.li[(1, 0)], start_in_text("Li[2,1]"));
    }
}
