//! The `ridegen` binary end to end: `derive` and `audit` on the paper's car, their JSON
//! layouts, byte-for-byte determinism, and exit codes on bad input.

use crate::support::spec_fixtures;

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

fn ridegen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ridegen"))
        .args(args)
        .output()
        .expect("ridegen runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

const CAR: &str = "specs/full_car_8dof_seat.toml";

#[test]
fn derive_prints_the_equations_and_writes_every_format() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("car.json");
    let latex = dir.path().join("car.tex");
    let markdown = dir.path().join("car.md");
    let out = ridegen(&[
        "derive",
        CAR,
        "--json",
        json.to_str().unwrap(),
        "--latex",
        latex.to_str().unwrap(),
        "--markdown",
        markdown.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(
        text.contains("[z_seat]  m_seat*der(z_seat, 2) + c_seat*der(z9) + k_seat*z9 = -f_seat"),
        "{text}"
    );
    assert!(text.contains("K[z_s, z_s] = 4*k_s + k_seat"), "{text}");

    let doc = read_json(&json);
    for key in [
        "model",
        "coordinates",
        "controls",
        "disturbances",
        "state",
        "parameters",
        "M",
        "C",
        "K",
        "F",
        "G",
        "G_rate",
        "A",
        "B",
        "E",
        "C_z",
        "D_zu",
        "D_zd",
        "C_y",
        "D_yu",
        "D_yd",
        "equations",
        "equilibrium",
    ] {
        assert!(doc.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(doc["model"], "full_car_8dof_seat");
    assert_eq!(doc["coordinates"][0], "z_s");
    assert_eq!(doc["state"].as_array().unwrap().len(), 16);
    assert_eq!(doc["A"].as_array().unwrap().len(), 16);
    assert_eq!(doc["A"][0].as_array().unwrap().len(), 16);
    assert_eq!(doc["B"][0].as_array().unwrap().len(), 5);
    assert_eq!(doc["E"][0].as_array().unwrap().len(), 4);
    assert_eq!(doc["parameters"]["m_s"], 1400.0);
    assert_eq!(doc["K"][0][0], 4.0 * 25500.0 + 15000.0);
    assert_eq!(doc["equations"].as_array().unwrap().len(), 8);
    // The paper's z1 … z9, in spec order, as the spec writes them (in the engine's order of
    // terms) and in the coordinates and parameters alone.
    let definitions = doc["definitions"].as_object().unwrap();
    let names: Vec<&str> = definitions.keys().map(String::as_str).collect();
    assert_eq!(
        names,
        ["z1", "z2", "z3", "z4", "z5", "z6", "z7", "z8", "z9"]
    );
    assert_eq!(
        doc["definitions"]["z9"]["expanded"],
        "-z_s + z_seat + s1*phi - s2*theta"
    );
    for (name, d) in definitions {
        let expanded = d["expanded"].as_str().unwrap();
        let words = expanded.split(|c: char| !(c.is_alphanumeric() || c == '_'));
        assert!(
            !words.into_iter().any(|w| names.contains(&w)),
            "{name}: {expanded}"
        );
    }
    assert_eq!(doc["equations"][3]["coordinate"], "z_seat");
    assert!(
        doc["equations"][3]["latex"]
            .as_str()
            .unwrap()
            .contains("\\ddot{z}_{seat}")
    );

    let tex = std::fs::read_to_string(&latex).unwrap();
    assert!(tex.starts_with("\\documentclass") && tex.trim_end().ends_with("\\end{document}"));
    let md = std::fs::read_to_string(&markdown).unwrap();
    assert!(md.contains("## Equations of motion") && md.contains("| z_s |"));
}

#[test]
fn the_same_spec_gives_byte_identical_files() {
    let dir = tempfile::tempdir().unwrap();
    let run = |tag: &str| {
        let paths: Vec<String> = ["json", "tex", "md"]
            .iter()
            .map(|e| dir.path().join(format!("{tag}.{e}")).display().to_string())
            .collect();
        let out = ridegen(&[
            "derive",
            CAR,
            "--quiet",
            "--json",
            &paths[0],
            "--latex",
            &paths[1],
            "--markdown",
            &paths[2],
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        paths
            .iter()
            .map(std::fs::read)
            .collect::<Result<Vec<_>, _>>()
            .unwrap()
    };
    assert_eq!(run("first"), run("second"));
}

#[test]
fn audit_shows_where_the_paper_differs() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("audit.json");
    let out = ridegen(&["audit", CAR, "--json", json.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stdout(&out).contains("Summary: 4 match, 0 scaled, 4 differ (of 8)"),
        "{}",
        stdout(&out)
    );
    let doc = read_json(&json);
    let equations = doc["equations"].as_array().unwrap();
    let by_label = |label: &str| {
        equations
            .iter()
            .find(|e| e["label"] == label)
            .unwrap_or_else(|| panic!("{label}"))
    };
    for label in ["(16)", "(17)", "(18)", "(19)"] {
        assert_eq!(by_label(label)["status"], "match", "{label}");
        assert_eq!(by_label(label)["difference"], "0", "{label}");
    }
    // (20): eq. 12 has no seat weight, eq. 20 does.
    assert_eq!(by_label("(20)")["status"], "differs");
    assert_eq!(by_label("(20)")["difference"], "-m_seat*g");
    // (21): eq. 12 writes −m_s z_s g, so gravity enters as −m_s g, not +m_s g.
    assert_eq!(by_label("(21)")["difference"], "-2*m_s*g");
    // (22): the actuator moments are missing on the right-hand side.
    let roll = by_label("(22)")["difference_terms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap().to_string())
        .collect::<Vec<_>>();
    for term in ["-w1*f_RL", "-w1*f_FL", "w2*f_RR", "w2*f_FR", "s1*f_seat"] {
        assert!(roll.contains(&term.to_string()), "{term} in {roll:?}");
    }
    // (23): the sign of the front-right damper term, and the missing actuator moments.
    let pitch = by_label("(23)")["difference_terms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap().to_string())
        .collect::<Vec<_>>();
    assert!(pitch.contains(&"2*c_s*L2*der(z4)".to_string()), "{pitch:?}");
    assert!(pitch.contains(&"L1*f_RL".to_string()), "{pitch:?}");
}

#[test]
fn an_equation_multiplied_through_is_reported_as_scaled() {
    let dir = tempfile::tempdir().unwrap();
    let reference = dir.path().join("scaled.toml");
    std::fs::write(
        &reference,
        r#"
[source]
title = "test"
[[equations]]
label = "(A)"
coordinate = "z_seat"
lhs = "-2*m_seat*der(z_seat, 2) - 2*k_seat*z9 - 2*c_seat*der(z9)"
rhs = "2*f_seat"
"#,
    )
    .unwrap();
    let json = dir.path().join("scaled.json");
    let out = ridegen(&[
        "audit",
        CAR,
        "--against",
        reference.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let doc = read_json(&json);
    assert_eq!(doc["equations"][0]["status"], "scaled");
    assert_eq!(doc["equations"][0]["factor"], "-1/2");
}

/// An equation divided through by a mass, as textbooks print them (`z̈ = (f − k·z − c·ż)/m`),
/// is the derived one up to the factor m: "scaled", with the factor an expression in the
/// parameters; one off by a term is not, whatever the factor.
#[test]
fn an_equation_divided_by_a_parameter_is_reported_as_scaled_with_its_factor() {
    let dir = tempfile::tempdir().unwrap();
    for (rhs, status, factor) in [
        (
            "(-f_seat - k_seat*z9 - c_seat*der(z9)) / m_seat",
            "scaled",
            Some("m_seat"),
        ),
        (
            "-(f_seat + k_seat*z9 + c_seat*der(z9))*k_seat/(2*m_seat)",
            "scaled",
            Some("2*m_seat/k_seat"),
        ),
        // Coefficients not in one ratio (2·f against k·z), and a missing term: different.
        (
            "(-2*f_seat - k_seat*z9 - c_seat*der(z9)) / m_seat",
            "differs",
            None,
        ),
        ("(-f_seat - k_seat*z9) / m_seat", "differs", None),
    ] {
        // The second equation is the derived one times k_seat/(2·m_seat).
        let lhs = if rhs.contains("k_seat/(2*m_seat)") {
            "k_seat/2*der(z_seat, 2)"
        } else {
            "der(z_seat, 2)"
        };
        let reference = dir.path().join("divided.toml");
        std::fs::write(
            &reference,
            format!(
                "[source]\ntitle = \"test\"\n[[equations]]\nlabel = \"(A)\"\n\
                 coordinate = \"z_seat\"\nlhs = \"{lhs}\"\nrhs = \"{rhs}\"\n"
            ),
        )
        .unwrap();
        let json = dir.path().join("divided.json");
        let out = ridegen(&[
            "audit",
            CAR,
            "--against",
            reference.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let doc = read_json(&json);
        assert_eq!(doc["equations"][0]["status"], status, "{rhs}");
        if let Some(factor) = factor {
            assert_eq!(doc["equations"][0]["factor"], factor, "{rhs}");
            let line =
                format!("(A) [z_seat] matches up to a factor: derived = ({factor}) x published");
            assert!(stdout(&out).contains(&line), "{}", stdout(&out));
        }
    }
}

#[test]
fn bad_input_exits_2_with_a_located_message_and_no_panic() {
    let dir = tempfile::tempdir().unwrap();
    let missing = ridegen(&["derive", "no/such/spec.toml"]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(
        stderr(&missing).contains("no/such/spec.toml"),
        "{}",
        stderr(&missing)
    );

    let broken = dir.path().join("broken.toml");
    let text = std::fs::read_to_string(CAR)
        .unwrap()
        .replace("z1 = \"z_s - z_u_RL", "z1 = \"z_s - z_uu_RL");
    std::fs::write(&broken, text).unwrap();
    let out = ridegen(&["derive", broken.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let message = stderr(&out);
    assert!(
        message.starts_with(&format!("error: {}:", broken.display())),
        "{message}"
    );
    assert!(
        message.contains("unknown symbol `z_uu_RL`; did you mean `z_u_RL`?"),
        "{message}"
    );
    assert!(!message.contains("panicked"), "{message}");

    let usage = ridegen(&["derive"]);
    assert_eq!(usage.status.code(), Some(2));
}

#[test]
fn a_failed_run_leaves_the_previous_output_intact() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("model.json");
    std::fs::write(&json, "previous").unwrap();
    let out = ridegen(&[
        "derive",
        "no/such/spec.toml",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(&json).unwrap(), "previous");
}

/// The spec and reference-file paths must name regular files: `/dev/zero` was read whole
/// (1.6 GB before the size check), a FIFO blocked forever. Both now exit 2 at once, located.
#[test]
fn devices_and_fifos_are_refused_without_reading_them() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("spec.toml");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(made.success());
    for path in ["/dev/zero", fifo.to_str().unwrap()] {
        let started = std::time::Instant::now();
        let mut child = Command::new(env!("CARGO_BIN_EXE_ridegen"))
            .args(["derive", path])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // A blocked run is killed after 30 s and fails the test below.
        while child.try_wait().unwrap().is_none() && started.elapsed().as_secs() < 30 {
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let _ = child.kill();
        let out = child.wait_with_output().unwrap();
        let message = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{path}: {message}");
        assert!(
            message.starts_with(&format!("error: {path}:1:1: it is not a regular file")),
            "{message}"
        );
    }
    let audit = ridegen(&["audit", CAR, "--against", "/dev/zero"]);
    assert_eq!(audit.status.code(), Some(2), "{}", stderr(&audit));
    assert!(
        stderr(&audit).contains("not a regular file"),
        "{}",
        stderr(&audit)
    );
}

/// The hostile examples of the issue through the binary: exit 2 with a located message, never
/// 134 (a stack overflow) or 0 with infinite matrices.
#[test]
fn hostile_expressions_exit_2_with_a_location() {
    let dir = tempfile::tempdir().unwrap();
    let quarter = std::fs::read_to_string("specs/quarter_car.toml").unwrap();
    for (from, to) in [
        ("force = \"f\"", "force = \"sqrt(f)\""),
        ("expr = \"der(z_s)\"", "expr = \"1.7e38/f\""),
        (
            "extension = \"d_s\"",
            "extension = \"(z_s + 1)^1000000000\"",
        ),
        ("[simulation]", "[simulation]\ntime_step = 1e-300"),
    ] {
        let text = if quarter.contains(from) {
            quarter.replacen(from, to, 1)
        } else {
            format!("{quarter}\n{to}\n")
        };
        let path = dir.path().join("hostile.toml");
        std::fs::write(&path, &text).unwrap();
        let command = if from == "[simulation]" {
            "simulate"
        } else {
            "derive"
        };
        let out = ridegen(&[command, path.to_str().unwrap()]);
        let message = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{to}: {message}");
        let line =
            text[..text.find(to).unwrap()].matches('\n').count() + 1 + to.matches('\n').count();
        assert!(
            message.starts_with(&format!("error: {}:{line}:", path.display())),
            "{to}: {message}"
        );
    }
}

/// The line and column of the first line of `text` that starts with `prefix`, and the
/// column just after the prefix, as `LINE:COLUMN`.
fn position_after(text: &str, prefix: &str) -> String {
    let (index, _) = text
        .lines()
        .enumerate()
        .find(|(_, l)| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no line starts with {prefix}"));
    let column = if prefix.ends_with(']') {
        1
    } else {
        prefix.chars().count() + 1
    };
    format!("{}:{column}", index + 1)
}

/// A design that fails because of a `[synthesis]` setting points at that setting's line and
/// column: the rate no actuator can give, the table whose weights drop every output, the
/// section that lacks a control's weight.
#[test]
fn synthesis_failures_point_at_the_setting_that_explains_them() {
    let dir = tempfile::tempdir().unwrap();
    let quarter = spec_fixtures::quarter_car_without_synthesis();
    let cases = [
        (
            "[synthesis]\ndecay_rate = 500\n[synthesis.control_weights]\nf = 1e-3\n",
            "decay_rate = ",
            "decay_rate",
        ),
        (
            "[synthesis]\n[synthesis.output_weights]\nbody_acc = 0\nsusp_defl = 0\ntyre_defl = 0\n\
             [synthesis.control_weights]\nf = 1e-3\n",
            "[synthesis.output_weights]",
            "no performance output enters",
        ),
        (
            "[synthesis]  # weights come later\ngain_bound = 1e5\n",
            "[synthesis]",
            "needs a control weight for every control",
        ),
    ];
    for (i, (synthesis, prefix, message)) in cases.iter().enumerate() {
        let text = format!("{quarter}\n{synthesis}");
        let path = dir.path().join(format!("case{i}.toml"));
        std::fs::write(&path, &text).unwrap();
        let path = path.to_str().unwrap();
        let o = ridegen(&["synth", path]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        let at = format!("error: {path}:{}: ", position_after(&text, prefix));
        assert!(err.starts_with(&at), "expected {at}…, got {err}");
        assert!(err.contains(message), "{err}");
    }
}

/// The wheelbase may use definitions in the parameters, substituted within the engine's
/// budgets like every other expression: `e15` of a doubling chain of definitions fits, but
/// `e15 + cos(e15)` grows past 200 000 nodes, a located error instead of a long evaluation.
#[test]
fn the_wheelbase_is_an_expression_within_the_budgets() {
    let dir = tempfile::tempdir().unwrap();
    let quarter = std::fs::read_to_string("specs/quarter_car.toml").unwrap();
    let mut definitions = String::from("[definitions]\ne0 = \"L_wb\"\n");
    for i in 1..=15 {
        definitions.push_str(&format!("e{i} = \"sin(e{}) + cos(e{})\"\n", i - 1, i - 1));
    }
    let base = quarter
        .replacen("[definitions]\n", &definitions, 1)
        .replacen(
            "[parameters]\n",
            "[parameters]\nL_wb = { value = 2.5, unit = \"m\" }\n",
            1,
        );
    for (wheelbase, code) in [("2*L_wb + e1", 0), ("e15 + cos(e15)", 2)] {
        let text = format!("{base}\n[simulation]\nwheelbase = \"{wheelbase}\"\n");
        let path = dir.path().join("wheelbase.toml");
        std::fs::write(&path, &text).unwrap();
        let out = ridegen(&["simulate", path.to_str().unwrap()]);
        let message = stderr(&out);
        assert_eq!(out.status.code(), Some(code), "{wheelbase}: {message}");
        if code == 2 {
            let line = text.lines().count();
            assert!(
                message.starts_with(&format!(
                    "error: {}:{line}:13: the wheelbase is too large: it grows to",
                    path.display()
                )),
                "{message}"
            );
        }
    }
}

/// `synth` on a spec with `[synthesis.robust]` shows the robust design after the others, in
/// the text and in `--json`; a robust design that breaks a rule of the model fails the
/// command with exit 2 at the setting it blames.
#[test]
fn synth_shows_the_robust_design_of_the_spec() {
    let dir = std::env::temp_dir().join(format!("ridegen-cli-robust-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("synth.json");
    let out = ridegen(&[
        "synth",
        "specs/quarter_car.toml",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(text.contains("robust state feedback u = Kx"), "{text}");
    assert!(text.contains("travel of suspension  ≤ 0.25"), "{text}");
    let robust = &read_json(&json)["robust"];
    let vertices = robust["vertices"].as_array().unwrap();
    assert_eq!(vertices.len(), 4);
    for v in vertices {
        assert!(v["verified_hinf"].as_f64().unwrap() <= robust["gamma"].as_f64().unwrap());
        for l in v["limits"].as_array().unwrap() {
            assert_eq!(l["pass"], Value::Bool(true), "{l}");
        }
    }
    // A limit on the tyre deflection, which the road height reaches directly.
    let spec = std::fs::read_to_string("specs/quarter_car.toml").unwrap();
    let bad = dir.join("tyre_limit.toml");
    let changed = spec.replacen("travel = \"suspension\"", "output = \"tyre_defl\"", 1);
    std::fs::write(&bad, &changed).unwrap();
    let out = ridegen(&["synth", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let line = changed
        .lines()
        .position(|l| l == "output = \"tyre_defl\"")
        .unwrap()
        + 1;
    assert!(
        stderr(&out).contains(&format!("tyre_limit.toml:{line}:")),
        "{}",
        stderr(&out)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `derive`, `synth` and `simulate` take `--operating-point NAME`, and their JSON names the
/// point their linear model is about (`null` for a spec that declares no operating points).
#[test]
fn the_json_of_derive_synth_and_simulate_names_the_operating_point() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("points.toml");
    std::fs::write(
        &spec,
        std::fs::read_to_string("specs/quarter_car.toml").unwrap()
            + "\n[[operating_points]]\nname = \"level\"\n\n[[operating_points]]\n\
               name = \"raised\"\ninputs = { zr = 0.05 }\n",
    )
    .unwrap();
    let json = dir.path().join("out.json");
    let run = |command: &str, spec: &Path, extra: &[&str]| -> Value {
        let mut args = vec![
            command,
            spec.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
        ];
        if command == "derive" {
            args.push("--quiet");
        }
        args.extend(extra);
        let o = ridegen(&args);
        assert!(o.status.success(), "{command} {extra:?}: {}", stderr(&o));
        read_json(&json)
    };
    let level = run("derive", &spec, &[]);
    let raised = run("derive", &spec, &["--operating-point", "raised"]);
    assert_eq!(level["selected_operating_point"], "level");
    assert_eq!(raised["selected_operating_point"], "raised");
    // The road 5 cm up lifts the body by as much: the exported equilibrium is the named one.
    let z_s = |doc: &Value| doc["equilibrium"]["z_s"].as_f64().unwrap();
    assert!((z_s(&raised) - z_s(&level) - 0.05).abs() < 1e-12);
    for command in ["synth", "simulate"] {
        assert_eq!(
            run(command, &spec, &[])["operating_point"],
            "level",
            "{command}"
        );
        let named = run(command, &spec, &["--operating-point", "raised"]);
        assert_eq!(named["operating_point"], "raised", "{command}");
        let plain = run(command, Path::new("specs/quarter_car.toml"), &[]);
        assert_eq!(plain["operating_point"], Value::Null, "{command}");
    }
    let sweep = run("synth", &spec, &["--sweep", "--operating-point", "raised"]);
    assert_eq!(sweep["operating_point"], "raised");
}

/// `/proc/PID/status` and `/proc/PID/smaps_rollup` of a live `ridegen build`: one that waits
/// for another build's lock on its folder.
#[cfg(target_os = "linux")]
fn waiting_build_proc_files() -> (String, String) {
    use std::io::BufRead;
    let dir = tempfile::tempdir().unwrap();
    let lock = std::fs::File::create(dir.path().join(".ridegen-build.lock")).unwrap();
    lock.lock().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_ridegen"))
        .args(["build", "specs/quarter_car.toml", "--out"])
        .arg(dir.path())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(child.stderr.take().unwrap()).lines();
    let waiting = lines
        .by_ref()
        .map_while(Result::ok)
        .any(|line| line.contains("waiting for another build"));
    let status = std::fs::read_to_string(format!("/proc/{}/status", child.id()));
    let memory = std::fs::read_to_string(format!("/proc/{}/smaps_rollup", child.id()));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(waiting, "the build did not wait for the lock");
    (status.unwrap(), memory.unwrap_or_default())
}

/// The value of the line `key:` of a `/proc` file, if the kernel reports it.
#[cfg(target_os = "linux")]
fn proc_field<'a>(text: &'a str, key: &str) -> Option<&'a str> {
    text.lines()
        .find_map(|line| line.strip_prefix(key)?.strip_prefix(':'))
        .map(str::trim)
}

/// The binary runs without transparent huge pages (`ridegen::cli::without_transparent_huge_pages`:
/// with them, the kernel zeroing the allocator's fresh 2 MiB pages took a quarter of a build's
/// CPU), from before its first allocation on (`src/main.rs`): not one huge page is mapped.
/// Seen from outside on a live process, whose `/proc` status then says `THP_enabled: 0`.
#[cfg(target_os = "linux")]
#[test]
fn the_binary_runs_without_transparent_huge_pages() {
    let (status, memory) = waiting_build_proc_files();
    // Kernels before 5.0 do not report the flag.
    if let Some(thp) = proc_field(&status, "THP_enabled") {
        assert_eq!(thp, "0", "{status}");
    }
    if let Some(huge) = proc_field(&memory, "AnonHugePages") {
        assert_eq!(huge, "0 kB", "{memory}");
    }
}

/// The binary sets mimalloc's defaults for a short process before its first allocation
/// (`src/main.rs`): no heap collection at exit, a 64 MiB first arena. mimalloc's verbose
/// start lists every option by name, so this also checks the options' numbers; its
/// environment variables still override them.
#[test]
fn the_binary_sets_the_allocator_s_defaults() {
    let options = |env: &[(&str, &str)]| {
        let out = Command::new(env!("CARGO_BIN_EXE_ridegen"))
            .arg("--version")
            .env("MIMALLOC_VERBOSE", "1")
            .envs(env.iter().copied())
            .output()
            .expect("ridegen runs");
        assert!(out.status.success(), "{}", stderr(&out));
        stderr(&out)
    };
    let has = |text: &str, line: &str| text.lines().any(|l| l.trim_end() == line);
    let defaults = options(&[]);
    assert!(
        has(&defaults, "option 'destroy_on_exit': 2")
            && has(&defaults, "option 'arena_reserve': 65536 KiB"),
        "{defaults}"
    );
    let overridden = options(&[("MIMALLOC_ARENA_RESERVE", "256MiB")]);
    assert!(
        has(&overridden, "option 'arena_reserve': 262144 KiB"),
        "{overridden}"
    );
}

/// OpenBLAS is loaded only by a solve (`src/openblas.rs`), so a build that has not solved
/// anything has no OpenBLAS threads and every core it was started with: one thread, `main`,
/// which runs the command.
#[cfg(target_os = "linux")]
#[test]
fn the_binary_starts_no_openblas_threads_and_keeps_its_cores() {
    let (status, _) = waiting_build_proc_files();
    assert_eq!(proc_field(&status, "Threads"), Some("1"), "{status}");
    let own = std::fs::read_to_string("/proc/self/status").unwrap();
    assert_eq!(
        proc_field(&status, "Cpus_allowed_list"),
        proc_field(&own, "Cpus_allowed_list"),
        "{status}"
    );
}

/// OpenBLAS is loaded when the first LMI is solved, not when the process starts: a command that
/// solves none runs without it, and a solve that cannot load it fails with the loader's reason
/// and what to do, located at the design that needed it.
#[test]
fn openblas_is_loaded_only_by_a_solve_and_its_absence_is_explained() {
    let missing = "/nonexistent/libopenblas.so.0";
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_ridegen"))
            .args(args)
            .env("RIDEGEN_OPENBLAS", missing)
            .output()
            .expect("ridegen runs")
    };
    let derived = run(&["derive", "specs/full_car_8dof_seat.toml"]);
    assert!(derived.status.success(), "{}", stderr(&derived));
    // The quarter car's robust design is an LMI; its Riccati designs need no BLAS.
    let synth = run(&["synth", "specs/quarter_car.toml"]);
    assert_eq!(synth.status.code(), Some(1), "{}", stderr(&synth));
    let message = stderr(&synth);
    assert!(
        message.contains("the LMI solver needs OpenBLAS, which could not be loaded")
            && message.contains(missing)
            && message.contains("RIDEGEN_OPENBLAS names it"),
        "{message}"
    );
    assert!(
        stdout(&synth).contains("state feedback u = Kx"),
        "{}",
        stdout(&synth)
    );
}

/// The binary is linked with packed relative relocations where the toolchain can do it
/// (`build.rs` probes it; README "Speed", "Start-up"): then its dynamic section has `DT_RELR`,
/// which the loader reads instead of a 24-byte `.rela.dyn` entry for each of the ~23 000
/// relative relocations; where the probe failed, it has none, and the build said why.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
#[test]
fn the_binary_packs_its_relative_relocations_where_the_toolchain_can() {
    let packed = env!("RIDEGEN_PACKED_RELOCS");
    let dynamic = Command::new("readelf")
        .args(["--dynamic", env!("CARGO_BIN_EXE_ridegen")])
        .output()
        .expect("readelf (binutils, installed with gcc) runs");
    let text = stdout(&dynamic);
    assert!(dynamic.status.success(), "{}", stderr(&dynamic));
    assert_eq!(
        text.contains("(RELR)"),
        packed == "1",
        "build.rs: RIDEGEN_PACKED_RELOCS={packed}; readelf:\n{text}"
    );
}

/// `--sample-time` is checked the same way by every command that takes it: a number that is
/// not a positive number of seconds is exit 2 with one message, before any work.
#[test]
fn every_command_refuses_a_sample_time_that_is_not_positive() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let out = out.to_str().unwrap();
    for command in ["generate", "fmu", "build"] {
        for (given, shown) in [
            ("0", "0"),
            ("-0.001", "-0.001"),
            ("NaN", "NaN"),
            ("inf", "inf"),
        ] {
            let sample_time = format!("--sample-time={given}");
            let o = ridegen(&[
                command,
                "specs/quarter_car.toml",
                "--out",
                out,
                &sample_time,
            ]);
            assert_eq!(
                o.status.code(),
                Some(2),
                "{command} {given}: {}",
                stderr(&o)
            );
            assert_eq!(
                stderr(&o),
                format!("error: --sample-time must be a positive number of seconds; got {shown}\n"),
                "{command} {given}"
            );
            assert_eq!(stdout(&o), "", "{command} {given}");
        }
    }
}
