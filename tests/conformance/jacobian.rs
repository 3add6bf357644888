//! Directional derivatives and `ModelStructure` of every FMU that declares
//! `providesDirectionalDerivative`, through the C ABI of a Model Exchange instance:
//!
//! - every column of `fmi2GetDirectionalDerivative` (unknowns: the outputs and derivatives of
//!   `ModelStructure`; knowns: the inputs and the continuous states) against central
//!   differences of `fmi2GetReal` after `fmi2SetReal` / `fmi2SetContinuousStates`;
//! - the structural pattern: over random points and every combination of the Boolean and
//!   Enumeration parameters, the set of knowns with a non-zero partial derivative equals the
//!   `dependencies` the description declares for each unknown (nothing missing, nothing
//!   declared that never acts).
//!
//! The points are drawn with magnitudes up to 20 (inputs) and 2 (states) so that the output and
//! amplifier limits are active at many of them, which is where some dependencies appear (the
//! feed-forward's pitch in a limited yaw axis, for example).

use std::collections::BTreeSet;

use super::checks::Failures;
use super::description::{Causality, Kind, Variable};
use super::fmu::{self, Fmu, Instance, MODEL_EXCHANGE, OK, WARNING};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What one unknown or known is, by its index (from 1) in the description.
struct Structure<'a> {
    /// (index, variable) of every unknown with declared dependencies.
    unknowns: Vec<(usize, &'a Variable)>,
    /// (index, variable) of the inputs (Reals).
    inputs: Vec<(usize, &'a Variable)>,
    /// (index, variable) of the continuous states, in the order of the state vector.
    states: Vec<(usize, &'a Variable)>,
}

fn structure(fmu: &Fmu) -> Structure<'_> {
    let d = &fmu.description;
    let indexed = || d.variables.iter().enumerate().map(|(i, v)| (i + 1, v));
    // The state vector's order is that of the derivatives in the description.
    let states = indexed()
        .filter_map(|(_, v)| v.derivative_of)
        .map(|s| (s, &d.variables[s - 1]))
        .collect();
    Structure {
        unknowns: indexed()
            .filter(|(_, v)| v.dependencies.is_some())
            .collect(),
        inputs: indexed()
            .filter(|(_, v)| v.causality == Causality::Input && v.kind == Kind::Real)
            .collect(),
        states,
    }
}

/// The Boolean and Enumeration parameters and every combination of their values.
fn parameter_combinations(fmu: &Fmu) -> Vec<Vec<(&Variable, i32)>> {
    let choices: Vec<(&Variable, Vec<i32>)> = fmu
        .description
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .filter_map(|v| match v.kind {
            Kind::Boolean => Some((v, vec![0, 1])),
            Kind::Enumeration => Some((v, v.enum_items.clone())),
            _ => None,
        })
        .collect();
    let mut combos = vec![Vec::new()];
    for (v, values) in choices {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                values.iter().map(move |&x| {
                    let mut c = c.clone();
                    c.push((v, x));
                    c
                })
            })
            .collect();
    }
    combos
}

/// A Model Exchange instance with `parameters`, in Continuous-Time Mode; with `perturb`, every
/// Real parameter moved off its start value (x (1 + 0.1 r) + 0.01 r', within its min), so that
/// a gain that happens to be 0 by default (K1[1,1] of the controller) acts too: the declared
/// dependencies hold for every parameter value.
fn instance<'a>(
    fmu: &'a Fmu,
    parameters: &[(&Variable, i32)],
    perturb: Option<&mut ChaCha8Rng>,
) -> Instance<'a> {
    let inst = fmu
        .try_instance_of("jacobian", false, MODEL_EXCHANGE)
        .expect("fmi2Instantiate(fmi2ModelExchange)");
    if let Some(rng) = perturb {
        for v in fmu
            .description
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Parameter && v.kind == Kind::Real)
        {
            let x = v.real_start();
            let moved = (x * (1.0 + 0.1 * rng.random_range(-1.0..1.0))
                + 0.01 * rng.random_range(-1.0..1.0))
            .max(v.min.unwrap_or(f64::MIN));
            assert_eq!(
                inst.set_real(&[v.vr], &[moved]),
                OK,
                "{}: set {}",
                fmu.id(),
                v.name
            );
        }
    }
    for (v, x) in parameters {
        let s = match v.kind {
            Kind::Boolean => inst.set_boolean(&[v.vr], &[*x]),
            _ => inst.set_integer(&[v.vr], &[*x]),
        };
        assert_eq!(s, OK, "{}: set {} = {x}", fmu.id(), v.name);
    }
    assert_eq!(inst.setup(), OK);
    assert_eq!(inst.enter_init(), OK);
    let s = inst.exit_init();
    assert!(s == OK || s == WARNING, "{}: exit init {s}", fmu.id());
    unsafe {
        assert_eq!(inst.lib().fmi2EnterContinuousTimeMode(inst.c), OK);
    }
    inst.sink.take();
    inst
}

/// The values of the knowns (inputs, then states) at the instance's current point.
fn set_point(inst: &Instance<'_>, st: &Structure<'_>, known: &[f64]) {
    let (inputs, states) = known.split_at(st.inputs.len());
    let vrs: Vec<u32> = st.inputs.iter().map(|(_, v)| v.vr).collect();
    assert_eq!(inst.set_real(&vrs, inputs), OK);
    let s = unsafe {
        inst.lib()
            .fmi2SetContinuousStates(inst.c, states.as_ptr(), states.len())
    };
    assert_eq!(s, OK);
}

/// The unknowns at the instance's current point.
fn unknowns_at(inst: &Instance<'_>, st: &Structure<'_>) -> Vec<f64> {
    let vrs: Vec<u32> = st.unknowns.iter().map(|(_, v)| v.vr).collect();
    let (s, values) = inst.get_real(&vrs);
    assert_eq!(s, OK, "{}: fmi2GetReal of the unknowns", inst.fmu.id());
    values
}

/// The Jacobian column of the known `j` (an index into inputs then states).
fn column(inst: &Instance<'_>, st: &Structure<'_>, j: usize) -> Vec<f64> {
    let unknowns: Vec<u32> = st.unknowns.iter().map(|(_, v)| v.vr).collect();
    let known = st
        .inputs
        .iter()
        .chain(&st.states)
        .nth(j)
        .expect("known")
        .1
        .vr;
    let mut out = vec![f64::NAN; unknowns.len()];
    let s = unsafe {
        inst.lib().fmi2GetDirectionalDerivative(
            inst.c,
            unknowns.as_ptr(),
            unknowns.len(),
            &known,
            1,
            &1.0,
            out.as_mut_ptr(),
        )
    };
    assert_eq!(s, OK, "{}: fmi2GetDirectionalDerivative", inst.fmu.id());
    out
}

#[test]
fn directional_derivatives_match_central_differences_and_the_declared_structure() {
    let mut failures = Failures::default();
    let mut tested = 0;
    for fmu in fmu::all().iter().filter(|f| {
        f.description.model_exchange && f.description.capabilities.provides_directional_derivative
    }) {
        tested += 1;
        let id = fmu.id();
        let st = structure(fmu);
        let n_known = st.inputs.len() + st.states.len();
        let mut observed: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); st.unknowns.len()];
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for (parameters, perturbed) in parameter_combinations(fmu)
            .into_iter()
            .flat_map(|p| [(p.clone(), false), (p, true)])
        {
            let mut label: Vec<String> = parameters
                .iter()
                .map(|(v, x)| format!("{} = {x}", v.name))
                .collect();
            if perturbed {
                label.push("Real parameters perturbed".into());
            }
            let inst = instance(fmu, &parameters, perturbed.then_some(&mut rng));
            for _ in 0..40 {
                let point: Vec<f64> = (0..n_known)
                    .map(|j| if j < st.inputs.len() { 20.0 } else { 2.0 } * rng.random_range(-1.0..1.0))
                    .collect();
                set_point(&inst, &st, &point);
                for j in 0..n_known {
                    let jac = column(&inst, &st, j);
                    // h = 1e-4 relative: the right-hand sides are piecewise linear in most
                    // knowns (truncation error zero) or smooth (sin, cos: about h^2 = 1e-8).
                    let h = 1e-4 * point[j].abs().max(1.0);
                    let at = |delta: f64| {
                        let mut p = point.clone();
                        p[j] += delta;
                        set_point(&inst, &st, &p);
                        unknowns_at(&inst, &st)
                    };
                    let (plus, minus, base) = (at(h), at(-h), at(0.0));
                    let known_index = st.inputs.iter().chain(&st.states).nth(j).unwrap().0;
                    for (i, (unknown_index, unknown)) in st.unknowns.iter().enumerate() {
                        if jac[i] != 0.0 {
                            observed[i].insert(known_index);
                        }
                        let central = (plus[i] - minus[i]) / (2.0 * h);
                        // Within h of a limit the central difference straddles the kink: the
                        // one-sided difference on the side of the point agrees then.
                        let forward = (plus[i] - base[i]) / h;
                        let backward = (base[i] - minus[i]) / h;
                        // Rounding of the differenced values: a few eps |f| / h (the sums
                        // behind f reach 1e5 with the observer's gains).
                        let rounding = 100.0 * f64::EPSILON * plus[i].abs().max(minus[i].abs()) / h;
                        let tol = 1e-6 * jac[i].abs().max(1.0) + rounding;
                        failures.check(
                            [central, forward, backward]
                                .iter()
                                .any(|fd| (jac[i] - fd).abs() <= tol),
                            || {
                                format!(
                                    "{id} ({}): d {} (index {unknown_index}) / d #{known_index} = {} but the central difference is {central}",
                                    label.join(", "),
                                    unknown.name,
                                    jac[i]
                                )
                            },
                        );
                    }
                    set_point(&inst, &st, &point);
                }
            }
            inst.free();
        }
        for (i, (index, unknown)) in st.unknowns.iter().enumerate() {
            let declared: BTreeSet<usize> = unknown
                .dependencies
                .as_ref()
                .expect("an unknown")
                .iter()
                .copied()
                .collect();
            failures.check(observed[i] == declared, || {
                format!(
                    "{id}: {} (index {index}) declares dependencies {declared:?}, its partial derivatives are non-zero for {:?}",
                    unknown.name, observed[i]
                )
            });
        }
    }
    assert!(tested >= 2, "both FMUs provide directional derivatives");
    failures.assert_none("directional derivatives and ModelStructure", 1);
}
