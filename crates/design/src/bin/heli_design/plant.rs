//! `heli_design --plant PATH`: the robustness tuning on the linearisation of a plant FMU
//! (`heli_design::plant_fmu`) instead of the analytic design model of the paper's parameters.
//! Prints the linearisation, its deviation from the analytic model, and the controller's
//! nominal parameters that reproduce it (written with the gains by `--write-set PATH`).

use std::path::Path;

use anyhow::{Result, anyhow};
use heli_design::plant_fmu::{FmuLinearisation, linearise_fmu, nominal_parameters};
use heli_models::cases::StartValue;
use heli_models::params::HeliParams;
use heli_models::plant::linear_model::{LinearModel, linear_design_model};
use nalgebra::DMatrix;

/// The design model of the plant FMU and, when its structure allows, the nominal parameters
/// of the controller that reproduce it.
pub struct PlantModel {
    pub model: LinearModel,
    pub u0: [f64; 2],
    pub nominal: Option<HeliParams>,
}

fn dmatrix(m: &DMatrix<f64>) -> String {
    let rows: Vec<String> = (0..m.nrows())
        .map(|i| {
            let r: Vec<String> = m.row(i).iter().map(|x| format!("{x:.9}")).collect();
            format!("[{}]", r.join(", "))
        })
        .collect();
    format!("[{}]", rows.join(", "))
}

/// max |x - y| over A and B, and whether every entry is the same f64 (0 and -0 equal).
fn deviation(m: &LinearModel, reference: &LinearModel) -> (f64, bool) {
    let dev = (m.a - reference.a).amax().max((m.b - reference.b).amax());
    let dev = dev.max((m.c - reference.c).amax());
    (dev, m == reference)
}

/// `NAME=VALUE` of `--plant-start`: a Real, or a Boolean (true/false).
pub fn parse_start(arg: &str) -> Result<(String, StartValue), String> {
    let (name, value) = arg
        .split_once('=')
        .ok_or_else(|| format!("{arg:?} is not NAME=VALUE"))?;
    let value = match value.trim() {
        "true" => StartValue::Boolean(true),
        "false" => StartValue::Boolean(false),
        v => StartValue::Real(
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("{name}: {v:?} is not a finite number or true/false"))?,
        ),
    };
    Ok((name.trim().to_string(), value))
}

pub fn linearise(path: &Path, start: &[(String, StartValue)]) -> Result<PlantModel> {
    let l: FmuLinearisation = linearise_fmu(path, start).map_err(|e| anyhow!(e))?;
    if !start.is_empty() {
        let set: Vec<String> = start
            .iter()
            .map(|(n, v)| match v {
                StartValue::Real(x) => format!("{n} = {x}"),
                StartValue::Boolean(b) => format!("{n} = {b}"),
                StartValue::Item(i) => format!("{n} = {i}"),
            })
            .collect();
        println!(
            "plant start values (set before initialization): {}",
            set.join(", ")
        );
    }
    println!(
        "plant FMU {} ({}): linearised through fmi2GetDirectionalDerivative ({})",
        path.display(),
        l.model_name,
        l.interface.as_str()
    );
    println!(
        "  states (ModelStructure/Derivatives): [{}] at their initial values [{}]",
        l.states.join(", "),
        l.x0.iter()
            .map(|x| format!("{x}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "  input equilibrium (der x = 0): [V_p, V_y] = [{:.9}, {:.9}] V after {} Gauss-Newton step(s), max |der x| = {:e}",
        l.u0[0], l.u0[1], l.newton_steps, l.residual
    );
    println!("  A = d(der x)/dx = {}", dmatrix(&l.a));
    println!("  B = d(der x)/d[V_p, V_y] = {}", dmatrix(&l.b));
    println!("  C = d[pitch, yaw]/dx = {}", dmatrix(&l.c));
    println!("  D = d[pitch, yaw]/d[V_p, V_y] = {}", dmatrix(&l.d));
    let (model, order) = l.design_model().map_err(|e| {
        anyhow!(
            "{}: the linearisation does not fit the design model: {e}",
            path.display()
        )
    })?;
    if order != [0, 1, 2, 3] {
        let names: Vec<&str> = order.iter().map(|&i| l.states[i].as_str()).collect();
        println!(
            "  design model states [pitch, yaw, pitch_rate, yaw_rate] = the FMU's [{}]",
            names.join(", ")
        );
    }
    let paper = linear_design_model(&HeliParams::PAPER);
    let (dev, identical) = deviation(&model, &paper);
    println!(
        "  max |deviation| of (A, B, C) from the analytic linear design model of the paper's parameters: {dev:e} ({})",
        if identical {
            "bit-identical"
        } else {
            "not bit-identical"
        }
    );
    let nominal = match nominal_parameters(&model, l.u0, &HeliParams::PAPER) {
        Ok((p, tau_y)) => {
            let named: Vec<String> = HeliParams::NAMES
                .iter()
                .zip(p.to_array())
                .map(|(n, v)| format!("{n} = {v}"))
                .collect();
            println!(
                "  controller nominal parameters reproducing it (J_p, J_y, m, l kept at the controller's defaults): {}",
                named.join(", ")
            );
            let (back, _) = deviation(&linear_design_model(&p), &model);
            let ff = p.gravity_feedforward(0.0);
            println!(
                "    their linear design model deviates by {back:e}; their gravity feed-forward u_ff(0) = [{:.9}, {:.9}] V (yaw torque of the equilibrium {tau_y:e} N.m)",
                ff[0], ff[1]
            );
            Some(p)
        }
        Err(e) => {
            println!(
                "  NOTE: {e}; the gains below act as designed only with an observer model equal to the linearisation, which the controller FMU cannot take"
            );
            None
        }
    };
    Ok(PlantModel {
        model,
        u0: l.u0,
        nominal,
    })
}
