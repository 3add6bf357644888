//! `heli_design --plant`: the packaged plant FMU (`dist/heli_plant.fmu`, written by `cargo
//! xtask dist`) linearised through `fmi2GetDirectionalDerivative`, against the analytic linear
//! design model (`linear_design_model`, a closed form in the parameters) and the closed-form
//! gravity feed-forward; the tuning on it; and the refusals of the command line.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Command;

use heli_design::nelder_mead::{self, Options};
use heli_design::plant_fmu::{Interface, linearise_fmu, nominal_parameters, structure_deviations};
use heli_design::tuning::{TuningProblem, initial_guess};
use heli_models::cases::StartValue;
use heli_models::params::HeliParams;
use heli_models::plant::linear_model::{LinearModel, linear_design_model};

fn dist(name: &str) -> PathBuf {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../dist")
        .join(name);
    assert!(
        path.is_file(),
        "{} is missing: run `cargo xtask dist` first (or `cargo xtask test`)",
        path.display()
    );
    path
}

fn max_deviation(m: &LinearModel, reference: &LinearModel) -> f64 {
    (m.a - reference.a)
        .amax()
        .max((m.b - reference.b).amax())
        .max((m.c - reference.c).amax())
}

fn reals(values: &[(&str, f64)]) -> Vec<(String, StartValue)> {
    values
        .iter()
        .map(|(n, v)| (n.to_string(), StartValue::Real(*v)))
        .collect()
}

#[test]
fn packaged_plant_linearises_to_the_analytic_model() {
    let l = linearise_fmu(&dist("heli_plant.fmu"), &[]).unwrap();
    assert_eq!(l.states, ["pitch", "yaw", "pitch_rate", "yaw_rate"]);
    assert_eq!(l.x0, [0.0; 4]);
    assert!(l.d.iter().all(|v| *v == 0.0), "D = {}", l.d);
    let (model, order) = l.design_model().unwrap();
    assert_eq!(order, [0, 1, 2, 3]);
    let p = HeliParams::PAPER;
    let analytic = linear_design_model(&p);
    assert!(max_deviation(&model, &analytic) < 1e-9);
    // More than 1e-9: at rest the FMU's Jacobian evaluates the same floating-point operations
    // as the closed form (J_p + m l^2, then each ratio), so every entry is the same f64. The
    // tuning depends on the last bits; this is why its gains are the same (next test).
    assert_eq!(model, analytic);
    // The input equilibrium at rest is the gravity feed-forward u_ff(0).
    let ff = p.gravity_feedforward(0.0);
    assert!((l.u0[0] - ff[0]).abs() < 1e-9 && (l.u0[1] - ff[1]).abs() < 1e-9);
    // The controller nominal parameters that reproduce it are the paper's.
    let (nominal, tau_y) = nominal_parameters(&model, l.u0, &p).unwrap();
    for (x, y) in nominal.to_array().iter().zip(p.to_array()) {
        assert!((x - y).abs() <= 1e-12 * y.abs(), "{x} vs {y}");
    }
    assert!(tau_y.abs() < 1e-12);
}

#[test]
fn a_short_tuning_on_the_fmu_gives_the_analytic_gains() {
    // About 600 evaluations of one Nelder-Mead run from the documented initial guess, on the FMU's
    // linearisation and on the analytic model: the same gains, bit for bit.
    let (model, _) = linearise_fmu(&dist("heli_plant.fmu"), &[])
        .unwrap()
        .design_model()
        .unwrap();
    let run = |problem: &TuningProblem| {
        let x0 = initial_guess(problem).unwrap().to_vector();
        let opts = Options {
            max_evaluations: 600,
            ..Options::fminsearch(x0.len())
        };
        let mut e = problem.evaluator();
        nelder_mead::minimise_bounded(|v, b| e.value(v, b), &x0, &opts)
    };
    let from_fmu = run(&TuningProblem::of_model(model));
    let analytic = run(&TuningProblem::new(&HeliParams::PAPER));
    // The run used its budget (fminsearch may finish the iteration that crosses it).
    assert!(from_fmu.evaluations >= 600, "{}", from_fmu.evaluations);
    assert_eq!(from_fmu.evaluations, analytic.evaluations);
    assert_eq!(from_fmu.x, analytic.x);
    assert_eq!(from_fmu.value, analytic.value);
}

#[test]
fn it_is_the_fmu_that_is_linearised() {
    // Other parameters, set through fmi2SetReal before initialization: the linearisation is
    // the analytic model of those, its equilibrium their feed-forward.
    let plant = HeliParams {
        k_pp: 0.23,
        k_py: 0.012,
        k_yp: -0.02,
        k_yy: 0.085,
        b_p: 0.65,
        b_y: 0.35,
        j_p: 0.05,
        j_y: 0.035,
        m: 1.2,
        l: 0.2,
        g: 9.7,
    };
    let start: Vec<(&str, f64)> = HeliParams::NAMES
        .iter()
        .copied()
        .zip(plant.to_array())
        .collect();
    let l = linearise_fmu(&dist("heli_plant.fmu"), &reals(&start)).unwrap();
    let (model, _) = l.design_model().unwrap();
    let analytic = linear_design_model(&plant);
    assert!(max_deviation(&model, &analytic) < 1e-9);
    let ff = plant.gravity_feedforward(0.0);
    assert!((l.u0[0] - ff[0]).abs() < 1e-9 && (l.u0[1] - ff[1]).abs() < 1e-9);
    // The controller's nominal parameters (J_p, J_y, m, l of the paper) that reproduce it:
    // their design model and their feed-forward are the plant's.
    let (nominal, _) = nominal_parameters(&model, l.u0, &HeliParams::PAPER).unwrap();
    assert_eq!(nominal.j_p, HeliParams::PAPER.j_p);
    assert!(max_deviation(&linear_design_model(&nominal), &analytic) < 1e-12);
    let nff = nominal.gravity_feedforward(0.0);
    assert!((nff[0] - ff[0]).abs() < 1e-9 && (nff[1] - ff[1]).abs() < 1e-9);

    // The linear model of the FMU (no gravity): equilibrium 0 V, the same matrices.
    let mut linear = reals(&start);
    linear.push(("linear".into(), StartValue::Boolean(true)));
    let l = linearise_fmu(&dist("heli_plant.fmu"), &linear).unwrap();
    assert_eq!(l.u0, [0.0, 0.0]);
    assert!(max_deviation(&l.design_model().unwrap().0, &analytic) < 1e-9);

    // At another initial pitch the equilibrium is the feed-forward there, and gravity couples
    // pitch into the pitch acceleration: no nominal parameters reproduce that.
    let theta = 0.3;
    let mut tilted = reals(&start);
    tilted.push(("pitch_start".into(), StartValue::Real(theta)));
    let l = linearise_fmu(&dist("heli_plant.fmu"), &tilted).unwrap();
    assert_eq!(l.x0, [theta, 0.0, 0.0, 0.0]);
    let ff = plant.gravity_feedforward(theta);
    assert!((l.u0[0] - ff[0]).abs() < 1e-9 && (l.u0[1] - ff[1]).abs() < 1e-9);
    let (model, _) = l.design_model().unwrap();
    // d(pitch_acc)/d(pitch) = m g l sin(theta) / J_Tp at rest.
    let expected = plant.m * plant.g * plant.l * theta.sin() / plant.j_tp();
    assert!((model.a[(2, 0)] - expected).abs() < 1e-9);
    assert!(
        structure_deviations(&model)
            .iter()
            .any(|(n, _)| n == "A[3,1]")
    );
    let e = nominal_parameters(&model, l.u0, &HeliParams::PAPER).unwrap_err();
    assert!(e.contains("A[3,1]"), "{e}");
}

/// Runs `heli_design ARGS`: (exit code, stderr, stdout).
fn heli_design_out(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_heli_design"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
    )
}

/// Runs `heli_design ARGS`: (exit code, stderr).
fn heli_design(args: &[&str]) -> (Option<i32>, String) {
    let (code, stderr, _) = heli_design_out(args);
    (code, stderr)
}

/// A copy of the plant FMU whose model description is edited by `edit`.
fn forged_plant(dir: &Path, edit: impl Fn(&str) -> String) -> PathBuf {
    let source = std::fs::File::open(dist("heli_plant.fmu")).unwrap();
    let mut archive = zip::ZipArchive::new(source).unwrap();
    let path = dir.join("forged.fmu");
    let mut out = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).unwrap();
        let name = entry.name().unwrap().to_string();
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).unwrap();
        if name == "modelDescription.xml" {
            bytes = edit(std::str::from_utf8(&bytes).unwrap()).into_bytes();
        }
        if entry.is_dir() {
            out.add_directory(name, zip::write::SimpleFileOptions::default())
                .unwrap();
        } else {
            out.start_file(name, zip::write::SimpleFileOptions::default())
                .unwrap();
            out.write_all(&bytes).unwrap();
        }
    }
    out.finish().unwrap();
    path
}

#[test]
fn a_co_simulation_only_plant_is_linearised_through_co_simulation() {
    // The plant's description without <ModelExchange>: the same linearisation through a
    // Co-Simulation instance.
    let dir = tempfile::tempdir().unwrap();
    let cs_only = forged_plant(dir.path(), |xml| {
        let start = xml.find("<ModelExchange").unwrap();
        let end = start + xml[start..].find("/>").unwrap() + 2;
        format!("{}{}", &xml[..start], &xml[end..])
    });
    let l = linearise_fmu(&cs_only, &[]).unwrap();
    assert_eq!(l.interface, Interface::CoSimulation);
    let (model, _) = l.design_model().unwrap();
    assert!(max_deviation(&model, &linear_design_model(&HeliParams::PAPER)) < 1e-9);
}

#[test]
fn bad_plants_are_refused_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.fmu");
    let text = dir.path().join("text.fmu");
    std::fs::write(&text, "not a zip archive").unwrap();
    let no_derivatives = forged_plant(dir.path(), |xml| {
        xml.replace(
            "providesDirectionalDerivative=\"true\"",
            "providesDirectionalDerivative=\"false\"",
        )
    });
    let controller = dist("heli_controller.fmu");
    let cases: [(&Path, &str); 4] = [
        (&missing, "no such file"),
        (&text, "is not an FMI 2.0 FMU"),
        (&no_derivatives, "provides no directional derivatives"),
        (&controller, "the plant needs a Real input named \"V_p\""),
    ];
    for (path, message) in cases {
        let (code, stderr) = heli_design(&["--plant", path.to_str().unwrap(), "--restarts", "0"]);
        assert_eq!(code, Some(1), "{}: {stderr}", path.display());
        assert!(
            stderr.starts_with("heli_design: error: ") && stderr.contains(message),
            "{}: {stderr}",
            path.display()
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    // --plant-start reaches the FMU: at pitch 0.3 rad the linearisation has the gravity term
    // (printed), so no parameter set can be written (refused before any tuning).
    let plant = dist("heli_plant.fmu");
    let set = dir.path().join("set.json");
    let (code, stderr, stdout) = heli_design_out(&[
        "--plant",
        plant.to_str().unwrap(),
        "--plant-start",
        "pitch_start=0.3",
        "--write-set",
        set.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stdout.contains("initial values [0.3, 0, 0, 0]"), "{stdout}");
    // m g l sin(0.3) / J_Tp of the paper's parameters = 8.698 1/s2.
    assert!(stdout.contains("A[3,1] = 8.69"), "{stdout}");
    assert!(
        stderr.contains("no controller nominal parameters reproduce"),
        "{stderr}"
    );
    assert!(!set.exists());
    let (code, stderr) = heli_design(&[
        "--plant",
        plant.to_str().unwrap(),
        "--plant-start",
        "nope=1",
    ]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("the FMU has no variable \"nope\""),
        "{stderr}"
    );
    // --plant belongs to the robustness objective; --write (the FMU's defaults) does not go
    // with it (the gains belong with their nominal parameters: --write-set).
    let plant = dist("heli_plant.fmu");
    let plant = plant.to_str().unwrap();
    for args in [
        vec!["--objective", "claims", "--plant", plant],
        vec!["--plant", plant, "--write", "/dev/null"],
    ] {
        let (code, stderr) = heli_design(&args);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
    }
}

#[test]
fn the_parameter_set_makes_the_controller_model_the_plant_fmu() {
    // The whole command on a plant with other torque constants and damping (one fminsearch
    // run, about 2 s): the written set holds the 24 gains and the eleven nominal parameters,
    // whose linear design model and feed-forward are the analytic ones of that plant (J_p,
    // J_y, m, l equal the paper's, so the nominal parameters are the plant's own).
    let plant = HeliParams {
        k_pp: 0.21,
        k_py: 0.005,
        k_yp: 0.025,
        k_yy: 0.08,
        b_p: 0.7,
        b_y: 0.3,
        ..HeliParams::PAPER
    };
    let dir = tempfile::tempdir().unwrap();
    let set = dir.path().join("set.json");
    let fmu = dist("heli_plant.fmu");
    let mut args = vec![
        "--plant".to_string(),
        fmu.to_str().unwrap().to_string(),
        "--restarts".into(),
        "0".into(),
        "--write-set".into(),
        set.to_str().unwrap().to_string(),
    ];
    for (name, v) in HeliParams::NAMES.iter().zip(plant.to_array()) {
        args.push("--plant-start".into());
        args.push(format!("{name}={v}"));
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, stderr) = heli_design(&args);
    assert_eq!(code, Some(0), "{stderr}");
    let values: std::collections::BTreeMap<String, f64> =
        heli_design::store::read_parameter_set(&set)
            .unwrap()
            .into_iter()
            .collect();
    assert_eq!(values.len(), 24 + 11);
    assert!(heli_models::controller::PiSfbGains::from_named(&values).is_some());
    let nominal = HeliParams::from_array(HeliParams::NAMES.map(|n| values[n]));
    for (x, y) in nominal.to_array().iter().zip(plant.to_array()) {
        assert!((x - y).abs() <= 1e-12 * y.abs(), "{x} vs {y}");
    }
    let analytic = linear_design_model(&plant);
    assert!(max_deviation(&linear_design_model(&nominal), &analytic) < 1e-12);
    let (ff, nff) = (
        plant.gravity_feedforward(0.0),
        nominal.gravity_feedforward(0.0),
    );
    assert!((ff[0] - nff[0]).abs() < 1e-9 && (ff[1] - nff[1]).abs() < 1e-9);
}
