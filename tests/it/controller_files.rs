//! Bad controller files, each refused with exit code 2 and `error: FILE:LINE:COLUMN: what is
//! wrong; expected what` at the value that is wrong: the JSON of `simulate --controllers`
//! (syntax, wrong types, missing keys, bad numbers, unequal rows, shapes that do not fit the
//! model) and the designs record that `generate` reads (`DIR/designs/MODEL.toml`).

use crate::support::spec_fixtures::line_column;
use std::path::Path;
use std::process::Command;

/// Runs `ridegen ARGS`: exit code and standard error.
fn ridegen(args: &[&std::ffi::OsStr]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_ridegen"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `simulate specs/quarter_car.toml --controllers FILE` with `text` as the file must fail with
/// exit code 2 and the error `message` at the first occurrence of `at` in the text.
fn refused(text: &str, at: &str, message: &str) {
    refused_at(text, &line_column(text, at), message);
}

/// As [`refused`], at `LINE:COLUMN`.
fn refused_at(text: &str, line_column: &str, message: &str) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("controllers.json");
    std::fs::write(&file, text).unwrap();
    let (code, stderr) = ridegen(&[
        "simulate".as_ref(),
        "specs/quarter_car.toml".as_ref(),
        "--controllers".as_ref(),
        file.as_os_str(),
    ]);
    let expected = format!("error: {}:{line_column}: {message}\n", file.display());
    let shown = &text[..text.len().min(200)];
    assert_eq!(code, Some(2), "{shown}\n{stderr}");
    assert_eq!(stderr, expected, "{shown}");
}

#[test]
fn each_kind_of_bad_controllers_file_is_located() {
    // The quarter car: 4 states, 1 control, 2 measured outputs.
    refused(
        "[1, 2]",
        "[1",
        "the file holds an array; expected a JSON object with `state_feedback` and/or \
         `output_feedback`",
    );
    refused(
        "{\n  \"gains\": 1\n}",
        "{",
        "no controller found; expected `state_feedback.K` or `output_feedback.{Ac,Bc,Cc,Dc}` \
         (or `formulations.NAME.…`)",
    );
    refused(
        "{\"state_feedback\": [1]}",
        "[1]",
        "`state_feedback` is an array; expected an object",
    );
    refused(
        "{\"state_feedback\": {\"gamma\": 2}}",
        "{\"gamma",
        "`state_feedback.K` is missing; expected an array of rows",
    );
    refused(
        "{\"state_feedback\": {\"K\": \"1 2 3 4\"}}",
        "\"1 2",
        "`state_feedback.K` is a string; expected an array of rows",
    );
    refused(
        "{\"state_feedback\": {\"K\": [1, 2, 3, 4]}}",
        "1, 2",
        "row 1 of `state_feedback.K` is the number 1; expected an array of numbers",
    );
    refused(
        "{\"state_feedback\": {\"K\": [[1, 2, null, 4]]}}",
        "null",
        "entry 3 of row 1 of `state_feedback.K` is null; expected a finite number",
    );
    // A number beyond f64's range: serde_json's error, at the number's last digit.
    refused_at(
        "{\"state_feedback\": {\"K\": [[1, 2, 1e999, 4]]}}",
        "1:38",
        "not valid JSON: number out of range at line 1 column 38",
    );
    refused(
        "{\"state_feedback\": {\"K\": [[1, 2, 3, 4], [1]]}}",
        "[1]",
        "row 2 of `state_feedback.K` has 1 entry, row 1 has 4; expected equal rows",
    );
    refused(
        "{\"state_feedback\": {\"K\": [[1, 2, 3, 4]], \"gamma\": \"small\"}}",
        "\"small",
        "`state_feedback.gamma` is a string; expected a finite number",
    );
    // The model decides the shapes: K is 1×4 (1 control, 4 states).
    refused(
        "{\n  \"state_feedback\": {\n    \"K\": [[1, 2, 3]]\n  }\n}",
        "[[1",
        "K of `state feedback` is 1×3; expected 1×4 for `quarter_car` (4 states, 1 control, 2 \
         measured outputs)",
    );
    let output_feedback = "{\"output_feedback\": {\"Ac\": [[-1]], \"Bc\": [[1, 0, 0]], \
                           \"Cc\": [[1]], \"Dc\": [[0, 0]]}}";
    refused(
        output_feedback,
        "[[1, 0, 0]]",
        "Bc of `output feedback` is 1×3; expected 1×2 for `quarter_car` (4 states, 1 control, 2 \
         measured outputs)",
    );
    refused(
        "{\"output_feedback\": {\"Ac\": [[-1]], \"Bc\": [[1, 0]], \"Dc\": [[0, 0]]}}",
        "{\"Ac",
        "`output_feedback.Cc` is missing; expected an array of rows",
    );
    refused(
        "{\"formulations\": {\"paper\": {\"state_feedback\": {\"K\": [[1, 2, 3, 4]]}}, \
         \"realizable\": {\"state_feedback\": {\"K\": [[1, true, 3, 4]]}}}}",
        "true",
        "entry 2 of row 1 of `formulations.realizable.state_feedback.K` is a boolean; expected \
         a finite number",
    );
    refused(
        "{\"formulations\": [1]}",
        "[1]",
        "`formulations` is an array; expected an object: name → { state_feedback, \
         output_feedback }",
    );
    // Where the JSON itself is broken, serde_json's position.
    refused(
        "{\n  \"state_feedback\": {\"K\": [[1, 2,]]}\n}",
        "]]",
        "not valid JSON: trailing comma at line 2 column 34",
    );
    // Nesting deep enough to overflow a recursive parser's stack is refused at the level
    // where serde_json stops (128).
    let deep = format!("{}{}", "[".repeat(200_000), "]".repeat(200_000));
    refused_at(
        &deep,
        "1:128",
        "not valid JSON: recursion limit exceeded at line 1 column 128",
    );
    // A line further down, after multi-byte characters: the column counts characters.
    refused(
        "{\"note\": \"γ ≤ 1\",\n \"state_feedback\": {\"K\": [[1, 2, 3, \"x\"]]}}",
        "\"x\"",
        "entry 4 of row 1 of `state_feedback.K` is a string; expected a finite number",
    );
}

#[test]
fn a_controllers_file_that_is_not_utf8_is_located_at_the_first_bad_byte() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("controllers.json");
    std::fs::write(&file, b"{\n  \"note\": \"\xff\"\n}").unwrap();
    let (code, stderr) = ridegen(&[
        "simulate".as_ref(),
        "specs/quarter_car.toml".as_ref(),
        "--controllers".as_ref(),
        file.as_os_str(),
    ]);
    assert_eq!(code, Some(2), "{stderr}");
    assert_eq!(
        stderr,
        format!(
            "error: {}:2:12: the controllers file is not UTF-8 (invalid utf-8 sequence of 1 \
             bytes from index 13); expected JSON text\n",
            file.display()
        )
    );
}

/// A designs record with `[state_feedback]` K replaced by `k`, written for
/// `specs/quarter_car.toml` (the committed record, whose digest matches the spec), must make
/// `generate` fail with exit code 2 and `message` at the first occurrence of `at`.
fn record_refused(edit: impl Fn(&str) -> String, at: &str, message: &str) {
    let committed = std::fs::read_to_string("generated/designs/quarter_car.toml").unwrap();
    let text = edit(&committed);
    assert_ne!(text, committed);
    let dir = tempfile::tempdir().unwrap();
    let record = dir.path().join("designs/quarter_car.toml");
    std::fs::create_dir_all(record.parent().unwrap()).unwrap();
    std::fs::write(&record, &text).unwrap();
    let (code, stderr) = ridegen(&[
        "generate".as_ref(),
        "specs/quarter_car.toml".as_ref(),
        "--out".as_ref(),
        dir.path().as_os_str(),
    ]);
    assert_eq!(code, Some(2), "{stderr}");
    assert_eq!(
        stderr,
        format!(
            "error: {}:{}: not a ridegen designs record: {message}\n",
            record.display(),
            line_column(&text, at)
        )
    );
    assert!(
        !dir.path().join("c").exists(),
        "code was generated from a bad record"
    );
}

#[test]
fn each_kind_of_bad_designs_record_is_located() {
    let k_line = |text: &str| {
        text.lines()
            .find(|l| l.starts_with("K = "))
            .unwrap()
            .to_string()
    };
    record_refused(
        |t| t.replacen(&k_line(t), "K = [[1.0, 2.0, 3.0]]", 1),
        "[[1.0, 2.0, 3.0]]",
        "[state_feedback] K is 1×3; expected 1×4 for this model (4 states, 1 control, 2 \
         measured outputs)",
    );
    record_refused(
        |t| t.replacen(&k_line(t), "K = [[1.0, 2.0, 3.0, 4.0], [1.0]]", 1),
        "[1.0]]",
        "row 2 of [state_feedback] K has 1 entry, row 1 has 4; expected rows of equal length",
    );
    record_refused(
        |t| t.replacen(&k_line(t), "K = [[1.0, nan, 3.0, 4.0]]", 1),
        "[1.0, nan",
        "row 1 of [state_feedback] K has a number that is not finite; expected finite numbers",
    );
    record_refused(
        |t| t.replacen(&k_line(t), "K = \"gains\"", 1),
        "\"gains\"",
        "invalid type: string \"gains\", expected a sequence",
    );
    record_refused(
        |t| t.replacen("spec_digest = ", "spec_digest == ", 1),
        "= \"",
        "extra `=`, expected nothing",
    );
    record_refused(
        |t| t.lines().skip(1).collect::<Vec<_>>().join("\n"),
        "spec_digest",
        "its first line has no `@generated by ridegen` banner; expected the record that \
         `ridegen generate` writes",
    );
    assert!(Path::new("generated/designs/quarter_car.toml").exists());
}
