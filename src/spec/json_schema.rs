//! The JSON Schema of spec files and of reference files, and the reference page of every key
//! (`docs/spec.md`), all generated from the serde types the loader deserializes
//! ([`super::schema::SpecFile`], [`super::reference::ReferenceFile`]) by `schemars`.
//!
//! What comes from where: a key's description is its field's doc comment; its unit, example
//! and range are the field's `#[schemars(...)]` attributes (`extend("x-unit" = "m")`,
//! `example = ...`, `range(...)`); its default is the real one of the code (serde's default
//! of the field, or a constant of the module that applies it, e.g.
//! `document_defaults` in `sim/scenario.rs`); whether it is required, and that unknown keys
//! are refused, come from serde's own attributes (`default`, `deny_unknown_fields`). So a new
//! key or section is documented by deriving `JsonSchema` on its type, with
//! `#[schemars(with = "T")]` on a `toml::Spanned<T>` field (`with = "Expression"` for an
//! expression string), a doc comment and an example; the tests refuse a key without a
//! description or an example, and `docs/` that is not regenerated.
//!
//! The schemas are JSON Schema draft 07, the draft that taplo (Even Better TOML) reads. Besides
//! the standard keywords they carry a few of ridegen's own, which validators ignore and the
//! reference page reads: `x-unit` (a key's fixed unit), `x-ridegen-type: "expression"` (a
//! string in the expression language), `x-key` (what the keys of a table name → value name:
//! `control`, `coordinate`) and `x-default` (a default that depends on another key, in words).

use std::fmt::Write as _;

use schemars::Schema;
use schemars::generate::SchemaSettings;
use schemars::transform::{Transform, transform_subschemas};
use serde_json::{Map, Value};

use super::reference::ReferenceFile;
use super::schema::SpecFile;

/// The kinds of file ridegen reads whose keys it documents.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Document {
    /// A spec file (`ridegen derive SPEC`).
    Spec,
    /// A reference file of published equations (`[model] reference`, `audit --against`).
    Reference,
}

/// A file under `docs/` that is generated, with the command that regenerates it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeneratedDoc {
    /// `docs/spec.schema.json`.
    SpecSchema,
    /// `docs/reference.schema.json`.
    ReferenceSchema,
    /// `docs/spec.md`.
    Markdown,
}

impl GeneratedDoc {
    /// Every generated documentation file.
    pub const ALL: [GeneratedDoc; 3] = [
        GeneratedDoc::SpecSchema,
        GeneratedDoc::ReferenceSchema,
        GeneratedDoc::Markdown,
    ];

    /// Where it is committed, relative to the repository.
    pub fn path(self) -> &'static str {
        match self {
            GeneratedDoc::SpecSchema => "docs/spec.schema.json",
            GeneratedDoc::ReferenceSchema => "docs/reference.schema.json",
            GeneratedDoc::Markdown => "docs/spec.md",
        }
    }

    /// The command that writes it.
    pub fn command(self) -> String {
        let option = match self {
            GeneratedDoc::SpecSchema => "",
            GeneratedDoc::ReferenceSchema => " --reference",
            GeneratedDoc::Markdown => " --markdown",
        };
        format!("ridegen schema{option} --out {}", self.path())
    }

    /// Its content, as the command writes it.
    pub fn text(self) -> String {
        match self {
            GeneratedDoc::SpecSchema => schema_text(Document::Spec),
            GeneratedDoc::ReferenceSchema => schema_text(Document::Reference),
            GeneratedDoc::Markdown => markdown(),
        }
    }
}

/// The JSON Schema of a document.
pub fn json_schema(document: Document) -> Value {
    let mut settings = SchemaSettings::draft07();
    // First, so that the draft-07 transforms (a `$ref` alone in its object) see the result.
    settings.transforms.insert(0, Box::new(ForToml));
    let generator = settings.into_generator();
    let (schema, regenerate) = match document {
        Document::Spec => (
            generator.into_root_schema_for::<SpecFile>(),
            GeneratedDoc::SpecSchema,
        ),
        Document::Reference => (
            generator.into_root_schema_for::<ReferenceFile>(),
            GeneratedDoc::ReferenceSchema,
        ),
    };
    let mut value = schema.to_value();
    if let Some(object) = value.as_object_mut() {
        // What the file is first, then the keys: `$schema`, the banner (JSON has no comments;
        // `$comment` is the keyword for one), title and description, then the rest.
        object.insert("$comment".into(), banner(regenerate).into());
        let mut ordered = Map::new();
        for key in ["$schema", "$comment", "title", "description"] {
            if let Some(v) = object.remove(key) {
                ordered.insert(key.into(), v);
            }
        }
        ordered.append(object);
        *object = ordered;
    }
    value
}

/// The JSON Schema of a document as it is written: pretty-printed, newline-terminated.
pub fn schema_text(document: Document) -> String {
    let mut text = serde_json::to_string_pretty(&json_schema(document))
        .expect("a JSON value always serializes");
    text.push('\n');
    text
}

fn banner(doc: GeneratedDoc) -> String {
    format!(
        "Generated by `{}` from the types of src/spec/schema.rs and src/spec/reference.rs; \
         do not edit by hand.",
        doc.command()
    )
}

/// What schemars derives, shaped for TOML and for editors: TOML has no null (an optional key is
/// one that may be left out), so the `null` that schemars allows for an `Option` (and the
/// `null` default it records for it) is removed everywhere; and a description is a doc
/// comment's paragraphs, each on one line (editors show it as it is).
#[derive(Clone)]
struct ForToml;

impl Transform for ForToml {
    fn transform(&mut self, schema: &mut Schema) {
        if let Some(object) = schema.as_object_mut() {
            if let Some(Value::String(description)) = object.get_mut("description") {
                *description = one_line_paragraphs(description);
            }
            if object.get("default").is_some_and(Value::is_null) {
                object.remove("default");
            }
            if let Some(Value::Array(types)) = object.get_mut("type") {
                types.retain(|t| t != "null");
                if let [single] = types.as_slice() {
                    let single = single.clone();
                    object.insert("type".into(), single);
                }
            }
            let is_null = |v: &Value| v.get("type").is_some_and(|t| t == "null");
            if let Some(Value::Array(choices)) = object.get_mut("anyOf") {
                choices.retain(|c| !is_null(c));
                if let [Value::Object(single)] = choices.as_slice() {
                    let single = single.clone();
                    object.remove("anyOf");
                    for (key, value) in single {
                        object.entry(key).or_insert(value);
                    }
                }
            }
        }
        transform_subschemas(self, schema);
    }
}

/// A doc comment with the line breaks inside its paragraphs made spaces.
fn one_line_paragraphs(text: &str) -> String {
    text.split("\n\n")
        .map(|paragraph| {
            paragraph
                .split('\n')
                .map(str::trim)
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect::<Vec<_>>()
        .join("\n\n")
}

/// `docs/spec.md`: every key of a spec file and of a reference file, section by section.
pub fn markdown() -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "<!-- {} -->\n\n# Spec reference\n\n\
         Every key of a ridegen spec file and of a reference file (published equations to \
         audit against), generated from the types the loader reads, like the JSON Schemas \
         `docs/spec.schema.json` and `docs/reference.schema.json` (see the README, \"Spec \
         files\", for how an editor uses them). A key not listed is an error; so is a value of \
         another type.\n\n\
         Columns: *type* — `expression` is a string in the expression language (numbers, names, \
         `+ - * / ^`, `sin cos tan exp ln sqrt`, `der(x)`, `der(x, 2)`), a *table* is a TOML \
         table (a `[header]` or an inline `{{ ... }}`); *default* — the value used when the key \
         is left out (*required*: it cannot be; —: see the description); *unit* — the unit \
         the value is in, where it is fixed (the others are in the units the spec declares).",
        banner(GeneratedDoc::Markdown)
    );
    for (document, title) in [
        (Document::Spec, "Spec files"),
        (Document::Reference, "Reference files"),
    ] {
        let schema = json_schema(document);
        let _ = write!(out, "\n## {title}\n\n");
        if let Some(description) = schema.get("description").and_then(Value::as_str) {
            let _ = writeln!(out, "{}", description.replace("\n\n", " "));
        }
        let mut sections = Vec::new();
        let definitions = schema
            .get("definitions")
            .and_then(Value::as_object)
            .cloned()
            .unwrap_or_default();
        let walker = Walker {
            definitions: &definitions,
        };
        walker.table(
            &resolve(&schema, &definitions),
            Header::Top,
            None,
            None,
            &mut sections,
        );
        for section in sections {
            section.write(&mut out);
        }
    }
    out
}

/// Where a section's keys are written.
#[derive(Debug, Clone)]
enum Header {
    /// The top level of the file (no header).
    Top,
    /// `[path]`.
    Table(String),
    /// `[[path]]`.
    ArrayOfTables(String),
}

impl Header {
    /// The dotted path of the keys under this header.
    fn path(&self) -> Option<&str> {
        match self {
            Header::Top => None,
            Header::Table(p) | Header::ArrayOfTables(p) => Some(p),
        }
    }

    /// How the header is written.
    fn text(&self) -> String {
        match self {
            Header::Top => "top level".into(),
            Header::Table(p) => format!("`[{p}]`"),
            Header::ArrayOfTables(p) => format!("`[[{p}]]`"),
        }
    }

    fn child(&self, key: &str) -> String {
        match self.path() {
            Some(p) => format!("{p}.{key}"),
            None => key.to_string(),
        }
    }
}

/// One section of the reference page: a header and its keys.
struct Section {
    header: Header,
    description: String,
    rows: Vec<Row>,
}

/// One key.
struct Row {
    key: String,
    kind: String,
    default: String,
    unit: String,
    description: String,
    example: String,
}

impl Section {
    fn write(&self, out: &mut String) {
        let _ = write!(out, "\n### {}\n\n", self.header.text());
        if !self.description.is_empty() {
            let _ = write!(out, "{}\n\n", self.description.replace("\n\n", " "));
        }
        out.push_str("| key | type | default | unit | description | example |\n");
        out.push_str("|---|---|---|---|---|---|\n");
        for row in &self.rows {
            let _ = writeln!(
                out,
                "| `{}` | {} | {} | {} | {} | {} |",
                row.key,
                cell(&row.kind),
                cell(&row.default),
                cell(&row.unit),
                cell(&row.description),
                cell(&row.example),
            );
        }
    }
}

/// Text in a Markdown table cell: one line, no cell boundary.
fn cell(text: &str) -> String {
    text.replace('\n', " ").replace('|', "\\|")
}

/// Code in a Markdown table cell: a code span that the text's own backticks cannot end.
fn code(text: &str) -> String {
    if text.contains('`') {
        format!("`` {text} ``")
    } else {
        format!("`{text}`")
    }
}

/// A subschema with its `$ref` (alone, or as draft 07 writes one with siblings: the only
/// element of an `allOf`) replaced by the definition it names; the subschema's own keywords
/// (description, default, examples) take precedence.
fn resolve(schema: &Value, definitions: &Map<String, Value>) -> Map<String, Value> {
    let mut own = schema.as_object().cloned().unwrap_or_default();
    let target = match (own.remove("$ref"), own.get("allOf")) {
        (Some(Value::String(reference)), _) => Some(reference),
        (None, Some(Value::Array(all))) if all.len() == 1 => {
            let reference = all[0]
                .get("$ref")
                .and_then(Value::as_str)
                .map(str::to_owned);
            if reference.is_some() {
                own.remove("allOf");
            }
            reference
        }
        _ => None,
    };
    let Some(reference) = target else {
        return own;
    };
    let name = reference.rsplit('/').next().unwrap_or_default();
    let mut resolved = definitions
        .get(name)
        .map(|d| resolve(d, definitions))
        .unwrap_or_default();
    for (key, value) in own {
        // A field's doc comment describes the key; the type's describes the section.
        if key == "description" {
            resolved.insert("x-key-description".into(), value);
        } else {
            resolved.insert(key, value);
        }
    }
    resolved
}

/// What a (resolved) subschema describes.
enum Shape {
    /// A table with named keys.
    Table,
    /// An array of tables.
    ArrayOfTables(Map<String, Value>),
    /// A table of entries name → value, the value a table with named keys.
    MapOfTables(Map<String, Value>),
    /// Anything else: a value, an array of values, a table name → value.
    Value,
}

struct Walker<'a> {
    definitions: &'a Map<String, Value>,
}

impl Walker<'_> {
    fn shape(&self, schema: &Map<String, Value>) -> Shape {
        let resolved = |v: &Value| resolve(v, self.definitions);
        let is_table = |s: &Map<String, Value>| s.contains_key("properties");
        if is_table(schema) {
            return Shape::Table;
        }
        if let Some(items) = schema.get("items").map(resolved)
            && is_table(&items)
        {
            return Shape::ArrayOfTables(items);
        }
        if let Some(entries) = schema
            .get("additionalProperties")
            .filter(|v| v.is_object())
            .map(resolved)
            && is_table(&entries)
        {
            return Shape::MapOfTables(entries);
        }
        Shape::Value
    }

    /// The section of a table's keys, then the sections of its subtables, in key order. A
    /// table's keys are exemplified by `example` (one table, as the key that holds it gives
    /// it: a control for `[[controls]]`, not a coordinate) where it has them, else by their
    /// own examples.
    fn table(
        &self,
        schema: &Map<String, Value>,
        header: Header,
        key_description: Option<&str>,
        example: Option<&Value>,
        sections: &mut Vec<Section>,
    ) {
        // Under its header, a section says what the key holds (the field's doc comment), then
        // what one table is (the type's); the top level has the document's description
        // already.
        let mut description = Vec::new();
        if !matches!(header, Header::Top) {
            let own = schema.get("description").and_then(Value::as_str);
            for text in [key_description, own].into_iter().flatten() {
                if !text.is_empty() && !description.contains(&text) {
                    description.push(text);
                }
            }
        }
        let description = description.join(" ");
        let required: Vec<&str> = schema
            .get("required")
            .and_then(Value::as_array)
            .map(|r| r.iter().filter_map(Value::as_str).collect())
            .unwrap_or_default();
        let mut rows = Vec::new();
        let mut children = Vec::new();
        let properties = schema
            .get("properties")
            .and_then(Value::as_object)
            .cloned()
            .unwrap_or_default();
        for (key, property) in &properties {
            let property = resolve(property, self.definitions);
            let described = |s: &Map<String, Value>| {
                s.get("x-key-description")
                    .or(s.get("description"))
                    .and_then(Value::as_str)
                    .unwrap_or_default()
                    .to_string()
            };
            let own_example = property
                .get("examples")
                .and_then(Value::as_array)
                .and_then(|e| e.first());
            // A key that holds tables gets a section of its own, exemplified by one table of
            // its example: the example itself, its first element (an array of tables) or its
            // first entry (a table name → table).
            let (kind, child) = match self.shape(&property) {
                Shape::Table => {
                    let header = Header::Table(header.child(key));
                    let example = own_example.cloned();
                    (
                        format!("table, see {}", header.text()),
                        Some((header, property.clone(), example)),
                    )
                }
                Shape::ArrayOfTables(items) => {
                    let header = Header::ArrayOfTables(header.child(key));
                    let example = own_example.and_then(|e| e.as_array()?.first().cloned());
                    (
                        format!("array of tables, see {}", header.text()),
                        Some((header, items, example)),
                    )
                }
                Shape::MapOfTables(entries) => {
                    let name = entry_name(&property);
                    let header = Header::Table(format!("{}.<{name}>", header.child(key)));
                    let example = own_example.and_then(|e| e.as_object()?.values().next().cloned());
                    (
                        format!("table: {name} → table, see {}", header.text()),
                        Some((header, entries, example)),
                    )
                }
                Shape::Value => (self.value_type(&property), None),
            };
            let default = if required.contains(&key.as_str()) {
                "*required*".to_string()
            } else {
                default_text(&property)
            };
            let example = match &child {
                Some(_) => String::new(),
                None => example
                    .and_then(|table| table.get(key))
                    .or(own_example)
                    .map(|e| code(&format!("{key} = {}", toml_text(e))))
                    .unwrap_or_default(),
            };
            rows.push(Row {
                key: key.clone(),
                kind,
                default,
                unit: property
                    .get("x-unit")
                    .and_then(Value::as_str)
                    .unwrap_or_default()
                    .to_string(),
                description: described(&property),
                example,
            });
            if let Some((header, schema, example)) = child {
                children.push((header, schema, described(&property), example));
            }
        }
        sections.push(Section {
            header,
            description,
            rows,
        });
        for (header, schema, description, example) in children {
            self.table(
                &schema,
                header,
                Some(&description),
                example.as_ref(),
                sections,
            );
        }
    }

    /// The type of a value, in words: `number > 0`, `array of strings`, `table: control →
    /// number`.
    fn value_type(&self, schema: &Map<String, Value>) -> String {
        let mut text = match schema.get("type").and_then(Value::as_str) {
            _ if schema.get("x-ridegen-type").and_then(Value::as_str) == Some("expression") => {
                "expression".to_string()
            }
            Some("array") => {
                let items = schema
                    .get("items")
                    .map(|i| resolve(i, self.definitions))
                    .unwrap_or_default();
                // The items in the plural: `strings`, or `arrays of strings` for nested arrays.
                let item = self.value_type(&items);
                let items = match item.find("array of ") {
                    Some(at) => format!("{}arrays of {}", &item[..at], &item[at + 9..]),
                    None => format!("{item}s"),
                };
                let count = |key: &str| schema.get(key).and_then(Value::as_u64);
                match (count("minItems"), count("maxItems")) {
                    (Some(n), Some(m)) if n == m && n > 1 => format!("array of {n} {items}"),
                    (Some(1), _) => format!("non-empty array of {items}"),
                    (Some(n), _) if n > 1 => format!("array of {n} or more {items}"),
                    _ => format!("array of {items}"),
                }
            }
            Some("object") => {
                let entries = schema
                    .get("additionalProperties")
                    .map(|i| resolve(i, self.definitions))
                    .unwrap_or_default();
                format!(
                    "table: {} → {}",
                    entry_name(schema),
                    self.value_type(&entries)
                )
            }
            Some(other) => other.to_string(),
            // A choice of words (`role`, `kind`, `track`): the words themselves.
            None => schema
                .get("oneOf")
                .and_then(Value::as_array)
                .and_then(|options| {
                    options
                        .iter()
                        .map(|o| o.get("const").and_then(Value::as_str))
                        .map(|word| word.map(|w| format!("`\"{w}\"`")))
                        .collect::<Option<Vec<_>>>()
                })
                .map_or_else(|| "any".to_string(), |words| words.join(" | ")),
        };
        let bound = |keyword: &str| schema.get(keyword).and_then(Value::as_f64);
        let mut bounds = Vec::new();
        if let Some(v) = bound("exclusiveMinimum") {
            bounds.push(format!("> {v}"));
        }
        if let Some(v) = bound("minimum") {
            bounds.push(format!("≥ {v}"));
        }
        if let Some(v) = bound("maximum") {
            bounds.push(format!("≤ {v:e}"));
        }
        if let Some(v) = bound("exclusiveMaximum") {
            bounds.push(format!("< {v}"));
        }
        if !bounds.is_empty() {
            text = format!("{text} {}", bounds.join(", "));
        }
        if let Some(pattern) = schema.get("pattern").and_then(Value::as_str) {
            text = format!("{text} matching {}", code(pattern));
        }
        text
    }
}

/// What the keys of a table name → value are (`x-key`), for its type: `name`, `control`.
fn entry_name(schema: &Map<String, Value>) -> String {
    schema
        .get("x-key")
        .and_then(Value::as_str)
        .unwrap_or("name")
        .to_string()
}

/// The default of a key left out, as the reference page writes it.
fn default_text(schema: &Map<String, Value>) -> String {
    let entry_default = schema
        .get("additionalProperties")
        .and_then(|e| e.get("default"))
        .map(|d| {
            format!(
                " (a {} not named: {})",
                entry_name(schema),
                code(&toml_text(d))
            )
        });
    match (schema.get("default"), schema.get("x-default")) {
        (Some(default), _) => format!(
            "{}{}",
            code(&toml_text(default)),
            entry_default.unwrap_or_default()
        ),
        (None, Some(Value::String(words))) => words.clone(),
        // serde's default of a list of tables (`Vec<T>`, T not serializable) is not derived.
        _ if schema.get("type").is_some_and(|t| t == "array") => "none".to_string(),
        _ => "—".to_string(),
    }
}

/// A JSON value as TOML writes it (inline).
fn toml_text(value: &Value) -> String {
    match toml::Value::try_from(value) {
        Ok(v) => v.to_string(),
        // Only a null has no TOML form, and the schemas have none left (`ForToml`).
        Err(_) => value.to_string(),
    }
}
