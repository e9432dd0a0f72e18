//! The seal of a generated file: its last line, a comment `ridegen-digest: HEX` holding the
//! FNV-1a 64 digest of everything before it. A file whose seal matches is exactly what
//! ridegen wrote; one whose seal does not was changed by someone since, and is theirs: it is
//! never overwritten nor removed (see [`super::sync`]). The banner on the first line says
//! whose file it is; the seal says whether it is still as written.
//!
//! The digest is not a signature: it catches edits, not forgeries (a file that forges a
//! seal asks to be regenerated).

use std::path::Path;

use super::designs::digest;

/// The word before the digest on a seal line.
pub const SEAL_MARKER: &str = "ridegen-digest:";

/// What a file's last line says about it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Seal {
    /// The seal matches: the file is as ridegen wrote it.
    Intact,
    /// The seal does not match: the file was changed since.
    Broken,
    /// No seal (a file of a ridegen from before seals, or not ridegen's at all).
    Absent,
}

/// The comment openings and closings of the seal line, by file extension.
const STYLES: &[(&[&str], &str, &str)] = &[
    (&["c", "h"], "/* ", " */"),
    (&["rs"], "// ", ""),
    (&["m"], "% ", ""),
    (&[], "# ", ""),
];

/// The seal line for the digest `hex` in the comment syntax of `style`.
fn line_of(style: &(&[&str], &str, &str), hex: &str) -> String {
    let (_, open, close) = style;
    format!("{open}{SEAL_MARKER} {hex}{close}\n")
}

/// The comment that holds the seal in a file of this name's language (`#` for others).
fn seal_line(path: &Path, hex: &str) -> String {
    let extension = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    let style = STYLES
        .iter()
        .find(|(extensions, _, _)| extensions.contains(&extension))
        .unwrap_or(&STYLES[STYLES.len() - 1]);
    line_of(style, hex)
}

/// `contents` (newline-terminated) with its seal appended as the last line.
pub(crate) fn sealed(path: &Path, mut contents: String) -> String {
    if !contents.is_empty() && !contents.ends_with('\n') {
        contents.push('\n');
    }
    let line = seal_line(path, &digest(contents.as_bytes()));
    contents.push_str(&line);
    contents
}

/// Whether `text`'s seal matches what precedes it: its last line is exactly the seal line,
/// in one of the comment syntaxes, of the digest of everything before it. A seal that is not
/// on the last line (lines were added after it) is broken; only a text without any is
/// unsealed.
pub fn seal_of(text: &str) -> Seal {
    let Some(marker) = text.rfind(SEAL_MARKER) else {
        return Seal::Absent;
    };
    let start = text[..marker].rfind('\n').map_or(0, |i| i + 1);
    let hex = digest(&text.as_bytes()[..start]);
    let last = &text[start..];
    if STYLES.iter().any(|style| last == line_of(style, &hex)) {
        Seal::Intact
    } else {
        Seal::Broken
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn each_language_comments_its_seal() {
        for (name, opening) in [
            ("a.c", "/* "),
            ("a.h", "/* "),
            ("a.rs", "// "),
            ("a.m", "% "),
            ("a.toml", "# "),
        ] {
            let text = sealed(Path::new(name), "x = 1\n".to_string());
            let last = text.lines().last().unwrap();
            assert!(last.starts_with(opening), "{name}: {last}");
            assert_eq!(seal_of(&text), Seal::Intact, "{name}");
        }
        assert_eq!(seal_of("no seal\n"), Seal::Absent);
        // A line added after the seal breaks it (it is no longer the last line).
        let mut text = sealed(Path::new("a.c"), "int x;\n".to_string());
        text.push_str("/* mine */\n");
        assert_eq!(seal_of(&text), Seal::Broken);
        assert_eq!(seal_of(""), Seal::Absent);
    }

    proptest! {
        /// A sealed text is intact; changing any one byte before the seal breaks it, and so
        /// does changing a digit of the seal.
        #[test]
        fn any_edit_breaks_the_seal(body in "[ -~\n]{0,200}", at in any::<prop::sample::Index>(),
                                    byte in 32u8..127) {
            let text = sealed(Path::new("f.c"), body);
            prop_assert_eq!(seal_of(&text), Seal::Intact);
            let position = at.index(text.len());
            let mut bytes = text.clone().into_bytes();
            prop_assume!(bytes[position] != byte && bytes[position] != b'\n');
            bytes[position] = byte;
            let edited = String::from_utf8(bytes).unwrap();
            prop_assert_ne!(seal_of(&edited), Seal::Intact, "edit at {}", position);
        }
    }
}
