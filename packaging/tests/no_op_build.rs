//! A build with nothing to do compiles nothing, whichever build ran before it: the FMU build of
//! `cargo xtask dist`, the test build of `cargo xtask test` and the build of the task runner
//! itself must not invalidate each other's compiled crates (different feature sets of a shared
//! dependency would make every task rebuild what the previous one built).

use std::path::Path;
use std::process::Command;

fn cargo(args: &[&str]) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .current_dir(root)
        .args(args)
        .output()
        .expect("cargo runs");
    let log = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "cargo {}: {log}", args.join(" "));
    log
}

#[test]
fn no_op_builds_compile_nothing() {
    let builds: [&[&str]; 3] = [
        &[
            "build",
            "--profile",
            "fmu",
            "-p",
            "heli_plant",
            "-p",
            "heli_controller",
        ],
        &["test", "--workspace", "--release", "--no-run"],
        &["build", "--release", "-p", "packaging"],
    ];
    // Once each brings a cold target directory up to date (slow only the first time) ...
    for args in builds {
        cargo(args);
    }
    // ... and then none of them may compile anything again.
    for args in builds {
        let log = cargo(args);
        let compiled: Vec<&str> = log.lines().filter(|l| l.contains("Compiling")).collect();
        assert!(
            compiled.is_empty(),
            "`cargo {}` rebuilt after the others: {compiled:?}",
            args.join(" ")
        );
    }
}
