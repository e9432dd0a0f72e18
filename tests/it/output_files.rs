//! The promises about output files, attacked from outside: two runs writing into one folder
//! at once, planted symbolic links, temporaries left by killed runs, an output path that is
//! an input, an output directory that is a file, and a build folder that holds an earlier
//! build.

use crate::support::spec_fixtures;

use ridegen::codegen::{SEAL_MARKER, Seal, seal_of};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, SystemTime};

fn ridegen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ridegen"))
        .args(args)
        .output()
        .unwrap()
}

fn ridegen_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ridegen"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Every file under `dir` (relative path), sorted.
fn tree(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(folder) = stack.pop() {
        for entry in std::fs::read_dir(&folder).unwrap().flatten() {
            let p = entry.path();
            if p.symlink_metadata().unwrap().is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().to_string_lossy().into_owned());
            }
        }
    }
    out.sort();
    out
}

const QUARTER_CAR: &str = "specs/quarter_car.toml";

#[test]
fn two_generate_runs_into_one_folder_both_succeed() {
    let root = tempfile::tempdir().unwrap();
    // Fresh folders (every file is new, so both runs write every file through temporaries)
    // and one folder that holds an earlier generation of another model (obsolete-file scans).
    let shared = root.path().join("shared");
    let other = ridegen(&[
        "generate",
        "specs/half_car_pitch.toml",
        "--out",
        path(&shared),
        "--no-controllers",
    ]);
    assert!(other.status.success(), "{}", stderr(&other));
    let reference = root.path().join("reference");
    let alone = ridegen(&["generate", QUARTER_CAR, "--out", path(&reference)]);
    assert!(alone.status.success(), "{}", stderr(&alone));
    for pair in 0..20 {
        let out = if pair % 5 == 4 {
            shared.clone()
        } else {
            root.path().join(format!("pair{pair}"))
        };
        let spawn = || {
            Command::new(env!("CARGO_BIN_EXE_ridegen"))
                .args(["generate", QUARTER_CAR, "--out", path(&out)])
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (a, b) = (spawn(), spawn());
        for run in [a.wait_with_output().unwrap(), b.wait_with_output().unwrap()] {
            assert!(run.status.success(), "pair {pair}: {}", stderr(&run));
        }
        // Exactly the files of one run (no temporary left, nothing half-written, every seal
        // intact); the banners name the output folder, and so the seals differ.
        for file in tree(&reference) {
            let text = std::fs::read_to_string(out.join(&file)).unwrap();
            let expected = std::fs::read_to_string(reference.join(&file)).unwrap();
            assert_eq!(seal_of(&text), Seal::Intact, "pair {pair}: {file}");
            let unsealed = |t: &str| -> Vec<String> {
                t.lines()
                    .filter(|l| !l.contains(SEAL_MARKER))
                    .map(String::from)
                    .collect()
            };
            assert!(
                unsealed(&text.replace(path(&out), path(&reference))) == unsealed(&expected),
                "pair {pair}: {file} differs from a lone run's"
            );
        }
        let leftovers: Vec<String> = tree(&out)
            .into_iter()
            .filter(|f| f.contains(".ridegen-"))
            .collect();
        assert!(leftovers.is_empty(), "pair {pair}: {leftovers:?}");
    }
    let check = ridegen(&["generate", QUARTER_CAR, "--out", path(&shared), "--check"]);
    assert!(check.status.success(), "{}", stderr(&check));
}

/// The temporary names of earlier versions (`.NAME.ridegen-PID.tmp`) for the next PIDs,
/// planted as symbolic links to a file outside the output folder, are neither followed nor
/// removed; the generated files replace nothing outside it.
#[test]
fn planted_symlinks_at_temporary_names_are_not_followed() {
    let root = tempfile::tempdir().unwrap();
    let victim = root.path().join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    let out = root.path().join("out");
    let files = [
        "c/quarter_car.h",
        "c/quarter_car.c",
        "rust/quarter_car.rs",
        "matlab/quarter_car_default_params.m",
        "matlab/quarter_car_state_space.m",
        "matlab/quarter_car_output_matrices.m",
        "matlab/quarter_car_dynamics.m",
        "matlab/quarter_car_model_init.m",
    ];
    let first_pid = std::process::id();
    let mut planted = Vec::new();
    for file in files {
        let file = Path::new(file);
        let folder = out.join(file.parent().unwrap());
        std::fs::create_dir_all(&folder).unwrap();
        let name = file.file_name().unwrap().to_str().unwrap();
        for pid in first_pid..first_pid + 400 {
            let link = folder.join(format!(".{name}.ridegen-{pid}.tmp"));
            std::os::unix::fs::symlink(&victim, &link).unwrap();
            planted.push(link);
        }
    }
    // A generated file itself planted as a link to a file with a banner: replaced by the new
    // file, the target left alone.
    let banner_victim = root.path().join("banner.h");
    std::fs::write(
        &banner_victim,
        "/* @generated by ridegen from x (model quarter_car). */\n",
    )
    .unwrap();
    std::fs::remove_file(out.join("c/quarter_car.h")).ok();
    std::os::unix::fs::symlink(&banner_victim, out.join("c/quarter_car.h")).unwrap();

    let run = ridegen(&["generate", QUARTER_CAR, "--out", path(&out)]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    assert!(
        std::fs::read_to_string(&banner_victim)
            .unwrap()
            .starts_with("/* @generated by ridegen from x (model quarter_car). */")
    );
    assert!(
        !out.join("c/quarter_car.h")
            .symlink_metadata()
            .unwrap()
            .file_type()
            .is_symlink()
    );
    for link in &planted {
        assert!(
            link.symlink_metadata().is_ok(),
            "{} removed",
            link.display()
        );
    }
}

/// Sets the modification time of `path` to `age` ago.
fn age(path: &Path, age: Duration) {
    let file = std::fs::File::options().write(true).open(path).unwrap();
    file.set_modified(SystemTime::now() - age).unwrap();
}

#[test]
fn stale_temporaries_of_killed_runs_are_removed_and_nothing_else() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("out");
    let first = ridegen(&["generate", QUARTER_CAR, "--out", path(&out)]);
    assert!(first.status.success(), "{}", stderr(&first));
    let c = out.join("c");
    let make = |name: &str, old: bool| -> PathBuf {
        let p = c.join(name);
        std::fs::write(
            &p,
            "/* @generated by ridegen from x (model quarter_car). */\n",
        )
        .unwrap();
        if old {
            age(&p, Duration::from_secs(3600));
        }
        p
    };
    // What a killed run leaves: the old PID scheme and the random one.
    let dead_old_scheme = make(".quarter_car.h.ridegen-999999.tmp", true);
    let dead = make(".quarter_car.c.ridegen-Zq81kLpW0a.tmp", true);
    // A live run's temporary (locked by this process), one just created (not locked yet),
    // a symbolic link with a temporary's name, a hidden file of the user's.
    let live = make(".quarter_car.h.ridegen-Live000000.tmp", true);
    let live_lock = std::fs::File::open(&live).unwrap();
    live_lock.lock().unwrap();
    let fresh = make(".quarter_car.c.ridegen-Fresh00000.tmp", false);
    let victim = root.path().join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    let link = c.join(".quarter_car.h.ridegen-Link000000.tmp");
    std::os::unix::fs::symlink(&victim, &link).unwrap();
    let users = make(".notes.tmp", true);
    // A killed run's probe of the output directory, which no file is written into.
    let dead_probe = out.join(".probe.ridegen-Dead000000.tmp");
    std::fs::write(&dead_probe, "").unwrap();
    age(&dead_probe, Duration::from_secs(3600));

    // The next write into the folder (a changed file, so that it is rewritten).
    std::fs::write(
        c.join("quarter_car.h"),
        "/* @generated by ridegen from x (model quarter_car). */\n",
    )
    .unwrap();
    let again = ridegen(&["generate", QUARTER_CAR, "--out", path(&out)]);
    assert!(again.status.success(), "{}", stderr(&again));
    assert!(!dead_old_scheme.exists() && !dead.exists() && !dead_probe.exists());
    for kept in [&live, &fresh, &users] {
        assert!(kept.exists(), "{} removed", kept.display());
    }
    assert!(link.symlink_metadata().is_ok());
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    drop(live_lock);

    // A run killed at a random moment, then a normal one: no temporary survives the latter
    // for longer than the grace time.
    for delay_ms in [5, 20, 60] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_ridegen"))
            .args(["generate", QUARTER_CAR, "--out", path(&out)])
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay_ms));
        let _ = child.kill();
        let _ = child.wait();
    }
    for file in tree(&out).iter().filter(|f| f.contains(".ridegen-")) {
        if !file.contains("Live000000") && !file.contains("Fresh00000") && !file.contains("Link") {
            age(&out.join(file), Duration::from_secs(3600));
        }
    }
    std::fs::write(
        c.join("quarter_car.c"),
        "/* @generated by ridegen from x (model quarter_car). */\n",
    )
    .unwrap();
    let after = ridegen(&["generate", QUARTER_CAR, "--out", path(&out)]);
    assert!(after.status.success(), "{}", stderr(&after));
    let leftovers: Vec<String> = tree(&out)
        .into_iter()
        .filter(|f| f.contains(".ridegen-") && !f.contains("Fresh00000") && !f.contains("Link"))
        .collect();
    // The live one was unlocked when this test dropped its lock: gone as well.
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn no_output_replaces_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("car.toml");
    std::fs::copy(QUARTER_CAR, &spec).unwrap();
    let original = std::fs::read(&spec).unwrap();
    let link = dir.path().join("link.toml");
    std::os::unix::fs::symlink(&spec, &link).unwrap();
    let hard = dir.path().join("hard.toml");
    std::fs::hard_link(&spec, &hard).unwrap();
    for args in [
        vec!["derive", "car.toml", "--json", "car.toml"],
        vec!["derive", "car.toml", "--latex", "./car.toml", "-q"],
        vec!["derive", "car.toml", "--markdown", "link.toml", "-q"],
        vec!["derive", "link.toml", "--json", "hard.toml", "-q"],
        vec!["synth", "car.toml", "--json", "car.toml"],
        vec!["simulate", "car.toml", "--json", "car.toml"],
        vec![
            "audit",
            "car.toml",
            "--against",
            "car.toml",
            "--json",
            "hard.toml",
        ],
    ] {
        let run = ridegen_in(dir.path(), &args);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {}", stderr(&run));
        assert!(
            stderr(&run).contains("refusing to write over"),
            "{args:?}: {}",
            stderr(&run)
        );
        assert_eq!(std::fs::read(&spec).unwrap(), original, "{args:?}");
    }
    // The spec inside an output directory, at the path of an output file.
    let out = dir.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    let inside = out.join("model.json");
    std::fs::copy(QUARTER_CAR, &inside).unwrap();
    let run = ridegen_in(dir.path(), &["build", "out/model.json", "--out", "out"]);
    assert_eq!(run.status.code(), Some(2), "{}", stderr(&run));
    assert!(
        stderr(&run).contains("refusing to write over"),
        "{}",
        stderr(&run)
    );
    assert_eq!(std::fs::read(&inside).unwrap(), original);
}

#[test]
fn an_output_directory_that_is_a_file_is_an_input_error() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("file");
    std::fs::write(&file, "x").unwrap();
    let below = file.join("below");
    for out in [&file, &below] {
        for command in [
            vec!["generate", QUARTER_CAR, "--out", path(out)],
            vec!["build", QUARTER_CAR, "--out", path(out)],
            vec!["simulate", QUARTER_CAR, "--out", path(out)],
        ] {
            let run = ridegen(&command);
            assert_eq!(run.status.code(), Some(2), "{command:?}: {}", stderr(&run));
            assert!(stderr(&run).contains("not a directory"), "{}", stderr(&run));
            // Refused before any work: nothing derived, simulated or printed.
            assert!(
                run.stdout.is_empty(),
                "{command:?}: printed before refusing"
            );
            assert!(!stderr(&run).contains("[1/6]"), "{}", stderr(&run));
        }
        // Output files too: one below a file, one that is a directory.
        for command in [
            vec!["simulate", QUARTER_CAR, "--json", path(&below)],
            vec!["derive", QUARTER_CAR, "--json", path(dir.path())],
            vec!["synth", QUARTER_CAR, "--json", path(&below)],
        ] {
            let run = ridegen(&command);
            assert_eq!(run.status.code(), Some(2), "{command:?}: {}", stderr(&run));
            assert!(
                run.stdout.is_empty(),
                "{command:?}: printed before refusing"
            );
        }
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
}

/// Every output path of every subcommand: a file in a folder that does not exist, a file
/// that is a directory, and (Linux) a folder that refuses to be written into (sysfs refuses
/// root too) are the user's errors, exit 2 before any work, naming the path as given (never
/// a temporary's) and what was expected. Output directories are created, so only a refusing
/// folder is an error for them.
#[test]
fn every_output_path_argument_is_checked_as_the_users_path() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nodir").join("x.out");
    let a_directory = dir.path().to_path_buf();
    let mut cases: Vec<(Vec<String>, String)> = Vec::new();
    let file_options: [(&[&str], &str); 8] = [
        (&["derive", QUARTER_CAR], "--json"),
        (&["derive", QUARTER_CAR], "--latex"),
        (&["derive", QUARTER_CAR], "--markdown"),
        (&["audit", "specs/full_car_8dof_seat.toml"], "--json"),
        (&["synth", QUARTER_CAR], "--json"),
        (&["synth", QUARTER_CAR, "--sweep"], "--json"),
        (&["simulate", QUARTER_CAR], "--json"),
        (&["schema"], "--out"),
    ];
    let refusing = Path::new("/sys/ridegen-test.out");
    for (command, option) in file_options {
        let with = |target: &Path| -> Vec<String> {
            let mut args: Vec<String> = command.iter().map(|a| a.to_string()).collect();
            args.extend([option.to_string(), path(target).to_string()]);
            args
        };
        cases.push((
            with(&missing),
            format!(
                "error: {}: the folder `{}` does not exist; expected a file in an existing folder",
                missing.display(),
                missing.parent().unwrap().display()
            ),
        ));
        cases.push((
            with(&a_directory),
            format!(
                "error: {}: is a directory; expected a file path",
                a_directory.display()
            ),
        ));
        if cfg!(target_os = "linux") {
            cases.push((
                with(refusing),
                "error: /sys/ridegen-test.out: cannot write into `/sys` (Permission denied (os \
                 error 13)); expected a folder you can write to"
                    .to_string(),
            ));
        }
    }
    if cfg!(target_os = "linux") {
        let refusing_dir = Path::new("/sys/ridegen-test/out");
        for command in ["generate", "fmu", "simulate", "build"] {
            cases.push((
                [command, QUARTER_CAR, "--out", path(refusing_dir)]
                    .map(String::from)
                    .to_vec(),
                "error: /sys/ridegen-test/out: cannot write into `/sys` (".to_string(),
            ));
        }
    }
    for (args, message) in &cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let run = ridegen(&args);
        let err = stderr(&run);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.starts_with(message.as_str()), "{args:?}: {err}");
        assert!(
            !err.contains(".ridegen-"),
            "{args:?} names a temporary: {err}"
        );
        assert!(run.stdout.is_empty(), "{args:?}: printed before refusing");
    }
    assert!(!missing.parent().unwrap().exists());
    // `generate --check` writes nothing: a folder it may not write into is compared all the
    // same (here: every file missing, exit 1).
    if cfg!(target_os = "linux") {
        let run = ridegen(&[
            "generate",
            QUARTER_CAR,
            "--out",
            "/sys/ridegen-test/out",
            "--check",
        ]);
        assert_eq!(run.status.code(), Some(1), "{}", stderr(&run));
        assert!(
            stderr(&run).contains("is not up to date"),
            "{}",
            stderr(&run)
        );
    }
}

/// The quarter car with the synthesis settings `build` needs, named `name`.
fn buildable_quarter_car(name: &str, reference: Option<&str>) -> String {
    let mut text = spec_fixtures::quarter_car_without_synthesis()
        .replace("name = \"quarter_car\"", &format!("name = \"{name}\""));
    if let Some(reference) = reference {
        text = text.replacen(
            &format!("name = \"{name}\""),
            &format!("name = \"{name}\"\nreference = \"{reference}\""),
            1,
        );
    }
    text.push_str(
        "\n[synthesis]\ncontrol_weights = { f = 1e-3 }\n\
         sensor_noise = { susp_defl = 1e-3, body_vel = 1e-3 }\n",
    );
    text
}

fn manifest(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("ridegen-build.json")).unwrap()).unwrap()
}

fn listed(manifest: &serde_json::Value, key: &str) -> Vec<String> {
    manifest[key]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn a_build_folder_holds_exactly_the_last_complete_build() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let spec = dir.path().join("car.toml");
    std::fs::write(&spec, buildable_quarter_car("quarter_car", None)).unwrap();
    let first = ridegen(&["build", path(&spec), "--out", path(&out)]);
    assert!(first.status.success(), "{}", stderr(&first));
    let first_manifest = manifest(&out);
    assert_eq!(first_manifest["status"], "complete");
    let mut first_files = listed(&first_manifest, "files");
    first_files.extend(["ridegen-build.json".into(), ".ridegen-build.lock".into()]);
    first_files.sort();
    assert_eq!(tree(&out), first_files, "the manifest lists every file");
    assert!(first_files.contains(&"synth_paper.json".to_string()));
    let user_file = out.join("notes.txt");
    std::fs::write(&user_file, "mine").unwrap();

    // The model renamed: the earlier code files are no longer produced.
    std::fs::write(&spec, buildable_quarter_car("corner", None)).unwrap();
    let second = ridegen(&["build", path(&spec), "--out", path(&out)]);
    assert!(second.status.success(), "{}", stderr(&second));
    let second_manifest = manifest(&out);
    let mut second_files = listed(&second_manifest, "files");
    second_files
        .extend(["ridegen-build.json", ".ridegen-build.lock", "notes.txt"].map(String::from));
    second_files.sort();
    assert_eq!(tree(&out), second_files);
    assert!(!out.join("code/c/quarter_car.h").exists());
    assert!(listed(&second_manifest, "stale").is_empty());

    // A build that fails after it started writing removes nothing and says what is stale.
    std::fs::write(&spec, buildable_quarter_car("third", Some("missing.toml"))).unwrap();
    let third = ridegen(&["build", path(&spec), "--out", path(&out)]);
    assert_eq!(third.status.code(), Some(2), "{}", stderr(&third));
    let third_manifest = manifest(&out);
    assert_eq!(third_manifest["status"], "failed");
    // The manifest records the error as the user read it.
    let error = third_manifest["error"].as_str().unwrap();
    assert!(
        error.starts_with("error: ") && error.contains("missing.toml"),
        "{error}"
    );
    assert!(
        stderr(&third).ends_with(&format!("\n{error}\n")),
        "{}",
        stderr(&third)
    );
    let stale = listed(&third_manifest, "stale");
    assert!(stale.contains(&"code/c/corner.h".to_string()), "{stale:?}");
    assert!(out.join("code/c/corner.h").exists());
    assert_eq!(std::fs::read_to_string(&user_file).unwrap(), "mine");

    // The next complete build removes them.
    std::fs::write(&spec, buildable_quarter_car("quarter_car", None)).unwrap();
    let fourth = ridegen(&["build", path(&spec), "--out", path(&out)]);
    assert!(fourth.status.success(), "{}", stderr(&fourth));
    assert!(!out.join("code/c/corner.h").exists());
    assert_eq!(tree(&out), {
        let mut f = first_files.clone();
        f.push("notes.txt".into());
        f.sort();
        f
    });
}

/// Two builds into one folder at the same time take turns on the folder's lock: both
/// succeed, and the manifest describes one complete build, listing every file there (the
/// second build, of a renamed model, removed the first one's code).
#[test]
fn concurrent_builds_into_one_folder_take_turns() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for pair in 0..3 {
        let specs: Vec<PathBuf> = ["corner", "quarter_car"]
            .iter()
            .map(|name| {
                let spec = dir.path().join(format!("{name}.toml"));
                std::fs::write(&spec, buildable_quarter_car(name, None)).unwrap();
                spec
            })
            .collect();
        let runs: Vec<_> = specs
            .iter()
            .map(|spec| {
                Command::new(env!("CARGO_BIN_EXE_ridegen"))
                    .args(["build", path(spec), "--out", path(&out)])
                    .stdout(std::process::Stdio::null())
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        for run in runs {
            let run = run.wait_with_output().unwrap();
            assert!(run.status.success(), "pair {pair}: {}", stderr(&run));
        }
        let manifest = manifest(&out);
        assert_eq!(manifest["status"], "complete", "pair {pair}");
        assert!(listed(&manifest, "stale").is_empty(), "pair {pair}");
        let mut files = listed(&manifest, "files");
        files.extend(["ridegen-build.json", ".ridegen-build.lock"].map(String::from));
        files.sort();
        assert_eq!(
            tree(&out),
            files,
            "pair {pair}: the folder holds exactly one build"
        );
    }
}
