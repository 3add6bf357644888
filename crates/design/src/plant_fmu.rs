//! The linear model of a plant FMU, taken through `fmi2GetDirectionalDerivative`, so that the
//! robustness tuning can be run for another plant (for example one exported from Modelica) with
//! the inputs and outputs of `heli_plant.fmu` (`cargo xtask design --plant PATH`,
//! docs/design.md "Tuning for another plant FMU").
//!
//! What is read from the FMU, and how:
//!
//! - the archive is unzipped to a temporary directory and its `modelDescription.xml` read by the
//!   `fmi` crate's importer (its FMI 2.0 schema accepts any conforming description; the project's
//!   own reader, `model_description`, checks the project's conventions and would refuse a
//!   foreign FMU);
//! - inputs `V_p`, `V_y` and outputs `pitch`, `yaw`, required by name (the closed loop, the SSP
//!   and both masters connect these names); the continuous states are the variables whose
//!   derivatives `ModelStructure/Derivatives` lists, in its order;
//! - a Model Exchange instance if the FMU declares `<ModelExchange>` with
//!   `providesDirectionalDerivative="true"`, else a Co-Simulation instance with it; states and
//!   derivatives are read with `fmi2GetReal` by their value references (both interfaces allow
//!   that after initialization).
//!
//! The operating point: the states at their initial values (the FMU's start values; at rest for
//! the helicopter), every other input at its start value, and `[V_p, V_y]` at the input
//! equilibrium, the voltages that make the state derivatives zero there, by Gauss-Newton with the
//! B block of the directional derivatives (for `heli_plant.fmu` the gravity feed-forward
//! `u_ff(0)`, reached in one step because the plant is affine in its inputs).
//!
//! The linearisation: A = d(der x)/dx (n x n), B = d(der x)/d[V_p, V_y] (n x 2),
//! C = d[pitch, yaw]/dx (2 x n), D = d[pitch, yaw]/d[V_p, V_y] (2 x 2), one column per
//! directional derivative with a unit seed. The design needs a strictly proper plant (D = 0)
//! with four states that can be ordered as the design model's `[pitch, yaw, pitch_rate,
//! yaw_rate]`: `pitch` and `yaw` must be states (unit rows of C) whose derivatives are states
//! (unit rows of A, zero rows of B). [`FmuLinearisation::design_model`] refuses anything else
//! and names what differs.

use std::path::Path;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{Common, ModelExchange};
use fmi::schema::fmi2::{Causality, ScalarVariable, ScalarVariableElement};
use fmi::traits::FmiImport;
use heli_models::cases::StartValue;
use heli_models::params::HeliParams;
use heli_models::plant::linear_model::{LinearModel, Matrix2x4, Matrix4, Matrix4x2};
use nalgebra::{DMatrix, DVector};

/// The inputs and outputs of the plant, by name (those of `heli_plant.fmu`).
pub const INPUTS: [&str; 2] = ["V_p", "V_y"];
pub const OUTPUTS: [&str; 2] = ["pitch", "yaw"];

/// Gauss-Newton for the input equilibrium: at most this many steps; converged when
/// max |der x| <= EQUILIBRIUM_TOL (1 + max |B| |u|), the rounding level of the derivatives.
const NEWTON_STEPS: usize = 20;
const EQUILIBRIUM_TOL: f64 = 1e-12;

/// The interface the linearisation was taken through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
}

impl Interface {
    pub fn as_str(self) -> &'static str {
        match self {
            Interface::ModelExchange => "Model Exchange",
            Interface::CoSimulation => "Co-Simulation",
        }
    }
}

/// A plant FMU linearised at its operating point, in the FMU's own state order.
#[derive(Debug, Clone)]
pub struct FmuLinearisation {
    pub model_name: String,
    pub interface: Interface,
    /// The continuous states (names), in the order of `ModelStructure/Derivatives`.
    pub states: Vec<String>,
    /// The operating point: the states and `[V_p, V_y]` (the input equilibrium).
    pub x0: Vec<f64>,
    pub u0: [f64; 2],
    /// max |der x| at the operating point, and the Gauss-Newton steps that reached it.
    pub residual: f64,
    pub newton_steps: usize,
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
}

fn real_start(v: &ScalarVariable) -> Option<f64> {
    match &v.elem {
        ScalarVariableElement::Real(r) => r.start,
        _ => None,
    }
}

fn fmi_error(what: &str, e: impl std::fmt::Display) -> String {
    format!("{what} failed: {e}")
}

/// What the linearisation needs of the description: value references and the start values.
struct Layout {
    /// (name, value reference) of the states and of their derivatives.
    states: Vec<(String, u32)>,
    derivatives: Vec<u32>,
    inputs: [u32; 2],
    input_start: [f64; 2],
    outputs: [u32; 2],
}

fn layout(vars: &[ScalarVariable], derivative_indices: &[u32]) -> Result<Layout, String> {
    let by_index = |i: u32, what: &str| -> Result<&ScalarVariable, String> {
        (i as usize)
            .checked_sub(1)
            .and_then(|i| vars.get(i))
            .ok_or_else(|| format!("{what}: variable index {i} is not in ModelVariables"))
    };
    let mut states = Vec::new();
    let mut derivatives = Vec::new();
    for &index in derivative_indices {
        let der = by_index(index, "ModelStructure/Derivatives")?;
        let ScalarVariableElement::Real(r) = &der.elem else {
            return Err(format!(
                "the derivative {} (ModelStructure/Derivatives) is not a Real",
                der.name
            ));
        };
        let of = r.derivative.ok_or_else(|| {
            format!(
                "{} is listed in ModelStructure/Derivatives but has no derivative attribute",
                der.name
            )
        })?;
        let state = by_index(of, &format!("the derivative attribute of {}", der.name))?;
        states.push((state.name.clone(), state.value_reference));
        derivatives.push(der.value_reference);
    }
    let named = |name: &str, causality: Causality| -> Result<&ScalarVariable, String> {
        let listed: Vec<&str> = vars
            .iter()
            .filter(|v| {
                v.causality == causality && matches!(v.elem, ScalarVariableElement::Real(_))
            })
            .map(|v| v.name.as_str())
            .collect();
        vars.iter()
            .find(|v| v.name == name)
            .filter(|v| v.causality == causality && matches!(v.elem, ScalarVariableElement::Real(_)))
            .ok_or_else(|| {
                format!(
                    "the plant needs a Real {causality} named {name:?} (the closed loop connects the inputs {INPUTS:?} and the outputs {OUTPUTS:?} by name); the FMU's Real {causality}s are {listed:?}"
                )
            })
    };
    let [vp, vy] = [
        named(INPUTS[0], Causality::Input)?,
        named(INPUTS[1], Causality::Input)?,
    ];
    let [p, y] = [
        named(OUTPUTS[0], Causality::Output)?,
        named(OUTPUTS[1], Causality::Output)?,
    ];
    Ok(Layout {
        states,
        derivatives,
        inputs: [vp.value_reference, vy.value_reference],
        input_start: [real_start(vp).unwrap_or(0.0), real_start(vy).unwrap_or(0.0)],
        outputs: [p.value_reference, y.value_reference],
    })
}

/// Start values by value reference: (Reals, Booleans).
type StartReferences = (Vec<(u32, f64)>, Vec<(u32, i32)>);

/// Start values by name (Real or Boolean), set before initialization.
fn start_references(
    vars: &[ScalarVariable],
    start: &[(String, StartValue)],
) -> Result<StartReferences, String> {
    let (mut reals, mut booleans) = (Vec::new(), Vec::new());
    for (name, value) in start {
        let v = vars
            .iter()
            .find(|v| &v.name == name)
            .ok_or_else(|| format!("the FMU has no variable {name:?}"))?;
        match (&v.elem, value) {
            (ScalarVariableElement::Real(_), StartValue::Real(x)) => {
                reals.push((v.value_reference, *x))
            }
            (ScalarVariableElement::Boolean(_), StartValue::Boolean(b)) => {
                booleans.push((v.value_reference, i32::from(*b)))
            }
            (_, value) => return Err(format!("{name}: {value:?} does not fit its type")),
        }
    }
    Ok((reals, booleans))
}

/// The columns of a Jacobian through `fmi2GetDirectionalDerivative`: for each known, the
/// derivatives of every unknown with the seed 1 on that known.
///
/// The `fmi` crate 0.8 asserts that the number of knowns equals the number of unknowns (a bug
/// of its argument check): here both are n + 2, and every call passes all knowns with a unit
/// seed vector, which the standard defines as the same column.
fn jacobian<I: Common>(
    instance: &I,
    unknowns: &[u32],
    knowns: &[u32],
) -> Result<DMatrix<f64>, String> {
    if unknowns.len() != knowns.len() {
        return Err(format!(
            "{} unknowns and {} knowns: the fmi crate's fmi2GetDirectionalDerivative needs as many of each",
            unknowns.len(),
            knowns.len()
        ));
    }
    let mut j = DMatrix::zeros(unknowns.len(), knowns.len());
    let mut out = vec![0.0; unknowns.len()];
    for col in 0..knowns.len() {
        let seed: Vec<f64> = (0..knowns.len()).map(|k| f64::from(k == col)).collect();
        instance
            .get_directional_derivative(unknowns, knowns, &seed, &mut out)
            .map_err(|e| fmi_error("fmi2GetDirectionalDerivative", e))?;
        if let Some(bad) = out.iter().find(|v| !v.is_finite()) {
            return Err(format!(
                "fmi2GetDirectionalDerivative returned {bad} (not finite)"
            ));
        }
        j.set_column(col, &DVector::from_column_slice(&out));
    }
    Ok(j)
}

fn get<I: Common>(instance: &mut I, vrs: &[u32]) -> Result<Vec<f64>, String> {
    let mut v = vec![0.0; vrs.len()];
    instance
        .get_real(vrs, &mut v)
        .map_err(|e| fmi_error("fmi2GetReal", e))?;
    Ok(v)
}

/// The operating point and the Jacobians (the fields of [`FmuLinearisation`] so named).
struct Point {
    x0: Vec<f64>,
    u0: [f64; 2],
    residual: f64,
    newton_steps: usize,
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
}

/// The operating point and the Jacobians of an initialized instance.
fn linearise_instance<I: Common>(instance: &mut I, l: &Layout) -> Result<Point, String> {
    let n = l.states.len();
    let state_vrs: Vec<u32> = l.states.iter().map(|(_, vr)| *vr).collect();
    let x0 = get(instance, &state_vrs)?;
    let mut unknowns = l.derivatives.clone();
    unknowns.extend(l.outputs);
    let mut knowns = state_vrs.clone();
    knowns.extend(l.inputs);
    let mut u = l.input_start;
    let mut steps = 0;
    let residual = loop {
        instance
            .set_real(&l.inputs, &u)
            .map_err(|e| fmi_error("fmi2SetReal of the inputs", e))?;
        let f = DVector::from_vec(get(instance, &l.derivatives)?);
        let jac = jacobian(instance, &unknowns, &knowns)?;
        let b = jac.view((0, n), (n, 2)).into_owned();
        let scale = 1.0 + b.amax() * u[0].abs().max(u[1].abs());
        let residual = f.amax();
        if residual <= EQUILIBRIUM_TOL * scale || steps == NEWTON_STEPS {
            if residual > EQUILIBRIUM_TOL * scale {
                return Err(format!(
                    "no input equilibrium at the initial state: after {steps} Gauss-Newton steps max |der x| = {residual:e} at [V_p, V_y] = [{}, {}] V",
                    u[0], u[1]
                ));
            }
            break residual;
        }
        // Gauss-Newton: du = -(B^T B)^-1 B^T f.
        let btb = b.transpose() * &b;
        let du = btb
            .lu()
            .solve(&(b.transpose() * &f))
            .filter(|du| du.iter().all(|v| v.is_finite()))
            .ok_or("no input equilibrium: the inputs V_p, V_y do not act on the state derivatives independently (B^T B is singular)")?;
        u = [u[0] - du[0], u[1] - du[1]];
        steps += 1;
    };
    let jac = jacobian(instance, &unknowns, &knowns)?;
    let a = jac.view((0, 0), (n, n)).into_owned();
    let b = jac.view((0, n), (n, 2)).into_owned();
    let c = jac.view((n, 0), (2, n)).into_owned();
    let d = jac.view((n, n), (2, 2)).into_owned();
    Ok(Point {
        x0,
        u0: u,
        residual,
        newton_steps: steps,
        a,
        b,
        c,
        d,
    })
}

fn initialize<I: Common>(
    instance: &mut I,
    reals: &[(u32, f64)],
    booleans: &[(u32, i32)],
) -> Result<(), String> {
    instance
        .setup_experiment(None, 0.0, None)
        .map_err(|e| fmi_error("fmi2SetupExperiment", e))?;
    let (vr, v): (Vec<u32>, Vec<i32>) = booleans.iter().copied().unzip();
    instance
        .set_boolean(&vr, &v)
        .map_err(|e| fmi_error("fmi2SetBoolean of the start values", e))?;
    let (vr, v): (Vec<u32>, Vec<f64>) = reals.iter().copied().unzip();
    instance
        .set_real(&vr, &v)
        .map_err(|e| fmi_error("fmi2SetReal of the start values", e))?;
    Common::enter_initialization_mode(instance)
        .map_err(|e| fmi_error("fmi2EnterInitializationMode", e))?;
    Common::exit_initialization_mode(instance)
        .map_err(|e| fmi_error("fmi2ExitInitializationMode", e))?;
    Ok(())
}

/// Linearises the plant FMU at `path` at its operating point (module documentation), with the
/// given start values set before initialization (parameters of the plant, for example).
pub fn linearise_fmu(
    path: &Path,
    start: &[(String, StartValue)],
) -> Result<FmuLinearisation, String> {
    if !path.is_file() {
        return Err(format!("{}: no such file", path.display()));
    }
    let import = fmi::import::from_path::<Fmi2Import>(path)
        .map_err(|e| format!("{} is not an FMI 2.0 FMU: {e}", path.display()))?;
    let md = import.model_description();
    let vars = &md.model_variables.variables;
    let derivative_indices: Vec<u32> = md
        .model_structure
        .derivatives
        .unknowns
        .iter()
        .map(|u| u.index)
        .collect();
    let l = layout(vars, &derivative_indices).map_err(|e| format!("{}: {e}", path.display()))?;
    let (reals, booleans) =
        start_references(vars, start).map_err(|e| format!("{}: {e}", path.display()))?;
    let me = md
        .model_exchange
        .as_ref()
        .filter(|m| m.provides_directional_derivative == Some(true))
        .is_some();
    let cs = md
        .co_simulation
        .as_ref()
        .filter(|c| c.provides_directional_derivative == Some(true))
        .is_some();
    let name = "heli_design_linearisation";
    let ctx = |e: String| format!("{}: {e}", path.display());
    let (interface, p) = if me {
        let mut inst = import
            .instantiate_me(name, false, false)
            .map_err(|e| ctx(fmi_error("fmi2Instantiate (Model Exchange)", e)))?;
        initialize(&mut inst, &reals, &booleans).map_err(ctx)?;
        // Event Mode after initialization: the event iteration, then Continuous-Time Mode.
        let mut flags = fmi::EventFlags::default();
        for _ in 0..100 {
            inst.new_discrete_states(&mut flags)
                .map_err(|e| ctx(fmi_error("fmi2NewDiscreteStates", e)))?;
            if !flags.discrete_states_need_update {
                break;
            }
        }
        if flags.terminate_simulation {
            return Err(ctx("the FMU asked to terminate after initialization".into()));
        }
        ModelExchange::enter_continuous_time_mode(&mut inst)
            .map_err(|e| ctx(fmi_error("fmi2EnterContinuousTimeMode", e)))?;
        let r = linearise_instance(&mut inst, &l).map_err(ctx)?;
        (Interface::ModelExchange, r)
    } else if cs {
        let mut inst = import
            .instantiate_cs(name, false, false)
            .map_err(|e| ctx(fmi_error("fmi2Instantiate (Co-Simulation)", e)))?;
        initialize(&mut inst, &reals, &booleans).map_err(ctx)?;
        (
            Interface::CoSimulation,
            linearise_instance(&mut inst, &l).map_err(ctx)?,
        )
    } else {
        return Err(ctx(
            "the FMU provides no directional derivatives (providesDirectionalDerivative is not true for ModelExchange or CoSimulation); the linearisation needs fmi2GetDirectionalDerivative".into(),
        ));
    };
    Ok(FmuLinearisation {
        model_name: md.model_name.clone(),
        interface,
        states: l.states.into_iter().map(|(n, _)| n).collect(),
        x0: p.x0,
        u0: p.u0,
        residual: p.residual,
        newton_steps: p.newton_steps,
        a: p.a,
        b: p.b,
        c: p.c,
        d: p.d,
    })
}

/// Structural zeros and ones are checked to this, relative to the largest entry of A and B
/// (and at least 1): a foreign FMU's derivatives may carry rounding where the structure has an
/// exact 0 (`heli_plant.fmu` at rest has exact ones and zeros).
pub const STRUCTURE_TOL: f64 = 1e-12;

/// The tolerance of a structural 0 or 1 in a model whose A and B are `a` and `b`.
fn structure_tol(a: f64, b: f64) -> f64 {
    STRUCTURE_TOL * a.max(b).max(1.0)
}

/// The index of the single 1 of a unit row (every other entry 0), to `tol`.
fn unit_row(m: &DMatrix<f64>, row: usize, tol: f64) -> Option<usize> {
    let r = m.row(row);
    let ones: Vec<usize> = (0..r.len())
        .filter(|&j| (r[j] - 1.0).abs() <= tol)
        .collect();
    (ones.len() == 1 && (0..r.len()).all(|j| r[j].abs() <= tol || j == ones[0])).then(|| ones[0])
}

impl FmuLinearisation {
    /// The linearisation as the design model: states ordered `[pitch, yaw, pitch_rate,
    /// yaw_rate]` (the FMU's indices of these four in `order`), C = [I 0], D = 0; an error naming
    /// what differs otherwise.
    pub fn design_model(&self) -> Result<(LinearModel, [usize; 4]), String> {
        let n = self.states.len();
        if n != 4 {
            return Err(format!(
                "the design model has 4 states [pitch, yaw, pitch_rate, yaw_rate]; the FMU has {n}: {:?}",
                self.states
            ));
        }
        let tol = structure_tol(self.a.amax(), self.b.amax());
        if let Some(v) = self.d.iter().find(|v| v.abs() > tol) {
            return Err(format!(
                "the plant is not strictly proper: D = d[pitch, yaw]/d[V_p, V_y] has the entry {v} (the design assumes D = 0)"
            ));
        }
        let mut order = [0; 4];
        for (axis, name) in OUTPUTS.iter().enumerate() {
            let position = unit_row(&self.c, axis, tol).ok_or_else(|| {
                format!(
                    "the output {name} is not one of the states (its row of C = d y/dx is {:?}, not a unit row)",
                    self.c.row(axis).iter().collect::<Vec<_>>()
                )
            })?;
            let rate = unit_row(&self.a, position, tol)
                .filter(|_| self.b.row(position).iter().all(|v| v.abs() <= tol))
                .ok_or_else(|| {
                    format!(
                        "the derivative of {name} (state {}) is not a state: its row of A is {:?} and of B {:?}; the design model needs [{name}, {name}_rate] with d({name})/dt = {name}_rate",
                        self.states[position],
                        self.a.row(position).iter().collect::<Vec<_>>(),
                        self.b.row(position).iter().collect::<Vec<_>>()
                    )
                })?;
            order[axis] = position;
            order[2 + axis] = rate;
        }
        let mut seen = order;
        seen.sort_unstable();
        if seen != [0, 1, 2, 3] {
            return Err(format!(
                "pitch, yaw and their derivatives are not four different states (states {:?} of {:?})",
                order, self.states
            ));
        }
        let model = LinearModel {
            a: Matrix4::from_fn(|i, j| self.a[(order[i], order[j])]),
            b: Matrix4x2::from_fn(|i, k| self.b[(order[i], k)]),
            c: Matrix2x4::from_fn(|i, j| self.c[(i, order[j])]),
        };
        Ok((model, order))
    }
}

/// The entries of `model` that the design model's structure (`linear_design_model`) fixes and
/// that differ from it by more than [`STRUCTURE_TOL`] (relative): (name, value). Empty when
/// some nominal parameters reproduce it.
pub fn structure_deviations(model: &LinearModel) -> Vec<(String, f64)> {
    let tol = structure_tol(model.a.amax(), model.b.amax());
    let mut out = Vec::new();
    for i in 0..4 {
        for j in 0..4 {
            let expected = match (i, j) {
                (0, 2) | (1, 3) => Some(1.0),
                (2, 2) | (3, 3) => None,
                _ => Some(0.0),
            };
            if let Some(e) = expected
                && (model.a[(i, j)] - e).abs() > tol
            {
                out.push((format!("A[{},{}]", i + 1, j + 1), model.a[(i, j)]));
            }
        }
        for k in 0..2 {
            if i < 2 && model.b[(i, k)].abs() > tol {
                out.push((format!("B[{},{}]", i + 1, k + 1), model.b[(i, k)]));
            }
        }
    }
    out
}

/// The controller's nominal parameters whose linear design model is `model` and whose gravity
/// feed-forward at pitch 0 is `u0`, as far as they can be: J_p, J_y, m, l are kept from `base`
/// (`linear_design_model` depends only on the ratios to J_Tp = J_p + m l^2, J_Ty = J_y + m l^2),
/// B_p, B_y, K_pp, K_py, K_yp, K_yy solved from A and B, and g from the pitch torque of `u0`:
/// g = (K_pp u0_p + K_py u0_y) / (m l). The feed-forward then equals `u0` exactly when the
/// equilibrium needs no yaw torque (K_yp u0_p + K_yy u0_y = 0); the second value returned is
/// that yaw torque (N.m, in the nominal model's units). An error when the model does not have
/// the design model's structure ([`structure_deviations`]) or the parameters fail
/// [`HeliParams::validate`].
pub fn nominal_parameters(
    model: &LinearModel,
    u0: [f64; 2],
    base: &HeliParams,
) -> Result<(HeliParams, f64), String> {
    let dev = structure_deviations(model);
    if !dev.is_empty() {
        let list: Vec<String> = dev.iter().map(|(n, v)| format!("{n} = {v}")).collect();
        return Err(format!(
            "the linearisation does not have the structure of the controller's observer model (linear_design_model): {}",
            list.join(", ")
        ));
    }
    let (j_tp, j_ty) = (base.j_tp(), base.j_ty());
    let (a, b) = (&model.a, &model.b);
    let mut p = HeliParams {
        k_pp: b[(2, 0)] * j_tp,
        k_py: b[(2, 1)] * j_tp,
        k_yp: b[(3, 0)] * j_ty,
        k_yy: b[(3, 1)] * j_ty,
        b_p: -a[(2, 2)] * j_tp,
        b_y: -a[(3, 3)] * j_ty,
        ..*base
    };
    let tau_p = p.k_pp * u0[0] + p.k_py * u0[1];
    let tau_y = p.k_yp * u0[0] + p.k_yy * u0[1];
    p.g = tau_p / (p.m * p.l);
    p.validate()
        .map_err(|e| format!("no nominal parameters reproduce the linearisation: {e}"))?;
    Ok((p, tau_y))
}

#[cfg(test)]
mod tests {
    use super::*;
    use heli_models::plant::linear_model::linear_design_model;

    fn linearisation(model: &LinearModel, order: [usize; 4]) -> FmuLinearisation {
        // The FMU's state `order[i]` is the design model's state i.
        let mut a = DMatrix::zeros(4, 4);
        let mut b = DMatrix::zeros(4, 2);
        let mut c = DMatrix::zeros(2, 4);
        for i in 0..4 {
            for j in 0..4 {
                a[(order[i], order[j])] = model.a[(i, j)];
            }
            for k in 0..2 {
                b[(order[i], k)] = model.b[(i, k)];
            }
        }
        for i in 0..2 {
            for j in 0..4 {
                c[(i, order[j])] = model.c[(i, j)];
            }
        }
        FmuLinearisation {
            model_name: "test".into(),
            interface: Interface::ModelExchange,
            states: ["s0", "s1", "s2", "s3"].map(String::from).to_vec(),
            x0: vec![0.0; 4],
            u0: [0.0; 2],
            residual: 0.0,
            newton_steps: 0,
            a,
            b,
            c,
            d: DMatrix::zeros(2, 2),
        }
    }

    #[test]
    fn states_are_ordered_by_structure() {
        let m = linear_design_model(&HeliParams::PAPER);
        for order in [[0, 1, 2, 3], [2, 0, 3, 1], [3, 2, 1, 0]] {
            let (got, found) = linearisation(&m, order).design_model().unwrap();
            assert_eq!(found, order);
            assert_eq!(got, m);
        }
    }

    #[test]
    fn rounding_level_entries_keep_the_structure() {
        // 1e-16 where the structure has 0 (a foreign FMU's rounding): accepted, and the
        // nominal parameters reproduce the model to that level.
        let mut m = linear_design_model(&HeliParams::PAPER);
        m.a[(3, 0)] = 1e-16;
        m.b[(0, 1)] = -1e-16;
        let mut l = linearisation(&m, [0, 1, 2, 3]);
        l.d[(0, 0)] = 1e-17;
        assert_eq!(l.design_model().unwrap().0, m);
        assert!(structure_deviations(&m).is_empty());
        let (p, _) = nominal_parameters(&m, [0.0; 2], &HeliParams::PAPER).unwrap();
        let back = linear_design_model(&p);
        assert!((back.a - m.a).amax() < 1e-15 && (back.b - m.b).amax() < 1e-15);
        // 1e-9 is structure: refused.
        m.a[(3, 0)] = 1e-9;
        assert_eq!(structure_deviations(&m), [("A[4,1]".to_string(), 1e-9)]);
    }

    #[test]
    fn other_structures_are_refused_with_what_differs() {
        let m = linear_design_model(&HeliParams::PAPER);
        let mut l = linearisation(&m, [0, 1, 2, 3]);
        l.d[(1, 0)] = 0.5;
        let e = l.design_model().unwrap_err();
        assert!(
            e.contains("not strictly proper") && e.contains("0.5"),
            "{e}"
        );
        let mut l = linearisation(&m, [0, 1, 2, 3]);
        l.c[(0, 2)] = 0.1;
        let e = l.design_model().unwrap_err();
        assert!(e.contains("output pitch is not one of the states"), "{e}");
        let mut l = linearisation(&m, [0, 1, 2, 3]);
        l.b[(1, 1)] = 0.2;
        let e = l.design_model().unwrap_err();
        assert!(
            e.contains("derivative of yaw (state s1) is not a state"),
            "{e}"
        );
        let mut l = linearisation(&m, [0, 1, 2, 3]);
        l.states.push("s4".into());
        let e = l.design_model().unwrap_err();
        assert!(e.contains("the FMU has 5"), "{e}");
    }

    #[test]
    fn nominal_parameters_reproduce_the_model_and_the_feedforward() {
        // A plant with other torque constants and damping: with the same J_p, J_y, m, l the
        // solved parameters are the plant's own (closed form), and the feed-forward of the
        // solved set is the plant's input equilibrium.
        let plant = HeliParams {
            k_pp: 0.25,
            k_py: -0.01,
            k_yp: 0.03,
            k_yy: 0.09,
            b_p: 0.6,
            b_y: 0.4,
            g: 9.7,
            ..HeliParams::PAPER
        };
        let m = linear_design_model(&plant);
        let u0 = plant.gravity_feedforward(0.0);
        let (p, tau_y) = nominal_parameters(&m, u0, &HeliParams::PAPER).unwrap();
        for (x, y) in p.to_array().iter().zip(plant.to_array()) {
            assert!((x - y).abs() <= 1e-14 * y.abs(), "{x} vs {y}");
        }
        assert!(tau_y.abs() < 1e-15, "{tau_y}");
        let back = linear_design_model(&p);
        assert!((back.a - m.a).amax() < 1e-14 && (back.b - m.b).amax() < 1e-14);
        let ff = p.gravity_feedforward(0.0);
        assert!((ff[0] - u0[0]).abs() < 1e-12 && (ff[1] - u0[1]).abs() < 1e-12);
        // Another structure: refused, naming the entry.
        let mut coupled = m;
        coupled.a[(3, 2)] = 0.1;
        let e = nominal_parameters(&coupled, u0, &HeliParams::PAPER).unwrap_err();
        assert!(e.contains("A[4,3] = 0.1"), "{e}");
    }
}
