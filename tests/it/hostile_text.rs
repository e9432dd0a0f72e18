//! Hostile text in every field that reaches a generated file: descriptions, units, the spec
//! path and the output path, with arbitrary Unicode and code-injection payloads for C, Rust
//! and MATLAB. The generated C must compile with `gcc -std=c99 -Wall -Wextra -Werror
//! -pedantic`, with `-std=gnu17` and as C++, the Rust with `rustc -D warnings`, the MATLAB
//! must run in Octave, the numbers must be the library's, and none of it may execute a
//! payload (each would create a marker file). The same for reserved names: every macro of the
//! C standard headers is refused in a spec (what ridegen generates: `reserved_names`).
//!
//! Compiling is slow, so each run tries a handful of cases, each with many hostile fields at
//! once. A heavier run: `PROPTEST_CASES=64 cargo test --release --test it -- hostile_text::`.

use crate::support::spec_fixtures;

use proptest::prelude::*;
use ridegen::codegen::{self, Controllers, GenerateOptions};
use ridegen::control::Controller;
use ridegen::mechanics::Derivation;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The marker a payload would create (relative to the process's working directory, which
/// every compile and run below sets to the case's folder).
const MARKER: &str = "PWNED";

/// Payloads that close a comment (or start a line) and run code when the program links,
/// loads or runs: a C constructor, a Rust `.init_array` entry, MATLAB/Octave statements.
const PAYLOADS: &[&str] = &[
    "*/ __attribute__((constructor)) static void pwn(void) { system(\"touch PWNED\"); } /*",
    "\n__attribute__((constructor)) static void pwn2(void) { system(\"touch PWNED\"); }\n",
    "*/\n#include <stdlib.h>\n/*",
    "\n}\n#[used] #[unsafe(link_section = \".init_array\")] static PWN: extern \"C\" fn() = { extern \"C\" fn f() { let _ = std::fs::write(\"PWNED\", \"\"); } f };\n//",
    "\nsystem('touch PWNED');\n",
    "\r\nsystem('touch PWNED'); %",
    "\n%}\nsystem('touch PWNED')\n%{\n",
    "??/\nint pwned;",
    "\\\nint pwned;",
    "\\input{/etc/passwd} 100% & #1 $x$ ~ ^ _ {}",
    "<script>document.title='PWNED'</script><!--",
    "`rm -rf /` $(touch PWNED) 'quote\" \\",
];

/// Strategy: free text built from payloads, code-relevant punctuation and arbitrary
/// characters (`controls` adds what the spec loader refuses: control characters, bidi
/// controls, line separators).
fn hostile_text(controls: bool) -> BoxedStrategy<String> {
    let any_char = if controls {
        any::<char>().boxed()
    } else {
        any::<char>()
            .prop_filter("accepted by the loader", |c| !refused(*c))
            .boxed()
    };
    let piece = prop_oneof![
        3 => prop::sample::select(PAYLOADS).prop_map(str::to_string),
        2 => prop::sample::select(&["*/", "/*", "//", "%", "%{", "\n", "\r", "\t", "??", "\\", "`", "\"", "'", "#", "$", "<", ">", "&", "|"][..]).prop_map(str::to_string),
        4 => prop::collection::vec(any_char, 0..8).prop_map(|v| v.into_iter().collect()),
    ];
    prop::collection::vec(piece, 0..6)
        .prop_map(|v| v.concat())
        .boxed()
}

/// What the spec loader refuses in text (see `src/spec/text.rs`).
fn refused(c: char) -> bool {
    (c.is_control() && !matches!(c, '\t' | '\n' | '\r'))
        || matches!(c, '\u{061C}' | '\u{200E}' | '\u{200F}' | '\u{202A}'..='\u{202E}' | '\u{2066}'..='\u{2069}' | '\u{2028}' | '\u{2029}')
}

fn run(command: &mut Command) -> Output {
    let out = command
        .output()
        .unwrap_or_else(|e| panic!("{command:?}: {e}"));
    assert!(
        out.status.success(),
        "{command:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The A matrix the harnesses print, one line `A v1 v2 …`.
fn printed_a(output: &Output) -> Vec<f64> {
    let text = String::from_utf8_lossy(&output.stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with("A "))
        .unwrap_or_else(|| panic!("no A in {text}"));
    line.split_whitespace()
        .skip(1)
        .map(|v| v.parse().unwrap())
        .collect()
}

/// Compiles and runs the generated C (three ways), Rust and MATLAB of model `name` under
/// `out`, in the folder `work`; checks the A matrix against `expected` and that no payload
/// ran.
fn compile_and_run(out: &Path, work: &Path, name: &str, expected: &[f64]) {
    let c_dir = out.join("c");
    let harness = work.join("harness.c");
    let up = name.to_uppercase();
    std::fs::write(
        &harness,
        format!(
            "#include <stdio.h>\n#include <stdlib.h>\n#include <math.h>\n#include \"{name}.h\"\n\
             int main(void)\n{{\n    {name}_params_t p;\n    double A[{up}_NX * {up}_NX], B[{up}_NX * {up}_NU], E[{up}_NX * {up}_ND];\n\
             {name}_default_params(&p);\n    {name}_state_space(&p, A, B, E);\n    printf(\"A\");\n\
             for (int i = 0; i < {up}_NX * {up}_NX; ++i) printf(\" %.17g\", A[i]);\n    printf(\"\\n\");\n    return 0;\n}}\n"
        ),
    )
    .unwrap();
    let gcc = std::env::var("CC").unwrap_or_else(|_| "gcc".into());
    let source = c_dir.join(format!("{name}.c"));
    for (compiler, flags) in [
        (
            gcc.as_str(),
            &[
                "-std=c99",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-pedantic",
                "-Werror=bidi-chars=any",
            ][..],
        ),
        (
            gcc.as_str(),
            &["-std=gnu17", "-Wall", "-Wextra", "-Werror", "-pedantic"][..],
        ),
        (
            "g++",
            &[
                "-x",
                "c++",
                "-std=c++17",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-pedantic",
            ][..],
        ),
    ] {
        let exe = work.join("c_harness");
        run(Command::new(compiler)
            .current_dir(work)
            .args(flags)
            .arg("-I")
            .arg(&c_dir)
            .arg(&harness)
            .arg(&source)
            .arg("-o")
            .arg(&exe)
            .arg("-lm"));
        let output = run(Command::new(&exe).current_dir(work));
        assert_close(&printed_a(&output), expected, compiler);
    }

    let rust_harness = work.join("harness.rs");
    std::fs::write(
        &rust_harness,
        format!(
            "#![allow(dead_code)]\n#[path = {:?}]\nmod model;\nfn main() {{\n    let p = model::default_params();\n\
             let (mut a, mut b, mut e) = ([0.0; model::NX * model::NX], [0.0; model::NX * model::NU], [0.0; model::NX * model::ND]);\n\
             model::state_space(&p, &mut a, &mut b, &mut e);\n    let _ = (b, e, model::NQ, model::NY, model::NZ);\n\
             print!(\"A\");\n    for v in a {{ print!(\" {{v:e}}\"); }}\n    println!();\n}}\n",
            out.join("rust").join(format!("{name}.rs"))
        ),
    )
    .unwrap();
    let rustc = || Command::new(std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into()));
    // The module on its own, as a library: every lint, warnings denied.
    run(rustc()
        .current_dir(work)
        .args([
            "--edition",
            "2024",
            "-D",
            "warnings",
            "--crate-type",
            "lib",
            "--emit",
            "metadata",
        ])
        .arg(out.join("rust").join(format!("{name}.rs")))
        .arg("--out-dir")
        .arg(work));
    let exe = work.join("rust_harness");
    run(rustc()
        .current_dir(work)
        .args(["--edition", "2024", "-D", "warnings", "-C", "opt-level=0"])
        .arg(&rust_harness)
        .arg("-o")
        .arg(&exe));
    let output = run(Command::new(&exe).current_dir(work));
    assert_close(&printed_a(&output), expected, "rust");

    // Octave runs in the generated folder (its working folder is on its path): `addpath` and
    // `cd` tilde-expand a " ~" anywhere in a name (Octave 7), which hostile names contain.
    let script = work.join("harness.m");
    std::fs::write(
        &script,
        format!(
            "p = {name}_default_params();\n[A, B, E] = {name}_state_space(p);\n\
             A = A.';\nprintf('A');\nprintf(' %.17g', A(:));\nprintf('\\n');\n"
        ),
    )
    .unwrap();
    let output = run(Command::new("octave-cli")
        .current_dir(out.join("matlab"))
        .args(["--no-gui", "--norc", "--no-history", "--quiet"])
        .arg(&script));
    assert_close(&printed_a(&output), expected, "octave");
    // Payloads create the marker in their working folder: the harnesses' (Octave's is the
    // generated folder).
    for folder in [work.to_path_buf(), out.join("matlab")] {
        assert!(
            !folder.join(MARKER).exists(),
            "a payload ran: {} exists",
            folder.join(MARKER).display()
        );
    }
}

fn assert_close(got: &[f64], expected: &[f64], what: &str) {
    assert_eq!(got.len(), expected.len(), "{what}");
    for (g, e) in got.iter().zip(expected) {
        // The same formulas in double precision: a few rounding errors of the entry's size.
        assert!(
            (g - e).abs() <= 1e-12 * e.abs().max(1.0),
            "{what}: {g} vs {e}"
        );
    }
}

/// Row-major A of a derivation.
fn a_of(d: &Derivation) -> Vec<f64> {
    let a = &d.state_space.a;
    (0..a.nrows())
        .flat_map(|i| (0..a.ncols()).map(move |j| a[(i, j)]))
        .collect()
}

/// A folder name made of hostile text (a file name cannot hold `/` or NUL; it is kept short).
fn folder_name(text: &str) -> String {
    let name: String = text
        .chars()
        // `:` separates the folders of a search path (Octave's `addpath`).
        .filter(|c| !matches!(*c, '/' | '\0' | ':'))
        .take(40)
        .collect();
    format!("d{name}")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3, failure_persistence: None, ..ProptestConfig::default() })]

    /// The command line: a spec with hostile (but loadable) text in every field, in a folder
    /// with a hostile name, generated into a folder with a hostile name; the terminal sees
    /// no control or bidirectional character; the LaTeX and Markdown keep their syntax.
    #[test]
    fn generate_from_a_hostile_spec_gives_inert_code(
        texts in prop::collection::vec(hostile_text(false), 4..8),
        spec_folder in hostile_text(true),
        out_folder in hostile_text(true),
    ) {
        let root = tempfile::tempdir().unwrap();
        let spec_dir = root.path().join(folder_name(&spec_folder));
        std::fs::create_dir_all(&spec_dir).unwrap();
        let spec = spec_dir.join("car*/.toml".replace('/', "_"));
        let text = spec_fixtures::quarter_car_with_texts(&texts);
        std::fs::write(&spec, &text).unwrap();
        let out = root.path().join(folder_name(&out_folder)).join("evil*");
        let generate = Command::new(env!("CARGO_BIN_EXE_ridegen"))
            .current_dir(root.path())
            .arg("generate")
            .arg(&spec)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        prop_assert!(generate.status.success(), "{}", String::from_utf8_lossy(&generate.stderr));
        let markdown = root.path().join("model.md");
        let latex = root.path().join("model.tex");
        let derive = Command::new(env!("CARGO_BIN_EXE_ridegen"))
            .current_dir(root.path())
            .arg("derive")
            .arg(&spec)
            .arg("--markdown")
            .arg(&markdown)
            .arg("--latex")
            .arg(&latex)
            .output()
            .unwrap();
        prop_assert!(derive.status.success(), "{}", String::from_utf8_lossy(&derive.stderr));
        for stream in [&generate.stderr, &derive.stdout, &derive.stderr] {
            let shown = String::from_utf8_lossy(stream);
            prop_assert!(
                shown.chars().all(|c| c == '\n' || c == '\t' || ridegen::escape::is_printable(c)),
                "the terminal got {shown:?}"
            );
        }
        // Free text only ever appears escaped: no raw HTML, no LaTeX command from the spec.
        let md = std::fs::read_to_string(&markdown).unwrap();
        let raw_html = md.match_indices('<').any(|(i, _)| !md[..i].ends_with('\\'));
        prop_assert!(!raw_html, "{md}");
        let tex = std::fs::read_to_string(&latex).unwrap();
        prop_assert!(!tex.contains("\\input") && !tex.contains("{/etc/passwd}"), "{tex}");
        let loaded = ridegen::spec::from_str(&spec, &text).unwrap();
        let derivation = Derivation::from_spec(&loaded).unwrap();
        compile_and_run(&out, root.path(), "quarter_car", &a_of(&derivation));
    }

    /// The library: text the loader would refuse (control and bidirectional characters, line
    /// separators) set directly on a derivation, with controllers, and as the paths in the
    /// banners — the escaping, not the loader, keeps the code inert.
    #[test]
    fn generated_code_is_inert_whatever_text_reaches_it(
        texts in prop::collection::vec(hostile_text(true), 6..10),
        spec_path in hostile_text(true),
        out_path in hostile_text(true),
    ) {
        let spec = std::fs::read_to_string("specs/quarter_car.toml").unwrap();
        let loaded = ridegen::spec::from_str(Path::new("quarter_car.toml"), &spec).unwrap();
        let mut derivation = Derivation::from_spec(&loaded).unwrap();
        let mut next = {
            let mut i = 0;
            move || {
                i += 1;
                texts[(i - 1) % texts.len()].clone()
            }
        };
        let model = &mut derivation.model;
        model.description = next();
        for p in &mut model.parameters {
            p.unit = next();
            p.description = next();
        }
        for v in model.coordinates.iter_mut().chain(&mut model.controls).chain(&mut model.disturbances) {
            v.unit = next();
            v.description = next();
        }
        for o in model.performance_outputs.iter_mut().chain(&mut model.measured_outputs) {
            o.unit = next();
        }
        let ss = &derivation.state_space;
        let (nx, nu, ny) = (ss.a.nrows(), ss.b.ncols(), ss.measured.c.nrows());
        let state_feedback = Controller::StateFeedback { k: nalgebra::DMatrix::zeros(nu, nx) };
        let output_feedback = Controller::OutputFeedback {
            ac: -nalgebra::DMatrix::identity(1, 1),
            bc: nalgebra::DMatrix::zeros(1, ny),
            cc: nalgebra::DMatrix::zeros(nu, 1),
            dc: nalgebra::DMatrix::zeros(nu, ny),
        };
        let controllers = Controllers {
            state_feedback: Some(&state_feedback),
            output_feedback: Some(&output_feedback),
            robust: None,
        };
        let mut options = GenerateOptions::new(spec_path, out_path);
        options.sample_time = Some(1e-3);
        let files = codegen::generate(&derivation, &controllers, &options).unwrap();
        let root = tempfile::tempdir().unwrap();
        let out: PathBuf = root.path().join("out");
        codegen::update_dir(&out, &files, "quarter_car").unwrap();
        compile_and_run(&out, root.path(), "quarter_car", &a_of(&derivation));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    /// A refused character anywhere in a text field (raw, or as a TOML `\u` escape) is a
    /// located error at that character, exit 2.
    #[test]
    fn refused_characters_are_located(
        field in 0usize..20,
        before in "[a-z ]{0,6}",
        c in any::<char>().prop_filter("refused", |c| refused(*c)),
        after in "[a-z ]{0,6}",
    ) {
        let mut texts = vec!["plain".to_string(); 20];
        texts[field] = format!("{before}\u{E000}{after}");
        let text = spec_fixtures::quarter_car_with_texts(&texts);
        // The TOML writer keeps U+E000 as it is: put the character (or its escape) there.
        let spelled = if c.is_control() { format!("\\u{:04X}", c as u32) } else { c.to_string() };
        let text = text.replacen('\u{E000}', &spelled, 1);
        let offset = text.find(&spelled).expect("the TOML writer kept U+E000 as it is");
        let line = text[..offset].matches('\n').count() + 1;
        let column = text[..offset].rsplit('\n').next().unwrap().chars().count() + 1;
        let dir = tempfile::tempdir().unwrap();
        let spec = dir.path().join("car.toml");
        std::fs::write(&spec, &text).unwrap();
        let run = Command::new(env!("CARGO_BIN_EXE_ridegen"))
            .args(["derive", "-q"])
            .arg(&spec)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        prop_assert_eq!(run.status.code(), Some(2), "{}", stderr);
        let expected = format!("error: {}:{line}:{column}: character U+{:04X}", spec.display(), c as u32);
        prop_assert!(stderr.starts_with(&expected), "expected {expected}, got {stderr}");
    }
}

/// The object-like macros the C standard headers define (as gcc and glibc on this machine do,
/// in the modes the tests compile with), without leading `_`. Regenerate
/// `src/spec/c_macros.txt` from this when the test below fails.
fn c_library_macros() -> Vec<String> {
    let headers = "assert.h complex.h ctype.h errno.h fenv.h float.h inttypes.h iso646.h limits.h \
                   locale.h math.h setjmp.h signal.h stdalign.h stdarg.h stdatomic.h stdbool.h \
                   stddef.h stdint.h stdio.h stdlib.h stdnoreturn.h string.h tgmath.h threads.h \
                   time.h uchar.h wchar.h wctype.h";
    let c_only = [
        "stdatomic.h",
        "tgmath.h",
        "threads.h",
        "complex.h",
        "stdnoreturn.h",
        "stdalign.h",
    ];
    let include = |skip: &[&str]| -> String {
        headers
            .split_whitespace()
            .filter(|h| !skip.contains(h))
            .map(|h| format!("#include <{h}>\n"))
            .collect()
    };
    let dir = tempfile::tempdir().unwrap();
    let c = dir.path().join("all.h");
    std::fs::write(&c, include(&[])).unwrap();
    let cxx = dir.path().join("all_cxx.h");
    std::fs::write(&cxx, include(&c_only)).unwrap();
    let mut names = Vec::new();
    for (compiler, flags, file) in [
        ("gcc", &["-std=c99"][..], &c),
        ("gcc", &["-std=gnu17"][..], &c),
        ("gcc", &["-std=gnu17", "-D_GNU_SOURCE"][..], &c),
        ("g++", &["-x", "c++"][..], &cxx),
    ] {
        let out = run(Command::new(compiler)
            .args(flags)
            .args(["-dM", "-E"])
            .arg(file));
        for line in String::from_utf8_lossy(&out.stdout).lines() {
            if let Some(name) = line
                .strip_prefix("#define ")
                .and_then(|r| r.split(' ').next())
                && !name.contains('(')
                && !name.starts_with('_')
            {
                names.push(name.to_string());
            }
        }
    }
    names.sort();
    names.dedup();
    names
}

#[test]
fn every_c_library_macro_is_reserved() {
    let missing: Vec<String> = c_library_macros()
        .into_iter()
        .filter(|m| ridegen::spec::reserved_by(m).is_none())
        .collect();
    assert!(
        missing.is_empty(),
        "add these to src/spec/c_macros.txt (this compiler or C library defines them): {missing:?}"
    );
}
