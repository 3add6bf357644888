//! The system packages a task needs beyond cargo: found, installed (as root, with apt-get,
//! saying so), or named in a clear error with the command that installs them.

use std::path::Path;
use std::process::Command;

use anyhow::{Result, bail};

use crate::tasks::run;

/// A system dependency of some task.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Need {
    /// libclang, for bindgen in fmi-sys (the importer of the Rust tests, the sweep, benches).
    Libclang,
    /// valgrind, for the memory check of the FMUs.
    Valgrind,
    /// Python's venv module with ensurepip, for the project's .venv.
    PythonVenv,
    /// oneTBB's runtime, which Ecos (the ecospy package) links against.
    Libtbb,
}

impl Need {
    /// The Debian package that provides it.
    pub fn package(self) -> &'static str {
        match self {
            Need::Libclang => "libclang-dev",
            Need::Valgrind => "valgrind",
            Need::PythonVenv => "python3-venv",
            Need::Libtbb => "libtbb12",
        }
    }

    fn purpose(self) -> &'static str {
        match self {
            Need::Libclang => {
                "bindgen in the fmi crate (the importer of the Rust tests and the sweep)"
            }
            Need::Valgrind => "the memory check of the FMUs",
            Need::PythonVenv => "the project's Python environment (.venv)",
            Need::Libtbb => "Ecos (ecospy) in the host tests",
        }
    }

    pub fn is_present(self) -> bool {
        match self {
            Need::Libclang => libclang_present(),
            Need::Valgrind => succeeds(Command::new("valgrind").arg("--version")),
            Need::PythonVenv => succeeds(
                Command::new(crate::python_env::base_python())
                    .args(["-c", "import venv, ensurepip"]),
            ),
            Need::Libtbb => LIB_DIRS
                .iter()
                .any(|dir| has_file(Path::new(dir), |n| n.starts_with("libtbb.so.12"))),
        }
    }
}

fn succeeds(cmd: &mut Command) -> bool {
    cmd.output().is_ok_and(|o| o.status.success())
}

/// Is `name` a libclang that bindgen can load: `libclang.so`, `libclang.so.N` or a versioned
/// `libclang-N.so...`? (`libclang-cpp` is a different library, which bindgen cannot use.)
fn is_libclang(name: &str) -> bool {
    name.starts_with("libclang.so")
        || name.strip_prefix("libclang-").is_some_and(|rest| {
            rest.starts_with(|c: char| c.is_ascii_digit()) && rest.contains(".so")
        })
}

/// The library directories searched for system libraries.
const LIB_DIRS: [&str; 5] = [
    "/usr/lib",
    "/usr/lib64",
    "/usr/local/lib",
    "/usr/lib/x86_64-linux-gnu",
    "/usr/lib/aarch64-linux-gnu",
];

/// Is there a libclang where clang-sys looks for one?
fn libclang_present() -> bool {
    let mut dirs: Vec<std::path::PathBuf> = LIB_DIRS.iter().map(Into::into).collect();
    if let Some(dir) = std::env::var_os("LIBCLANG_PATH") {
        dirs.push(dir.into());
    }
    if let Ok(entries) = std::fs::read_dir("/usr/lib") {
        dirs.extend(
            entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| n.starts_with("llvm-"))
                })
                .map(|p| p.join("lib")),
        );
    }
    dirs.iter().any(|dir| has_file(dir, is_libclang))
}

fn has_file(dir: &Path, wanted: impl Fn(&str) -> bool) -> bool {
    std::fs::read_dir(dir).is_ok_and(|entries| {
        entries
            .filter_map(|e| e.ok())
            .any(|e| e.file_name().to_str().is_some_and(&wanted))
    })
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// What to do about missing packages.
#[derive(Debug, PartialEq, Eq)]
enum Plan {
    /// Install them with apt-get; the note says so.
    Install {
        packages: Vec<&'static str>,
        note: String,
    },
    /// Stop with this message.
    Fail(String),
}

fn plan(missing: &[Need], root: bool, apt: bool) -> Plan {
    let packages: Vec<&str> = missing.iter().map(|n| n.package()).collect();
    let reasons: Vec<String> = missing
        .iter()
        .map(|n| format!("{} ({})", n.package(), n.purpose()))
        .collect();
    if root && apt {
        Plan::Install {
            note: format!(
                "xtask: installing {} with apt-get (needed for: {})",
                packages.join(" "),
                reasons.join(", ")
            ),
            packages,
        }
    } else {
        Plan::Fail(format!(
            "missing system packages: {}.\n  Install them with:\n    sudo apt-get install -y {}",
            reasons.join(", "),
            packages.join(" ")
        ))
    }
}

/// Makes sure every one of `needs` is there: as root on a machine with apt-get, the missing
/// packages are installed (with a note saying so); otherwise the error names them and the
/// command that installs them.
pub fn ensure(needs: &[Need]) -> Result<()> {
    let missing: Vec<Need> = needs.iter().copied().filter(|n| !n.is_present()).collect();
    if missing.is_empty() {
        return Ok(());
    }
    let apt = succeeds(Command::new("apt-get").arg("--version"));
    let packages = match plan(&missing, is_root(), apt) {
        Plan::Fail(message) => bail!("{message}"),
        Plan::Install { packages, note } => {
            eprintln!("{note}");
            packages
        }
    };
    run(
        Command::new("apt-get")
            .args(["update", "-qq"])
            .env("DEBIAN_FRONTEND", "noninteractive"),
        "apt-get update",
    )?;
    run(
        Command::new("apt-get")
            .args(["install", "-y", "-qq", "--no-install-recommends"])
            .args(&packages)
            .env("DEBIAN_FRONTEND", "noninteractive"),
        "apt-get install",
    )?;
    if let Some(n) = missing.iter().find(|n| !n.is_present()) {
        bail!(
            "{} was installed but is still not usable for {}",
            n.package(),
            n.purpose()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn libclang_file_names() {
        for yes in [
            "libclang.so",
            "libclang.so.1",
            "libclang-14.so.1",
            "libclang-18.so",
        ] {
            assert!(is_libclang(yes), "{yes}");
        }
        for no in [
            "libclang-cpp.so.14",
            "libclang-cpp14",
            "libclangBasic.a",
            "libclang.a",
        ] {
            assert!(!is_libclang(no), "{no}");
        }
    }

    #[test]
    fn missing_packages_are_installed_as_root_or_named_with_the_command() {
        let missing = [Need::Libclang, Need::Valgrind, Need::Libtbb];
        match plan(&missing, true, true) {
            Plan::Install { packages, note } => {
                assert_eq!(packages, ["libclang-dev", "valgrind", "libtbb12"]);
                assert!(note.contains("installing libclang-dev valgrind libtbb12 with apt-get"));
                assert!(note.contains("Ecos"));
            }
            other => panic!("{other:?}"),
        }
        for (root, apt) in [(false, true), (true, false)] {
            match plan(&missing, root, apt) {
                Plan::Fail(message) => {
                    assert!(
                        message.contains("sudo apt-get install -y libclang-dev valgrind libtbb12")
                    );
                    assert!(message.contains("bindgen"));
                }
                other => panic!("{other:?}"),
            }
        }
    }
}
