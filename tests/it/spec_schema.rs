//! The JSON Schemas of spec and reference files (`docs/*.schema.json`) and the reference page
//! (`docs/spec.md`): committed fresh, complete (every key described and exemplified), and
//! exact — they accept every spec the loader accepts (`specs/`, the synthesis corpus, the
//! fixtures and the specs written in the tests' sources, specs changed at random) and reject what the loader's deserialization rejects (unknown keys,
//! missing keys, wrong types), checked here with the `jsonschema` crate and with taplo, the
//! checker behind the Even Better TOML editor extension.
//!
//! taplo is found as `$RIDEGEN_TAPLO`, else `taplo` on PATH, else the venv that `.ci/run`
//! creates (`target/taplo-venv/bin/taplo`). Under CI (`CI` or `RIDEGEN_TAPLO` set, as
//! `.ci/run` does) a missing taplo fails the taplo tests; elsewhere they say that they were
//! not run and pass.

#[allow(dead_code)]
use crate::support::spec_fixtures;

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::support::corpus::cars::{Car, random_car};
use crate::support::corpus::chain::random_chain;
use crate::support::corpus::pendulum::random_pendulum;
use crate::support::corpus::spec::Rng;
use proptest::prelude::*;
use ridegen::spec::SpecFile;
use ridegen::spec::json_schema::{Document, GeneratedDoc, json_schema};
use serde_json::Value;

/// The committed files under `docs/` are what `ridegen schema` writes now.
#[test]
fn generated_docs_are_up_to_date() {
    let stale: Vec<String> = GeneratedDoc::ALL
        .into_iter()
        .filter(|doc| std::fs::read_to_string(doc.path()).ok() != Some(doc.text()))
        .map(|doc| {
            format!(
                "  {} is stale or missing; regenerate with: cargo run --release -- {}",
                doc.path(),
                doc.command().trim_start_matches("ridegen ")
            )
        })
        .collect();
    assert!(stale.is_empty(), "docs/ is stale:\n{}", stale.join("\n"));
}

/// The command prints and writes (`--out`) what the freshness test compares with, and refuses
/// an output path that is a directory, as every command does.
#[test]
fn the_schema_command_writes_the_generated_docs() {
    let dir = tempfile::tempdir().unwrap();
    for doc in GeneratedDoc::ALL {
        let out = dir.path().join("out");
        let mut args: Vec<String> = doc
            .command()
            .split(' ')
            .skip(1)
            .map(str::to_string)
            .collect();
        let last = args.len() - 1;
        args[last] = out.display().to_string();
        let status = Command::new(env!("CARGO_BIN_EXE_ridegen"))
            .args(&args)
            .status()
            .unwrap();
        assert!(status.success(), "{args:?}");
        assert_eq!(
            std::fs::read_to_string(&out).unwrap(),
            doc.text(),
            "{args:?}"
        );
        let printed = Command::new(env!("CARGO_BIN_EXE_ridegen"))
            .args(&args[..last - 1])
            .output()
            .unwrap();
        assert_eq!(String::from_utf8(printed.stdout).unwrap(), doc.text());
    }
    let output = Command::new(env!("CARGO_BIN_EXE_ridegen"))
        .args(["schema", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("is a directory; expected a file path"),
        "{stderr}"
    );
}

/// Every key of both schemas has a description and an example (or is a table whose keys
/// have), and every example is valid for its key: so a key added without documentation
/// fails here, and no example in `docs/spec.md` is wrong.
#[test]
fn every_key_is_described_with_a_valid_example() {
    for document in [Document::Spec, Document::Reference] {
        let schema = json_schema(document);
        let definitions = schema["definitions"].as_object().unwrap().clone();
        let mut problems = Vec::new();
        let mut tables: Vec<(String, &Value)> = vec![("top level".into(), &schema)];
        tables.extend(definitions.iter().map(|(name, d)| (name.clone(), d)));
        for (table, table_schema) in tables {
            let Some(properties) = table_schema.get("properties").and_then(Value::as_object) else {
                continue;
            };
            for (key, property) in properties {
                let described = property
                    .get("description")
                    .and_then(Value::as_str)
                    .is_some_and(|d| !d.trim().is_empty());
                if !described {
                    problems.push(format!("{table}.{key}: no description (doc comment)"));
                }
                let holds_tables = property.get("allOf").is_some()
                    || property.get("$ref").is_some()
                    || ["items", "additionalProperties"]
                        .iter()
                        .any(|k| property.get(*k).is_some_and(|i| i.get("$ref").is_some()));
                match property.get("examples").and_then(Value::as_array) {
                    Some(examples) => {
                        // The key's own schema, with the definitions it may refer to.
                        let mut alone = property.clone();
                        alone["definitions"] = Value::Object(definitions.clone());
                        let validator = jsonschema::validator_for(&alone).unwrap();
                        for example in examples {
                            if !validator.is_valid(example) {
                                problems.push(format!("{table}.{key}: invalid example {example}"));
                            }
                        }
                    }
                    None if holds_tables => {}
                    None => problems.push(format!("{table}.{key}: no example")),
                }
            }
        }
        assert!(
            problems.is_empty(),
            "{document:?}:\n{}",
            problems.join("\n")
        );
    }
}

/// TOML has no null: no key of either schema allows one (schemars allows it for `Option`).
#[test]
fn the_schemas_allow_no_null() {
    fn nulls(value: &Value, path: &str, found: &mut Vec<String>) {
        match value {
            Value::Null => found.push(path.to_string()),
            Value::String(s) if s == "null" => found.push(path.to_string()),
            Value::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    nulls(item, &format!("{path}/{i}"), found);
                }
            }
            Value::Object(map) => {
                for (key, item) in map {
                    nulls(item, &format!("{path}/{key}"), found);
                }
            }
            _ => {}
        }
    }
    for document in [Document::Spec, Document::Reference] {
        let mut found = Vec::new();
        nulls(&json_schema(document), "", &mut found);
        assert!(found.is_empty(), "{document:?}: null at {found:?}");
    }
}

/// `docs/spec.md` has a row for every key of every table, under the header it is written in.
#[test]
fn the_reference_page_lists_every_key() {
    let page = ridegen::spec::json_schema::markdown();
    for (header, keys) in [
        ("### `[model]`", &["name", "description", "reference"][..]),
        ("### `[parameters.<name>]`", &["value", "unit", "positive"]),
        ("### `[[springs]]`", &["name", "stiffness", "extension"]),
        (
            "### `[simulation]`",
            &["scenario", "speed", "bump_start", "roll"],
        ),
        (
            "### `[synthesis]`",
            &["paper_outputs", "output_weights", "sensor_noise"],
        ),
        ("### `[[operating_points]]`", &["name", "guess", "trim"]),
        (
            "### `[[equations]]`",
            &["label", "coordinate", "lhs", "rhs"],
        ),
    ] {
        let at = page
            .find(header)
            .unwrap_or_else(|| panic!("no section {header}"));
        let section = &page[at..];
        let section = &section[..section[header.len()..]
            .find("\n### ")
            .map_or(section.len(), |end| end + header.len())];
        for key in keys {
            assert!(
                section.contains(&format!("\n| `{key}` |")),
                "{header} has no row for `{key}`"
            );
        }
    }
    // A choice of words lists the words (no `any`).
    assert!(
        page.contains("| `kind` | `\"peak_acceleration\"` \\| `\"rms_acceleration\"` \\| "),
        "[[metrics]] kind lists its values"
    );
    assert!(page.contains("| `role` | `\"suspension\"` \\| `\"tyre\"` |"));
    // Defaults come from the code, examples from the attributes.
    assert!(page.contains("| `speed` | number > 0 | `5.0` | m/s |"));
    assert!(page.contains("(a performance output not named: `1.0`)"));
    assert!(
        page.contains("| `name = \"f\"` |"),
        "[[controls]] has its own example"
    );
}

/// The TOML of a file as the JSON a schema validates (what taplo does too).
fn as_json(text: &str) -> Option<Value> {
    let table: toml::Table = toml::from_str(text).ok()?;
    serde_json::to_value(table).ok()
}

fn validator(document: Document) -> jsonschema::Validator {
    jsonschema::validator_for(&json_schema(document)).unwrap()
}

/// The files of `specs/`: every spec (with the schema of specs) and every reference file a
/// spec names (with the schema of reference files).
fn committed_files() -> Vec<(PathBuf, Document)> {
    let mut specs: Vec<PathBuf> = std::fs::read_dir("specs")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    specs.sort();
    let references: Vec<PathBuf> = specs
        .iter()
        .filter_map(|p| ridegen::spec::load(p).ok()?.reference_path())
        .collect();
    assert!(
        !references.is_empty(),
        "a spec in specs/ names a reference file"
    );
    specs
        .into_iter()
        .map(|p| {
            let document = if references.contains(&p) {
                Document::Reference
            } else {
                Document::Spec
            };
            (p, document)
        })
        .collect()
}

fn errors(validator: &jsonschema::Validator, instance: &Value) -> Vec<String> {
    validator
        .iter_errors(instance)
        .map(|e| format!("{} at {}", e, e.instance_path()))
        .collect()
}

#[test]
fn every_committed_spec_and_reference_file_is_valid() {
    let (spec, reference) = (validator(Document::Spec), validator(Document::Reference));
    let files = committed_files();
    assert!(files.len() >= 4, "{files:?}");
    for (path, document) in files {
        let text = std::fs::read_to_string(&path).unwrap();
        let instance = as_json(&text).unwrap();
        let validator = match document {
            Document::Spec => &spec,
            Document::Reference => &reference,
        };
        let found = errors(validator, &instance);
        assert!(found.is_empty(), "{}: {found:?}", path.display());
    }
}

/// The specs of the synthesis corpus (random chains, pendulums and cars, with their
/// `[synthesis]` settings) and of `tests/it/support/spec_fixtures.rs`, each loaded by ridegen, are valid.
#[test]
fn the_corpus_and_fixture_specs_are_valid() {
    let spec = validator(Document::Spec);
    let mut r = Rng::new(12, 1);
    let mut texts = Vec::new();
    for seed in 0..4 {
        texts.push(random_chain(2 + seed, &mut r).text());
        texts.push(random_pendulum(&mut r).text());
        for car in [Car::Quarter, Car::Half, Car::Full] {
            texts.push(random_car(car, seed % 2 == 0, &mut r).text());
        }
    }
    texts.push(spec_fixtures::quarter_car_without_synthesis());
    for text in texts {
        ridegen::spec::from_str(Path::new("corpus.toml"), &text).unwrap();
        let found = errors(&spec, &as_json(&text).unwrap());
        assert!(found.is_empty(), "{found:?}\n{text}");
    }
}

/// Every spec written out in the tests' sources (a raw string `r#"[model] ..."#`) that the
/// loader accepts is valid: the hand-made pendulums, chains and corner cases of the other
/// tests, not only the committed specs.
#[test]
fn the_specs_written_in_the_tests_are_valid() {
    let spec = validator(Document::Spec);
    let mut sources: Vec<PathBuf> = Vec::new();
    let mut folders = vec![PathBuf::from("tests")];
    while let Some(folder) = folders.pop() {
        for entry in std::fs::read_dir(folder).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                folders.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                sources.push(path);
            }
        }
    }
    let mut checked = 0;
    for source in sources {
        let code = std::fs::read_to_string(&source).unwrap();
        for (i, literal) in code.split("r#\"").skip(1).enumerate() {
            let Some((text, _)) = literal.split_once("\"#") else {
                continue;
            };
            if !text.contains("[model]")
                || ridegen::spec::from_str(Path::new("test.toml"), text).is_err()
            {
                continue;
            }
            let found = errors(&spec, &as_json(text).unwrap());
            assert!(
                found.is_empty(),
                "{}, raw string {}: {found:?}\n{text}",
                source.display(),
                i + 1
            );
            checked += 1;
        }
    }
    assert!(
        checked >= 10,
        "only {checked} specs found in the tests' sources"
    );
}

/// Invalid specs, each of a kind the loader rejects: what a schema can say is wrong.
fn invalid_specs() -> Vec<(&'static str, String)> {
    let quarter = std::fs::read_to_string("specs/quarter_car.toml").unwrap();
    let replace = |from: &str, to: &str| {
        assert!(quarter.contains(from), "{from}");
        quarter.replacen(from, to, 1)
    };
    vec![
        ("an unknown key", replace("stiffness = ", "stifness = ")),
        (
            "an unknown section",
            format!("{quarter}\n[simulaton]\nspeed = 5.0\n"),
        ),
        (
            "a number where an expression goes",
            replace("stiffness = \"k_s\"", "stiffness = 5"),
        ),
        (
            "a string where a number goes",
            replace("value = 300", "value = \"300\""),
        ),
        (
            "a missing required key",
            replace("name = \"quarter_car\"", ""),
        ),
        (
            "an unknown scenario",
            format!("{quarter}\n[simulation]\nscenario = \"bumpy\"\n"),
        ),
        (
            "a negative speed",
            format!("{quarter}\n[simulation]\nspeed = -5.0\n"),
        ),
        ("a zero control weight", replace("f = 1e-3", "f = 0.0")),
        (
            "a negative robust limit",
            replace("limit = 0.25", "limit = -0.25"),
        ),
        (
            "a parameter range of three numbers",
            replace("m_s = [250, 400]", "m_s = [250, 300, 400]"),
        ),
        (
            "an unknown energy scenario",
            replace("energy_from = \"bump\"", "energy_from = \"pothole\""),
        ),
        (
            "a fault effectiveness of 1",
            replace("effectiveness = 0.5", "effectiveness = 1.0"),
        ),
    ]
}

#[test]
fn invalid_specs_fail_the_loader_and_the_schema() {
    let spec = validator(Document::Spec);
    for (what, text) in invalid_specs() {
        assert!(
            ridegen::spec::from_str(Path::new("invalid.toml"), &text).is_err(),
            "the loader accepts {what}"
        );
        let instance = as_json(&text).unwrap_or_else(|| panic!("{what}: not TOML"));
        assert!(!spec.is_valid(&instance), "the schema accepts {what}");
    }
}

/// A random change of a spec's structure, in the table met `at`-th (depth first, the file's
/// tables, inline tables and the tables of arrays of tables), at its `key`-th key.
#[derive(Debug, Clone)]
enum Change {
    /// A key no table has.
    AddKey { at: usize },
    /// Remove a key.
    RemoveKey { at: usize, key: usize },
    /// Rename a key to a near miss (a plural `s` added or dropped).
    RenameKey { at: usize, key: usize },
    /// Replace a value by one of another kind (or of the same kind, another value).
    ReplaceValue {
        at: usize,
        key: usize,
        by: Replacement,
    },
}

#[derive(Debug, Clone)]
enum Replacement {
    Number(f64),
    Integer(i64),
    Text(&'static str),
    Boolean,
    EmptyList,
    EmptyTable,
}

impl Replacement {
    fn value(&self) -> toml::Value {
        match self {
            Replacement::Number(v) => toml::Value::Float(*v),
            Replacement::Integer(v) => toml::Value::Integer(*v),
            Replacement::Text(t) => toml::Value::String((*t).to_string()),
            Replacement::Boolean => toml::Value::Boolean(true),
            Replacement::EmptyList => toml::Value::Array(Vec::new()),
            Replacement::EmptyTable => toml::Value::Table(toml::Table::new()),
        }
    }
}

fn change() -> impl Strategy<Value = Change> {
    let replacement = prop_oneof![
        prop::sample::select(vec![0.0, -1.0, 0.5, 2.0, 1e13, 1e-13]).prop_map(Replacement::Number),
        prop::sample::select(vec![0i64, -3, 7]).prop_map(Replacement::Integer),
        prop::sample::select(vec!["z_s", "bump", "x + 1", ""]).prop_map(Replacement::Text),
        Just(Replacement::Boolean),
        Just(Replacement::EmptyList),
        Just(Replacement::EmptyTable),
    ];
    let (at, key) = (any::<usize>(), any::<usize>());
    prop_oneof![
        at.prop_map(|at| Change::AddKey { at }),
        (at, key).prop_map(|(at, key)| Change::RemoveKey { at, key }),
        (at, key).prop_map(|(at, key)| Change::RenameKey { at, key }),
        (at, key, replacement).prop_map(|(at, key, by)| Change::ReplaceValue { at, key, by }),
    ]
}

/// The tables directly under a value: itself if it is one, the tables of an array.
fn child_tables(value: &mut toml::Value) -> Vec<&mut toml::Table> {
    match value {
        toml::Value::Table(t) => vec![t],
        toml::Value::Array(items) => items.iter_mut().filter_map(|i| i.as_table_mut()).collect(),
        _ => Vec::new(),
    }
}

fn count_tables(table: &mut toml::Table) -> usize {
    1 + table
        .iter_mut()
        .flat_map(|(_, v)| child_tables(v))
        .map(count_tables)
        .sum::<usize>()
}

/// Calls `f` on the table met `left`-th, depth first, parents before their children.
fn visit(table: &mut toml::Table, left: &mut usize, f: &mut Option<impl FnOnce(&mut toml::Table)>) {
    if *left == 0 {
        if let Some(f) = f.take() {
            f(table);
        }
        return;
    }
    *left -= 1;
    for (_, value) in table.iter_mut() {
        for child in child_tables(value) {
            visit(child, left, f);
            if f.is_none() {
                return;
            }
        }
    }
}

fn apply(text: &str, change: &Change) -> String {
    let mut root: toml::Table = toml::from_str(text).unwrap();
    let (at, key) = match change {
        Change::AddKey { at } => (*at, 0),
        Change::RemoveKey { at, key }
        | Change::RenameKey { at, key }
        | Change::ReplaceValue { at, key, .. } => (*at, *key),
    };
    let mut left = at % count_tables(&mut root);
    let mut edit = Some(|table: &mut toml::Table| {
        if let Change::AddKey { .. } = change {
            table.insert("colour".into(), toml::Value::String("red".into()));
            return;
        }
        let Some(name) = table.keys().nth(key % table.len().max(1)).cloned() else {
            return;
        };
        match change {
            Change::RemoveKey { .. } => {
                table.remove(&name);
            }
            Change::RenameKey { .. } => {
                let value = table.remove(&name).unwrap();
                let renamed = match name.strip_suffix('s') {
                    Some(singular) => singular.to_string(),
                    None => format!("{name}s"),
                };
                table.insert(renamed, value);
            }
            Change::ReplaceValue { by, .. } => {
                table.insert(name, by.value());
            }
            Change::AddKey { .. } => {}
        }
    });
    visit(&mut root, &mut left, &mut edit);
    toml::to_string(&root).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// The schema agrees with the loader on specs changed at random: what serde rejects
    /// (unknown, missing, misspelt keys; values of the wrong type) the schema rejects, and
    /// what the loader accepts as a whole the schema accepts (it is never stricter).
    #[test]
    fn the_schema_agrees_with_the_loader(
        file in prop::sample::select(vec![
            "specs/quarter_car.toml",
            "specs/half_car_pitch.toml",
            "specs/full_car_8dof_seat.toml",
        ]),
        change in change(),
    ) {
        thread_local! {
            static SPEC: jsonschema::Validator = validator(Document::Spec);
        }
        let text = apply(&std::fs::read_to_string(file).unwrap(), &change);
        let instance = as_json(&text).unwrap();
        let schema_accepts = SPEC.with(|v| v.is_valid(&instance));
        let deserializes = toml::from_str::<SpecFile>(&text).is_ok();
        let loads = ridegen::spec::from_str(Path::new(file), &text).is_ok();
        prop_assert!(
            deserializes || !schema_accepts,
            "serde rejects what the schema accepts:\n{text}"
        );
        prop_assert!(
            !loads || schema_accepts,
            "the schema rejects a spec the loader accepts: {:?}\n{text}",
            SPEC.with(|v| errors(v, &instance))
        );
    }
}

/// taplo, if there is one (see the module's documentation), and whether it must be there.
fn taplo() -> Option<PathBuf> {
    let required = std::env::var_os("CI").is_some() || std::env::var_os("RIDEGEN_TAPLO").is_some();
    let runs = |p: &Path| {
        Command::new(p)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    };
    let candidates: Vec<PathBuf> = match std::env::var_os("RIDEGEN_TAPLO") {
        Some(path) => vec![PathBuf::from(path)],
        None => vec![
            PathBuf::from("taplo"),
            PathBuf::from("target/taplo-venv/bin/taplo"),
        ],
    };
    let found = candidates.into_iter().find(|p| runs(p));
    match (&found, required) {
        (None, true) => panic!(
            "taplo is required here (CI or RIDEGEN_TAPLO is set) but none runs; `.ci/run` \
             installs it (python3 -m venv target/taplo-venv && target/taplo-venv/bin/pip \
             install taplo)"
        ),
        (None, false) => eprintln!(
            "taplo not found (RIDEGEN_TAPLO, PATH, target/taplo-venv/bin/taplo): the taplo \
             checks did not run"
        ),
        _ => {}
    }
    found
}

/// `taplo check` in `dir` (which has its own `.taplo.toml`, or none) on `files`, with an
/// explicit schema or without one; the exit status and what it printed.
fn taplo_check(taplo: &Path, dir: &Path, schema: Option<&Path>, files: &[&Path]) -> (bool, String) {
    let mut command = Command::new(std::path::absolute(taplo).unwrap_or(taplo.to_path_buf()));
    command.current_dir(dir).arg("check");
    if let Some(schema) = schema {
        let url = format!("file://{}", std::path::absolute(schema).unwrap().display());
        command.args(["--schema", &url]);
    }
    let output = command.args(files).output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    (output.status.success(), text)
}

#[test]
fn taplo_accepts_every_committed_file_and_rejects_the_invalid_specs() {
    let Some(taplo) = taplo() else { return };
    for (path, document) in committed_files() {
        let schema = match document {
            Document::Spec => GeneratedDoc::SpecSchema.path(),
            Document::Reference => GeneratedDoc::ReferenceSchema.path(),
        };
        let (ok, text) = taplo_check(&taplo, Path::new("."), Some(Path::new(schema)), &[&path]);
        assert!(ok, "{}: {text}", path.display());
    }
    let dir = tempfile::tempdir().unwrap();
    for (i, (what, text)) in invalid_specs().into_iter().enumerate() {
        let path = dir.path().join(format!("invalid_{i}.toml"));
        std::fs::write(&path, text).unwrap();
        let schema = std::path::absolute(GeneratedDoc::SpecSchema.path()).unwrap();
        let (ok, _) = taplo_check(&taplo, dir.path(), Some(&schema), &[&path]);
        assert!(!ok, "taplo accepts {what}");
    }
}

/// taplo finds the schema as an editor does, with no `--schema`: `.taplo.toml` associates the
/// schemas with the files of `specs/` (in a copy of the repository's layout, taplo accepts the
/// committed files and rejects an invalid spec put among them), and a `#:schema` directive
/// names it relative to the spec (as the README says).
#[test]
fn taplo_finds_the_schema_as_an_editor_does() {
    let Some(taplo) = taplo() else { return };
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("specs")).unwrap();
    std::fs::create_dir_all(dir.path().join("docs")).unwrap();
    std::fs::copy(".taplo.toml", dir.path().join(".taplo.toml")).unwrap();
    for doc in [GeneratedDoc::SpecSchema, GeneratedDoc::ReferenceSchema] {
        std::fs::copy(doc.path(), dir.path().join(doc.path())).unwrap();
    }
    let mut files = Vec::new();
    for (path, _) in committed_files() {
        std::fs::copy(&path, dir.path().join(&path)).unwrap();
        files.push(path);
    }
    let relative: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    // A reference file checked as a spec would fail (no [model]): the rules tell them apart.
    let (ok, text) = taplo_check(&taplo, dir.path(), None, &relative);
    assert!(ok, "{text}");
    for (what, text) in invalid_specs().into_iter().take(3) {
        let path = Path::new("specs/invalid.toml");
        std::fs::write(dir.path().join(path), text).unwrap();
        let (ok, _) = taplo_check(&taplo, dir.path(), None, &[path]);
        assert!(!ok, "taplo with .taplo.toml accepts {what}");
    }
    std::fs::remove_file(dir.path().join(".taplo.toml")).unwrap();
    let (what, text) = &invalid_specs()[0];
    let path = Path::new("specs/directive.toml");
    std::fs::write(dir.path().join(path), text).unwrap();
    let (ok, _) = taplo_check(&taplo, dir.path(), None, &[path]);
    assert!(ok, "without a schema, taplo checks only the TOML syntax");
    let directive = format!("#:schema ../{}\n{text}", GeneratedDoc::SpecSchema.path());
    std::fs::write(dir.path().join(path), directive).unwrap();
    let (ok, _) = taplo_check(&taplo, dir.path(), None, &[path]);
    assert!(!ok, "taplo with a #:schema directive accepts {what}");
}

/// The README explains and links `docs/spec.md` for the keys of a section; it does not keep a
/// hand-written copy of a section's key table (which drifts from the generated one): no table
/// in README.md has three or more rows whose first cell is a key of one `docs/spec.md` section.
#[test]
fn the_readme_does_not_copy_the_reference_tables() {
    let page = ridegen::spec::json_schema::markdown();
    let mut sections: Vec<(String, Vec<String>)> = Vec::new();
    for line in page.lines() {
        if let Some(header) = line.strip_prefix("### ") {
            sections.push((header.to_string(), Vec::new()));
        } else if let (Some((_, keys)), Some(row)) = (sections.last_mut(), line.strip_prefix("| `"))
            && let Some((key, _)) = row.split_once("` |")
        {
            keys.push(key.to_string());
        }
    }
    assert!(sections.len() > 10, "{} sections", sections.len());
    let readme = std::fs::read_to_string("README.md").unwrap();
    // Tables are runs of lines starting with `|` (indented ones too).
    let mut tables: Vec<Vec<&str>> = vec![Vec::new()];
    for line in readme.lines() {
        let cell = line.trim_start();
        if cell.starts_with('|') {
            tables.last_mut().unwrap().push(cell);
        } else if !tables.last().unwrap().is_empty() {
            tables.push(Vec::new());
        }
    }
    for table in &tables {
        let first_cells: Vec<&str> = table
            .iter()
            .filter_map(|row| row.strip_prefix("| `")?.split_once("` |").map(|(k, _)| k))
            .collect();
        // (The top level's keys are section names, which other tables name too.)
        for (header, keys) in sections.iter().filter(|(h, _)| h.starts_with("`[")) {
            let shared: Vec<&&str> = first_cells
                .iter()
                .filter(|k| keys.iter().any(|key| key == *k))
                .collect();
            assert!(
                shared.len() < 3,
                "README.md has a copy of the key table of {header} ({shared:?}); link \
                 docs/spec.md instead:\n{}",
                table.join("\n")
            );
        }
    }
}
