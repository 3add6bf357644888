//! `dist/heli_controller.fmu` through the `fmi` crate's importer: the defaults load, the LQR law
//! and the direct feedthrough against closed forms written here from the equations, FMU states
//! reproduce a trajectory bit for bit, the paper's printed gains raise the unstable-observer
//! warning, and absurd parameters give errors, never a crash.
//!
//! The closed forms use the paper's nominal parameters (eq. 9), restated here:
//! u_ff(pitch) = [[K_pp, K_py], [K_yp, K_yy]]^-1 [m g l cos(pitch); 0].

mod common;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::schema::ScalarVariableElement;
use fmi::fmi2::{Fmi2Error, Fmi2Res};
use fmi::traits::{FmiImport, FmiStatus};
use nalgebra::{Matrix2, Matrix4, SMatrix};

use common::{Initialize, import, instantiate, messages, vr};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const FMU: &str = "heli_controller";
const INPUTS: [&str; 6] = [
    "pitch_ref",
    "yaw_ref",
    "pitch",
    "yaw",
    "pitch_rate",
    "yaw_rate",
];
const STATES: [&str; 8] = [
    "z_pitch",
    "z_yaw",
    "pitch_hat",
    "yaw_hat",
    "pitch_rate_hat",
    "yaw_rate_hat",
    "d_p_hat",
    "d_y_hat",
];

// The paper's nominal parameters (eq. 9), the defaults of the FMU.
const K_PP: f64 = 0.204;
const K_PY: f64 = 0.0068;
const K_YP: f64 = 0.0219;
const K_YY: f64 = 0.072;
const B_P: f64 = 0.8;
// The measured yaw damping happens to be close to 1/pi; it is not meant to be 1/pi.
#[allow(clippy::approx_constant)]
const B_Y: f64 = 0.318;
const J_P: f64 = 0.038;
const J_Y: f64 = 0.043;
const MASS: f64 = 1.387;
const ARM: f64 = 0.186;
const GRAVITY: f64 = 9.81;

fn gravity_feedforward(pitch: f64) -> [f64; 2] {
    let det = K_PP * K_YY - K_PY * K_YP;
    let tau = MASS * GRAVITY * ARM * pitch.cos();
    // Inverse of [[K_pp, K_py], [K_yp, K_yy]] applied to [tau; 0].
    [K_YY * tau / det, -K_YP * tau / det]
}

/// The Real start value of `name` in the FMU's own model description.
fn start(import: &Fmi2Import, name: &str) -> f64 {
    let var = import
        .model_description()
        .model_variables
        .variables
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"));
    match &var.elem {
        ScalarVariableElement::Real(r) => r.start.expect("a start value"),
        other => panic!("{name} is not a Real: {other:?}"),
    }
}

fn vrs<const N: usize>(import: &Fmi2Import, names: [&str; N]) -> [u32; N] {
    names.map(|n| vr(import, n))
}

fn get<const N: usize>(fmu: &mut InstanceCS, import: &Fmi2Import, names: [&str; N]) -> [f64; N] {
    let mut out = [0.0; N];
    fmu.get_real(&vrs(import, names), &mut out).unwrap();
    out
}

fn set_real(fmu: &mut InstanceCS, import: &Fmi2Import, values: &[(&str, f64)]) {
    let refs: Vec<u32> = values.iter().map(|(n, _)| vr(import, n)).collect();
    let xs: Vec<f64> = values.iter().map(|(_, x)| *x).collect();
    fmu.set_real(&refs, &xs).unwrap();
}

fn set_matrix(fmu: &mut InstanceCS, import: &Fmi2Import, name: &str, rows: &[&[f64]]) {
    for (i, row) in rows.iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            set_real(
                fmu,
                import,
                &[(&format!("{name}[{},{}]", i + 1, j + 1), *x)],
            );
        }
    }
}

fn set_vector(fmu: &mut InstanceCS, import: &Fmi2Import, name: &str, xs: &[f64]) {
    for (i, x) in xs.iter().enumerate() {
        set_real(fmu, import, &[(&format!("{name}[{}]", i + 1), *x)]);
    }
}

#[test]
fn defaults_load_and_initialize_without_warnings() {
    let import = import(FMU);
    let name = "ctrl_defaults";
    let mut fmu = instantiate(&import, name);
    fmu.enter_init(0.0, Some(10.0)).unwrap();
    let status = fmu.exit_init().unwrap();
    assert!(matches!(status, Fmi2Res::OK), "{status:?}");
    let mut mode = [0];
    fmu.get_integer(&[vr(&import, "mode")], &mut mode).unwrap();
    let mut ff = [0];
    fmu.get_boolean(&[vr(&import, "gravity_ff")], &mut ff)
        .unwrap();
    assert_eq!(
        (mode[0], ff[0]),
        (1, 1),
        "default mode pi_sfb_pio, feed-forward on"
    );
    // All controller states start at 0; with r = y = 0 the output is the feed-forward alone.
    assert_eq!(get(&mut fmu, &import, STATES), [0.0; 8]);
    let v = get(&mut fmu, &import, ["V_p", "V_y"]);
    let ff = gravity_feedforward(0.0);
    assert!(
        (v[0] - ff[0]).abs() < 1e-12 && (v[1] - ff[1]).abs() < 1e-12,
        "{v:?}"
    );
    let warnings: Vec<_> = messages(name)
        .into_iter()
        .filter(|r| r.level == log::Level::Warn)
        .collect();
    assert!(warnings.is_empty(), "{warnings:?}");
}

/// u = -K (x - [r; 0]) + u_ff(pitch) with the paper's printed K, the default of `K_lqr`; the
/// law selected by the Enumeration `mode` or by the Integer `mode_number` (for importers
/// without Enumerations, libcosim).
#[test]
fn lqr_output_is_the_closed_form_full_state_feedback() {
    for selection in ["mode", "mode_number"] {
        lqr_closed_form(selection);
    }
}

fn lqr_closed_form(selection: &str) {
    let k = [[30.1, 1.1, 6.6, -0.2], [-0.05, 3.1, -1.5, 5.0]];
    let import = import(FMU);
    let mut fmu = instantiate(&import, &format!("ctrl_lqr_{selection}"));
    fmu.enter_init(0.0, None).unwrap();
    fmu.set_integer(&[vr(&import, selection)], &[2]).unwrap();
    fmu.exit_init().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut t = 0.0;
    for _ in 0..50 {
        let w: [f64; 6] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        fmu.set_real(&vrs(&import, INPUTS), &w).unwrap();
        let error = [w[2] - w[0], w[3] - w[1], w[4], w[5]];
        let ff = gravity_feedforward(w[2]);
        for (i, name) in ["V_p", "V_y"].iter().enumerate() {
            let u: f64 = -(0..4).map(|j| k[i][j] * error[j]).sum::<f64>();
            let [v] = get(&mut fmu, &import, [name]);
            assert!(
                (v - (u + ff[i])).abs() <= 1e-12 * (1.0 + u.abs()),
                "{name}: {v} vs {}",
                u + ff[i]
            );
            let [u_fmu] = get(&mut fmu, &import, [["u_p", "u_y"][i]]);
            assert!((u_fmu - u).abs() <= 1e-12 * (1.0 + u.abs()));
        }
        fmu.do_step(t, 0.01, true).unwrap();
        t += 0.01;
        // lqr has no controller dynamics: its states stay at their start value 0.
        assert_eq!(get(&mut fmu, &import, STATES), [0.0; 8]);
    }
}

/// After fmi2SetReal of inputs, fmi2GetReal of V reflects them: before any step (states 0) V is
/// kp (b r - y) + u_ff(y_pitch) (b the setpoint weights); after steps, changing only the inputs
/// changes V by kp d(b r - y) + d u_ff, whatever the (unchanged) controller states are.
#[test]
fn outputs_follow_inputs_set_at_a_communication_point() {
    let import = import(FMU);
    let kp = [start(&import, "kp[1]"), start(&import, "kp[2]")];
    let b = [start(&import, "b[1]"), start(&import, "b[2]")];
    let mut fmu = instantiate(&import, "ctrl_feedthrough");
    fmu.enter_init(0.0, None).unwrap();
    fmu.exit_init().unwrap();
    let inputs = vrs(&import, ["pitch_ref", "yaw_ref", "pitch", "yaw"]);
    let w0 = [0.8, -0.4, 0.1, 0.25];
    fmu.set_real(&inputs, &w0).unwrap();
    let v0 = get(&mut fmu, &import, ["V_p", "V_y"]);
    let ff0 = gravity_feedforward(w0[2]);
    for i in 0..2 {
        let expected = kp[i] * (b[i] * w0[i] - w0[i + 2]) + ff0[i];
        assert!((v0[i] - expected).abs() < 1e-12 * expected.abs().max(1.0));
    }
    let mut t = 0.0;
    for _ in 0..30 {
        fmu.do_step(t, 0.01, true).unwrap();
        t += 0.01;
    }
    let before = get(&mut fmu, &import, ["V_p", "V_y"]);
    let w1 = [1.0, 0.3, -0.2, 0.5];
    fmu.set_real(&inputs, &w1).unwrap();
    let after = get(&mut fmu, &import, ["V_p", "V_y"]);
    let ff1 = gravity_feedforward(w1[2]);
    for i in 0..2 {
        let change =
            kp[i] * ((b[i] * w1[i] - w1[i + 2]) - (b[i] * w0[i] - w0[i + 2])) + ff1[i] - ff0[i];
        assert!(
            ((after[i] - before[i]) - change).abs() < 1e-9 * change.abs().max(1.0),
            "axis {i}: {} vs {change}",
            after[i] - before[i]
        );
    }
}

/// Run from step `from` to `to` with time-varying inputs; return every output and state bit.
fn run(fmu: &mut InstanceCS, import: &Fmi2Import, from: usize, to: usize) -> Vec<u64> {
    const H: f64 = 2e-3;
    let outputs = vrs(
        import,
        [
            "V_p",
            "V_y",
            "u_p",
            "u_y",
            "pitch_hat",
            "yaw_hat",
            "pitch_rate_hat",
            "yaw_rate_hat",
            "d_p_hat",
            "d_y_hat",
            "z_pitch",
            "z_yaw",
        ],
    );
    let inputs = vrs(import, INPUTS);
    let mut bits = Vec::new();
    for k in from..to {
        let t = k as f64 * H;
        let w = [
            1.0,
            0.5,
            0.3 * (1.7 * t).sin(),
            0.2 * (0.9 * t).cos(),
            0.0,
            0.0,
        ];
        fmu.set_real(&inputs, &w).unwrap();
        fmu.do_step(t, H, true).unwrap();
        let mut y = [0.0; 12];
        fmu.get_real(&outputs, &mut y).unwrap();
        bits.extend(y.map(f64::to_bits));
    }
    bits
}

#[test]
fn fmu_states_reproduce_the_trajectory_bit_for_bit() {
    let import = import(FMU);
    let mut fmu = instantiate(&import, "ctrl_state");
    fmu.enter_init(0.0, None).unwrap();
    fmu.exit_init().unwrap();
    run(&mut fmu, &import, 0, 500);
    let saved = fmu.get_fmu_state().unwrap();
    let first = run(&mut fmu, &import, 500, 1000);

    fmu.set_fmu_state(&saved).ok().unwrap();
    let second = run(&mut fmu, &import, 500, 1000);
    assert_eq!(first, second, "get/set FMU state");

    let bytes = fmu.serialize_fmu_state(&saved).unwrap();
    let restored = fmu.deserialize_fmu_state(&bytes).unwrap();
    fmu.set_fmu_state(&restored).ok().unwrap();
    let third = run(&mut fmu, &import, 500, 1000);
    assert_eq!(first, third, "serialize/deserialize FMU state");

    // A second instance restored from the bytes continues identically too.
    let mut other = instantiate(&import, "ctrl_state_other");
    other.enter_init(0.0, None).unwrap();
    other.exit_init().unwrap();
    let state = other.deserialize_fmu_state(&bytes).unwrap();
    other.set_fmu_state(&state).ok().unwrap();
    assert_eq!(
        first,
        run(&mut other, &import, 500, 1000),
        "another instance"
    );
}

/// Linear design model (A, B) of the paper's parameters, written from the equations.
fn design_model() -> (Matrix4<f64>, SMatrix<f64, 4, 2>) {
    let j_tp = J_P + MASS * ARM * ARM;
    let j_ty = J_Y + MASS * ARM * ARM;
    let mut a = Matrix4::zeros();
    a[(0, 2)] = 1.0;
    a[(1, 3)] = 1.0;
    a[(2, 2)] = -B_P / j_tp;
    a[(3, 3)] = -B_Y / j_ty;
    let mut b = SMatrix::<f64, 4, 2>::zeros();
    b[(2, 0)] = K_PP / j_tp;
    b[(2, 1)] = K_PY / j_tp;
    b[(3, 0)] = K_YP / j_ty;
    b[(3, 1)] = K_YY / j_ty;
    (a, b)
}

/// The paper's printed gains (Lp's missing fourth row set to 0) make the observer error
/// dynamics M = [[A - Lp C, B], [-Li C, 0]] unstable: det M = det(Li) det([A(:, 3:4), B]) < 0,
/// and a real 6 x 6 matrix with all eigenvalues in the open left half-plane has det > 0. The
/// warning must reach the importer's logger, and the eigenvalue it names must be a root of
/// det(M - lambda I) (a sign change across it).
#[test]
fn paper_printed_gains_warn_about_the_unstable_observer() {
    let k1: [&[f64]; 2] = [&[40.5, 131.7, 5.0, 7.4], &[-20.3, 440.0, -7.0, 24.0]];
    let lp: [&[f64]; 4] = [&[2.18, 51.7], &[2.4, 2.8], &[21.6, 100.0], &[0.0, 0.0]];
    let li: [&[f64]; 2] = [&[17.3, 100.7], &[200.1, 90.1]];
    let import = import(FMU);
    let name = "ctrl_paper_gains";
    let mut fmu = instantiate(&import, name);
    fmu.enter_init(0.0, None).unwrap();
    set_matrix(&mut fmu, &import, "K1", &k1);
    set_vector(&mut fmu, &import, "kp", &[46.0, 100.0]);
    set_vector(&mut fmu, &import, "ki", &[161.0, 200.0]);
    set_matrix(&mut fmu, &import, "Lp", &lp);
    set_matrix(&mut fmu, &import, "Li", &li);
    let status = fmu.exit_init().unwrap();
    assert!(matches!(status, Fmi2Res::Warning), "{status:?}");

    // The oracle: the determinant argument, and M itself for the root check.
    let (a, b) = design_model();
    let li_m = Matrix2::new(li[0][0], li[0][1], li[1][0], li[1][1]);
    let mut a34_b = Matrix4::zeros();
    a34_b
        .fixed_view_mut::<4, 2>(0, 0)
        .copy_from(&a.fixed_view::<4, 2>(0, 2));
    a34_b.fixed_view_mut::<4, 2>(0, 2).copy_from(&b);
    assert!(li_m.determinant() * a34_b.determinant() < 0.0);
    let mut m = SMatrix::<f64, 6, 6>::zeros();
    m.fixed_view_mut::<4, 4>(0, 0).copy_from(&a);
    for i in 0..4 {
        m[(i, 0)] -= lp[i][0];
        m[(i, 1)] -= lp[i][1];
    }
    m.fixed_view_mut::<4, 2>(0, 4).copy_from(&b);
    for i in 0..2 {
        m[(4 + i, 0)] = -li[i][0];
        m[(4 + i, 1)] = -li[i][1];
    }
    let char_poly = |lambda: f64| (m - SMatrix::<f64, 6, 6>::identity() * lambda).determinant();
    assert!(m.determinant() < 0.0);

    let warnings: Vec<String> = messages(name)
        .into_iter()
        .filter(|r| r.level == log::Level::Warn)
        .map(|r| r.message)
        .collect();
    let observer: Vec<&String> = warnings
        .iter()
        .filter(|w| w.contains("observer error dynamics"))
        .collect();
    assert!(!observer.is_empty(), "no observer warning in {warnings:?}");
    for w in &observer {
        let lambda: f64 = w
            .split("eigenvalue ")
            .nth(1)
            .and_then(|rest| rest.split_whitespace().next())
            .and_then(|x| x.parse().ok())
            .unwrap_or_else(|| panic!("no real eigenvalue in {w:?}"));
        assert!(lambda >= 0.0, "{w}");
        assert!(
            char_poly(lambda - 1e-5) * char_poly(lambda + 1e-5) < 0.0,
            "{lambda} is not an eigenvalue of the observer error dynamics"
        );
    }
    assert!(
        warnings.iter().any(|w| w.contains("closed loop")),
        "{warnings:?}"
    );
    // Warnings do not stop the simulation.
    fmu.do_step(0.0, 0.01, true).unwrap();
}

/// Absurd parameters are reported as errors or warnings, never as a crash (a panic would
/// surface as fmi2Fatal or abort the test process).
#[test]
fn absurd_parameters_fail_cleanly() {
    let import = import(FMU);

    // Zero inertia: rejected at fmi2ExitInitializationMode, naming the parameter.
    let name = "ctrl_zero_inertia";
    let mut fmu = instantiate(&import, name);
    fmu.enter_init(0.0, None).unwrap();
    set_real(&mut fmu, &import, &[("J_p", 0.0), ("m", 0.0)]);
    let _ = get(&mut fmu, &import, ["V_p", "V_y"]); // outputs before validation: no crash
    assert!(matches!(fmu.exit_init(), Err(Fmi2Error::Error)));
    assert!(
        messages(name)
            .iter()
            .any(|r| r.level == log::Level::Error && r.message.contains("J_p")),
        "{:?}",
        messages(name)
    );

    // Huge gains: the analysis cannot be done (warning), and the step refuses (error).
    let name = "ctrl_huge_gains";
    let mut fmu = instantiate(&import, name);
    fmu.enter_init(0.0, None).unwrap();
    set_real(
        &mut fmu,
        &import,
        &[("Lp[3,1]", 1e300), ("Li[2,2]", -1e300)],
    );
    assert!(matches!(fmu.exit_init(), Ok(Fmi2Res::Warning)));
    set_real(&mut fmu, &import, &[("pitch", 0.1)]);
    assert!(matches!(
        fmu.do_step(0.0, 0.01, true),
        Err(Fmi2Error::Error)
    ));
    assert!(
        messages(name)
            .iter()
            .any(|r| r.level == log::Level::Error && r.message.contains("too fast")),
        "{:?}",
        messages(name)
    );

    // mode and mode_number naming different laws: rejected, naming both; a mode_number that
    // is no item's number is refused when set.
    let mut fmu = instantiate(&import, "ctrl_mode_number_range");
    fmu.enter_init(0.0, None).unwrap();
    assert!(
        fmu.set_integer(&[vr(&import, "mode_number")], &[3])
            .is_err()
    );
    let name = "ctrl_mode_contradiction";
    let mut fmu = instantiate(&import, name);
    fmu.enter_init(0.0, None).unwrap();
    fmu.set_integer(&[vr(&import, "mode"), vr(&import, "mode_number")], &[2, 1])
        .unwrap();
    assert!(matches!(fmu.exit_init(), Err(Fmi2Error::Error)));
    assert!(
        messages(name).iter().any(|r| r.level == log::Level::Error
            && r.message
                .contains("mode_number = 1 (pi_sfb_pio) contradicts mode = 2 (lqr)")),
        "{:?}",
        messages(name)
    );

    // A singular torque matrix: rejected, not divided by.
    let name = "ctrl_singular";
    let mut fmu = instantiate(&import, name);
    fmu.enter_init(0.0, None).unwrap();
    set_real(&mut fmu, &import, &[("K_py", 0.204), ("K_yp", 0.072)]);
    assert!(matches!(fmu.exit_init(), Err(Fmi2Error::Error)));
}
