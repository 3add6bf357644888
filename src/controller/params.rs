//! Everything the controller's equations depend on besides its states and inputs, read from
//! the variable values: the mode, the gains (see [`gains`](super::gains)), the output limit and
//! the nominal model.

use nalgebra::{Matrix2x4, Vector2};

use super::gains::{self, PiSfbGains};
use crate::generated::heli_controller::{boolean, controllermode, integer, real};
use crate::params::HeliParams;

/// Storage of the nominal physical parameters, in the order of [`HeliParams::NAMES`].
const NOMINAL: [usize; 11] = fmu_model::positions(&real::NAMES, HeliParams::NAMES);

/// Which control law is active (the `mode` Enumeration parameter).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// PI + state feedback on the estimate of the proportional-integral observer.
    PiSfbPio,
    /// Full-state feedback on the measured state; no controller dynamics.
    Lqr,
}

impl Mode {
    /// The mode of an Enumeration value, `None` for a value that is not an item (the FMI layer
    /// rejects those before they arrive; this keeps the model total anyway).
    pub fn from_item(value: i32) -> Option<Mode> {
        match value {
            controllermode::PI_SFB_PIO => Some(Mode::PiSfbPio),
            controllermode::LQR => Some(Mode::Lqr),
            _ => None,
        }
    }

    /// The active law from the `mode` Enumeration and the `mode_number` Integer (the same law
    /// as the number of its item, for importers that cannot set Enumerations, such as
    /// libcosim): `mode_number` = 0 follows `mode`; a non-zero `mode_number` selects its item,
    /// and contradicting a `mode` set away from its default is an error (two importers, or a
    /// user and a parameter set, disagreeing on the law must not be resolved silently).
    pub fn resolve(mode: i32, mode_number: i32) -> Result<Mode, String> {
        let from_mode = Mode::from_item(mode)
            .ok_or_else(|| format!("mode = {mode} is not an item of ControllerMode"))?;
        if mode_number == 0 {
            return Ok(from_mode);
        }
        let from_number = Mode::from_item(mode_number).ok_or_else(|| {
            format!("mode_number = {mode_number} is not 0 or the value of a ControllerMode item")
        })?;
        let variable = mode_variable();
        let default = match variable.map(|v| v.start) {
            Some(fmu_model::Start::Integer(m)) => m,
            _ => controllermode::PI_SFB_PIO,
        };
        if mode != default && from_number != from_mode {
            let name = |v: i32| {
                variable
                    .and_then(|var| var.enum_items.iter().find(|(_, iv)| *iv == v))
                    .map_or("?", |(n, _)| *n)
            };
            return Err(format!(
                "mode_number = {mode_number} ({}) contradicts mode = {mode} ({}): set one of \
                 them (mode_number = 0 follows mode)",
                name(mode_number),
                name(mode)
            ));
        }
        Ok(from_number)
    }
}

/// The `mode` variable of the model description (its start value and item names).
fn mode_variable() -> Option<&'static fmu_model::VariableInfo> {
    crate::generated::heli_controller::INFO.variable_by_name("mode")
}

/// The output limit and its anti-windup (the `saturation`, `V_p_max`, `V_y_max`, `T_aw`
/// parameters).
///
/// With `enabled`, the motor voltages are `V = clamp(u + u_ff, -V_max, V_max)` per motor and the
/// controller's output becomes `u_lim = V - u_ff`; the observer is driven by `u_lim` (what the
/// plant receives, so the estimate stays consistent), and on a limited axis i the integrator
/// tracks the limit by back-calculation, `z_i' = e_i + (u_lim,i - u_i) / (ki_i T_aw)`, i.e. the
/// integral action `ki_i z_i` is pulled towards the value that makes `u_i = u_lim,i` with the
/// time constant `T_aw` (Astrom and Hagglund's tracking anti-windup). `T_aw = 0` (or `ki_i = 0`)
/// switches the tracking term off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutputLimit {
    pub enabled: bool,
    /// |V| limits per motor [pitch, yaw], V.
    pub v_max: Vector2<f64>,
    /// Tracking time constant of the back-calculation, s.
    pub t_aw: f64,
}

impl OutputLimit {
    /// `v` clamped to `[-v_max, v_max]` per motor; written with max/min so that no parameter
    /// value (a negative or NaN limit) can panic (f64::clamp panics when min > max).
    pub fn clamp(&self, v: Vector2<f64>) -> Vector2<f64> {
        if !self.enabled {
            return v;
        }
        Vector2::from_fn(|i, _| v[i].max(-self.v_max[i]).min(self.v_max[i]))
    }

    /// The back-calculation gain of each axis, `1 / (ki_i T_aw)` in rad/V (z' gains this times
    /// the voltage deficit u_lim - u), or 0 where the tracking is off.
    pub fn tracking_gains(&self, ki: &Vector2<f64>) -> Vector2<f64> {
        Vector2::from_fn(|i, _| {
            let d = ki[i] * self.t_aw;
            if self.t_aw > 0.0 && d != 0.0 && d.is_finite() {
                1.0 / d
            } else {
                0.0
            }
        })
    }
}

/// Everything the controller's equations depend on besides its states and inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerParams {
    /// The active law ([`Mode::resolve`] of `mode` and `mode_number`); `None` if they do not
    /// make one (never after validation).
    pub mode: Option<Mode>,
    pub gravity_ff: bool,
    pub gains: PiSfbGains,
    /// Setpoint weights of the proportional term (dimensionless): the reference enters u as
    /// `Kp diag(b) r`. They shape only the response to r; the feedback loop does not see them.
    pub b: Vector2<f64>,
    /// LQR full-state feedback gain.
    pub k_lqr: Matrix2x4<f64>,
    pub limit: OutputLimit,
    /// Nominal model of the observer and the feed-forward.
    pub nominal: HeliParams,
}

impl ControllerParams {
    pub fn from_values(r: &[f64], i: &[i32], b: &[bool]) -> ControllerParams {
        ControllerParams {
            mode: Mode::resolve(i[integer::MODE], i[integer::MODE_NUMBER]).ok(),
            gravity_ff: b[boolean::GRAVITY_FF],
            gains: PiSfbGains::from_values(r),
            b: gains::setpoint_weights_from_values(r),
            k_lqr: gains::k_lqr_from_values(r),
            limit: OutputLimit {
                enabled: b[boolean::SATURATION],
                v_max: Vector2::new(r[real::V_P_MAX], r[real::V_Y_MAX]),
                t_aw: r[real::T_AW],
            },
            nominal: HeliParams::from_storage(r, &NOMINAL),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PI: i32 = controllermode::PI_SFB_PIO;
    const LQR: i32 = controllermode::LQR;

    #[test]
    fn mode_number_selects_the_law_and_a_contradiction_is_an_error() {
        // mode_number = 0 follows mode
        assert_eq!(Mode::resolve(PI, 0), Ok(Mode::PiSfbPio));
        assert_eq!(Mode::resolve(LQR, 0), Ok(Mode::Lqr));
        // a non-zero mode_number selects its item while mode keeps its default (pi_sfb_pio)
        assert_eq!(Mode::resolve(PI, PI), Ok(Mode::PiSfbPio));
        assert_eq!(Mode::resolve(PI, LQR), Ok(Mode::Lqr));
        // both set, agreeing
        assert_eq!(Mode::resolve(LQR, LQR), Ok(Mode::Lqr));
        // both set, disagreeing: an error naming both items
        let e = Mode::resolve(LQR, PI).unwrap_err();
        assert!(
            e.contains("mode_number = 1 (pi_sfb_pio) contradicts mode = 2 (lqr)"),
            "{e}"
        );
        // values that are no item
        assert!(
            Mode::resolve(PI, 3)
                .unwrap_err()
                .contains("mode_number = 3")
        );
        assert!(Mode::resolve(7, 0).unwrap_err().contains("mode = 7"));
    }
}
