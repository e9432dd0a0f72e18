//! Properties of `SourceText::offset_in_string` on strings written by the TOML serializer,
//! which chooses basic, literal or multi-line strings and escapes as it sees fit.

use proptest::prelude::*;
use ridegen::spec::SourceText;

/// Parses `x = <string>` and returns the source, the span of the string and its content.
fn written(content: &str) -> (SourceText, std::ops::Range<usize>, String) {
    let mut table = toml::Table::new();
    table.insert("x".into(), toml::Value::String(content.into()));
    let text = toml::to_string(&table).unwrap();
    #[derive(serde::Deserialize)]
    struct Doc {
        x: toml::Spanned<String>,
    }
    let doc: Doc = toml::from_str(&text).unwrap();
    assert_eq!(doc.x.get_ref(), content, "round trip of {text:?}");
    (
        SourceText::new("p.toml", text),
        doc.x.span(),
        content.to_string(),
    )
}

proptest! {
    #[test]
    fn each_character_maps_to_itself_or_to_its_escape(content in "[^\r]{0,40}") {
        let (source, span, content) = written(&content);
        let mut previous = span.start;
        for (i, c) in content.chars().enumerate() {
            let offset = source.offset_in_string(span.clone(), i);
            prop_assert!(offset > previous || (i == 0 && offset > span.start),
                "offsets increase: {i} in {:?}", source.text());
            prop_assert!(offset < span.end);
            let at = source.text()[offset..].chars().next().unwrap();
            prop_assert!(at == c || at == '\\',
                "character {i} ({c:?}) maps to {at:?} in {:?}", source.text());
            previous = offset;
        }
        // Past the end: the closing delimiter.
        let end = source.offset_in_string(span.clone(), content.chars().count());
        let closing = &source.text()[end..span.end];
        prop_assert!(["\"", "'", "\"\"\"", "'''"].contains(&closing),
            "end maps to {closing:?} in {:?}", source.text());
        // Locations never panic and stay on the string's lines.
        let line = source.location(end).line;
        prop_assert!(line >= source.location(span.start).line);
    }
}

#[test]
fn the_serializer_exercises_every_string_kind() {
    let mut kinds = std::collections::BTreeSet::new();
    for content in [
        "plain",
        "with \"quotes\"",
        "it's",
        "two\nlines",
        "tab\there",
        "both ' and \"\n",
        "\u{1}",
    ] {
        let (source, span, _) = written(content);
        let raw = &source.text()[span];
        let kind = ["\"\"\"", "'''", "\"", "'"]
            .into_iter()
            .find(|d| raw.starts_with(d))
            .unwrap();
        kinds.insert(kind);
    }
    // The serializer never writes multi-line literal strings; the unit tests of `source.rs`
    // cover that kind.
    for kind in ["\"", "'", "\"\"\""] {
        assert!(kinds.contains(kind), "{kind} not among {kinds:?}");
    }
}
