//! The characters no spec (or reference file) may hold, anywhere: in a description, a unit, a
//! label, a name, an expression, a key, or a comment.
//!
//! Rejected, with the location of the character (exit code 2):
//!
//! * control characters (C0, DEL, C1) other than tab, line feed and carriage return: they
//!   drive terminals (ESC, BEL) and have no use in a description;
//! * the bidirectional controls (U+061C, U+200E, U+200F, U+202A–U+202E, U+2066–U+2069): they
//!   reorder how text is displayed, so that what a reviewer reads is not what the file says
//!   (the "Trojan Source" attack), and compilers reject them in generated code;
//! * the line and paragraph separators U+2028 and U+2029, line breaks that most tools do not
//!   show as such.
//!
//! Everything else is accepted, and every output escapes it for its own syntax
//! ([`crate::escape`]): tab and line breaks become spaces (or separate comment lines for the
//! model's description), other invisible characters (zero-width characters, private-use or
//! unassigned code points) are shown as `<U+XXXX>`.
//!
//! TOML decodes escapes (`"\u202E"`), so both the file's characters and every decoded key and
//! string are checked.

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::error::SpecError;
use super::source::SourceText;
use crate::escape::is_bidi_control;

/// Why the loader rejects `c`, if it does.
fn rejection(c: char) -> Option<&'static str> {
    if c.is_control() && !matches!(c, '\t' | '\n' | '\r') {
        Some(
            "a control character; expected visible text (tab and line breaks are the only \
             control characters a spec may hold)",
        )
    } else if is_bidi_control(c) {
        Some(
            "a bidirectional control, which reorders how text is displayed (Trojan Source); \
             expected text without it (right-to-left scripts display correctly without controls)",
        )
    } else if matches!(c, '\u{2028}' | '\u{2029}') {
        Some("a line or paragraph separator; expected `\\n` for a line break")
    } else {
        None
    }
}

/// The first character of `text` the loader rejects: its byte offset, the character and why.
fn first_rejected(text: &str) -> Option<(usize, char, &'static str)> {
    // Specs are nearly all ASCII: printable ASCII, tab and line breaks are passed over, and
    // only the other characters go through `rejection`.
    let mut start = 0;
    loop {
        let at = start + first_not_plain(&text.as_bytes()[start..])?;
        let c = text[at..].chars().next()?;
        if let Some(why) = rejection(c) {
            return Some((at, c, why));
        }
        start = at + c.len_utf8();
    }
}

/// The offset of the first byte that is not printable ASCII, a tab or a line break. Blocks
/// of 16 bytes are tested whole, without an early exit, which the compiler turns into vector
/// compares; the block that fails, and the tail, are searched byte by byte.
fn first_not_plain(bytes: &[u8]) -> Option<usize> {
    const BLOCK: usize = 16;
    // Without branches (`|`, not `||` or a `match`), so that a block's test vectorizes.
    let plain =
        |b: u8| (b.wrapping_sub(b' ') <= b'~' - b' ') | (b == b'\t') | (b == b'\n') | (b == b'\r');
    let mut offset = 0;
    for block in bytes.chunks_exact(BLOCK) {
        if !block.iter().fold(true, |all, &b| all & plain(b)) {
            break;
        }
        offset += BLOCK;
    }
    let in_rest = bytes[offset..].iter().position(|&b| !plain(b))?;
    Some(offset + in_rest)
}

fn error(source: &SourceText, offset: usize, c: char, why: &str) -> SpecError {
    SpecError::Text {
        location: source.location(offset),
        message: format!("character U+{:04X} is not allowed: it is {why}", c as u32),
    }
}

/// The first rejected character of the file, if any: in its raw text, or in a key or string
/// of the parsed `tree` once TOML escapes are decoded.
pub(crate) fn check(source: &SourceText, tree: &DeTable<'_>) -> Option<SpecError> {
    let raw = first_rejected(source.text());
    let mut decoded = None;
    check_table(source, tree, &mut decoded);
    [raw, decoded]
        .into_iter()
        .flatten()
        .min_by_key(|(offset, _, _)| *offset)
        .map(|(offset, c, why)| error(source, offset, c, why))
}

type Found = Option<(usize, char, &'static str)>;

/// Keeps in `found` the rejected character that comes first in the file.
fn check_string(source: &SourceText, text: &str, span: std::ops::Range<usize>, found: &mut Found) {
    if let Some((byte, c, why)) = first_rejected(text) {
        let index = text[..byte].chars().count();
        let offset = source.offset_in_string(span, index);
        if found.is_none_or(|(first, _, _)| offset < first) {
            *found = Some((offset, c, why));
        }
    }
}

fn check_table(source: &SourceText, table: &DeTable<'_>, found: &mut Found) {
    for (key, value) in table {
        check_string(source, key.get_ref(), key.span(), found);
        check_value(source, value, found);
    }
}

fn check_value(source: &SourceText, value: &Spanned<DeValue<'_>>, found: &mut Found) {
    match value.get_ref() {
        DeValue::String(text) => check_string(source, text, value.span(), found),
        DeValue::Array(items) => {
            for item in items {
                check_value(source, item, found);
            }
        }
        DeValue::Table(table) => check_table(source, table, found),
        DeValue::Integer(_) | DeValue::Float(_) | DeValue::Boolean(_) | DeValue::Datetime(_) => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The byte-wise scan finds the character, and the offset, that a scan of every
        /// character finds.
        #[test]
        fn the_scan_finds_the_first_rejected_character(
            text in "[a-z \\t\\n\\r\\x00-\\x1f\\x7f\u{80}-\u{a0}é\u{200b}\u{200e}\u{2028}\u{202e}]{0,80}"
        ) {
            let every_character = text
                .char_indices()
                .find_map(|(offset, c)| rejection(c).map(|why| (offset, c, why)));
            prop_assert_eq!(first_rejected(&text), every_character);
        }
    }
}
