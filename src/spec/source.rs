//! The text of a spec file and the mapping from byte offsets to line and column.
//!
//! Every position ridegen reports is a [`Location`]: file, 1-based line, 1-based column counted in
//! characters (not bytes), so that `file:line:column` opens the right place in an editor.
//!
//! Expression strings are [`toml::Spanned`] values whose span covers the whole TOML string,
//! quotes included. [`SourceText::offset_in_string`] turns "character *n* of the expression" into
//! a byte offset of the file, so that a parse error inside an expression points at the offending
//! character.

use std::fmt;
use std::ops::Range;

/// A position in a file: 1-based line and 1-based column (counted in characters).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Location {
    /// The file name as given to the loader (e.g. `specs/quarter_car.toml`).
    pub file: String,
    /// Line, starting at 1.
    pub line: usize,
    /// Column, starting at 1, counted in characters.
    pub column: usize,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.column)
    }
}

/// The text of a file, its name, and the byte offset at which each line starts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SourceText {
    name: String,
    text: String,
    /// Byte offset of the first character of each line; `line_starts[0] == 0`.
    line_starts: Vec<usize>,
}

impl SourceText {
    /// Wraps the text of a file; `name` is what error messages print as the file.
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Self {
        let text = text.into();
        let line_starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        SourceText {
            name: name.into(),
            text,
            line_starts,
        }
    }

    /// The file name used in locations.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The whole text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The location of a byte offset. Offsets past the end map to the end of the text; an offset
    /// inside a multi-byte character maps to that character.
    pub fn location(&self, byte_offset: usize) -> Location {
        let offset = floor_char_boundary(&self.text, byte_offset.min(self.text.len()));
        // The last line whose start is <= offset; line_starts[0] == 0 so this is at least 1.
        let line = self.line_starts.partition_point(|&start| start <= offset);
        let line_start = self.line_starts[line - 1];
        let column = self.text[line_start..offset].chars().count() + 1;
        Location {
            file: self.name.clone(),
            line,
            column,
        }
    }

    /// The text of a 1-based line, without its line ending; empty if there is no such line.
    pub fn line_text(&self, line: usize) -> &str {
        let Some(&start) = line.checked_sub(1).and_then(|i| self.line_starts.get(i)) else {
            return "";
        };
        let end = self
            .line_starts
            .get(line)
            .copied()
            .unwrap_or(self.text.len());
        self.text[start..end].trim_end_matches(['\n', '\r'])
    }

    /// The byte offset in the file of character `char_index` of the *content* of a TOML string
    /// whose span (quotes included) is `span`, as [`toml::Spanned`] gives it.
    ///
    /// Handles all four TOML string kinds — basic `"..."`, literal `'...'`, and their multi-line
    /// forms `"""..."""` and `'''...'''` (whose newline right after the opening quotes is not
    /// content) — and bare keys (no quotes, as map keys of `[definitions]` usually are).
    ///
    /// In literal strings and bare keys the mapping is exact. In basic strings each escape
    /// (`\n`, `\"`, `\u00e9`, ...) counts as the one character it stands for and maps to its
    /// backslash, and a line-ending backslash counts as nothing; that is exact too, except that a
    /// CRLF line ending inside a multi-line string is taken as one character (most parsers
    /// normalise it to `\n`), so positions after it may be off by one. A `char_index` at or past
    /// the end of the content maps to the closing quote (where "unexpected end of expression"
    /// belongs). A span that does not lie in the text is clamped into it.
    pub fn offset_in_string(&self, span: Range<usize>, char_index: usize) -> usize {
        let end = floor_char_boundary(&self.text, span.end.min(self.text.len()));
        let start = floor_char_boundary(&self.text, span.start.min(end));
        let raw = &self.text[start..end];

        let (delimiter, basic) = if raw.starts_with("\"\"\"") {
            ("\"\"\"", true)
        } else if raw.starts_with("'''") {
            ("'''", false)
        } else if raw.starts_with('"') {
            ("\"", true)
        } else if raw.starts_with('\'') {
            ("'", false)
        } else {
            // A bare key: the span is the content itself.
            return start + prefix_len(raw, char_index);
        };
        let multi_line = delimiter.len() == 3;

        let mut content_start = start + delimiter.len();
        if multi_line {
            let rest = &self.text[content_start..end];
            if rest.starts_with("\r\n") {
                content_start += 2;
            } else if rest.starts_with('\n') {
                content_start += 1;
            }
        }
        // The closing delimiter, if the span really ends with one.
        let content_end = if end - content_start >= delimiter.len()
            && self.text[content_start..end].ends_with(delimiter)
        {
            end - delimiter.len()
        } else {
            end
        };
        let content = &self.text[content_start..content_end];

        if !basic {
            return content_start + prefix_len(content, char_index);
        }

        // Basic string: walk the source, counting decoded characters.
        let bytes = content.as_bytes();
        let mut position = 0; // byte position in `content`
        let mut decoded = 0; // decoded characters before `position`
        while position < content.len() {
            let at_escape = bytes[position] == b'\\';
            if at_escape && is_line_ending_backslash(&content[position + 1..]) {
                // Line-ending backslash: it and all following whitespace and newlines vanish.
                position += 1;
                position += content[position..]
                    .find(|c: char| !c.is_whitespace())
                    .unwrap_or(content.len() - position);
                continue;
            }
            if decoded == char_index {
                return content_start + position;
            }
            let width = if at_escape {
                escape_len(&content[position..])
            } else if content[position..].starts_with("\r\n") {
                2
            } else {
                content[position..].chars().next().map_or(1, char::len_utf8)
            };
            position = (position + width).min(content.len());
            decoded += 1;
        }
        content_start + position
    }
}

/// Byte length of the first `n` characters of `s` (all of `s` if it has fewer).
fn prefix_len(s: &str, n: usize) -> usize {
    s.char_indices().nth(n).map_or(s.len(), |(i, _)| i)
}

/// Whether the text after a backslash is only spaces/tabs up to a newline (TOML's
/// line-ending backslash in multi-line basic strings).
fn is_line_ending_backslash(after: &str) -> bool {
    let trimmed = after.trim_start_matches([' ', '\t']);
    trimmed.starts_with('\n') || trimmed.starts_with("\r\n")
}

/// Byte length of the escape sequence at the start of `s` (which starts with a backslash).
fn escape_len(s: &str) -> usize {
    let hex_digits = match s.as_bytes().get(1) {
        Some(b'x') => 2,
        Some(b'u') => 4,
        Some(b'U') => 8,
        Some(_) => {
            return 1 + s[1..].chars().next().map_or(0, char::len_utf8);
        }
        None => return 1,
    };
    let digits = s[2..]
        .bytes()
        .take(hex_digits)
        .take_while(u8::is_ascii_hexdigit)
        .count();
    2 + digits
}

/// The largest char boundary of `s` that is `<= index` (`index <= s.len()`).
fn floor_char_boundary(s: &str, mut index: usize) -> usize {
    while !s.is_char_boundary(index) {
        index -= 1;
    }
    index
}

#[cfg(test)]
mod tests {
    use super::*;

    fn loc(source: &SourceText, offset: usize) -> (usize, usize) {
        let l = source.location(offset);
        (l.line, l.column)
    }

    #[test]
    fn locations_are_one_based_and_count_characters() {
        let s = SourceText::new("f.toml", "ab\nφψx\n\nz");
        assert_eq!(loc(&s, 0), (1, 1));
        assert_eq!(loc(&s, 2), (1, 3)); // the newline itself
        assert_eq!(loc(&s, 3), (2, 1));
        assert_eq!(loc(&s, 5), (2, 2)); // after 'φ' (2 bytes)
        assert_eq!(loc(&s, 7), (2, 3)); // 'x'
        assert_eq!(loc(&s, 9), (3, 1)); // empty line
        assert_eq!(loc(&s, 10), (4, 1));
        assert_eq!(loc(&s, 11), (4, 2)); // end of text
        assert_eq!(loc(&s, 1000), (4, 2)); // clamped
        assert_eq!(loc(&s, 4), (2, 1)); // inside 'φ': that character
        assert_eq!(s.location(7).to_string(), "f.toml:2:3");
    }

    #[test]
    fn line_text_strips_line_endings() {
        let s = SourceText::new("f", "one\r\ntwo\nthree");
        assert_eq!(s.line_text(1), "one");
        assert_eq!(s.line_text(2), "two");
        assert_eq!(s.line_text(3), "three");
        assert_eq!(s.line_text(0), "");
        assert_eq!(s.line_text(4), "");
    }

    /// The span of the first occurrence of `needle` in the text.
    fn span_of(s: &SourceText, needle: &str) -> Range<usize> {
        let start = s.text().find(needle).expect("needle in text");
        start..start + needle.len()
    }

    /// The character at the mapped offset.
    fn char_at(s: &SourceText, span: Range<usize>, index: usize) -> char {
        let offset = s.offset_in_string(span, index);
        s.text()[offset..].chars().next().unwrap()
    }

    #[test]
    fn basic_string_maps_past_the_opening_quote() {
        let s = SourceText::new("f", "x = \"a + b*c\"\n");
        let span = span_of(&s, "\"a + b*c\"");
        assert_eq!(char_at(&s, span.clone(), 0), 'a');
        assert_eq!(char_at(&s, span.clone(), 4), 'b');
        assert_eq!(char_at(&s, span.clone(), 6), 'c');
        // Past the end: the closing quote.
        assert_eq!(s.offset_in_string(span.clone(), 7), span.end - 1);
        assert_eq!(s.offset_in_string(span.clone(), 99), span.end - 1);
        assert_eq!(s.location(s.offset_in_string(span, 4)).column, 10);
    }

    #[test]
    fn literal_string_is_exact_even_with_backslashes() {
        let s = SourceText::new("f", "x = 'a\\n + φ*b'\n");
        let span = span_of(&s, "'a\\n + φ*b'");
        assert_eq!(char_at(&s, span.clone(), 1), '\\');
        assert_eq!(char_at(&s, span.clone(), 2), 'n');
        assert_eq!(char_at(&s, span.clone(), 6), 'φ');
        assert_eq!(char_at(&s, span.clone(), 8), 'b');
        assert_eq!(s.location(s.offset_in_string(span, 8)).column, 14);
    }

    #[test]
    fn basic_string_escapes_count_as_one_character() {
        // Content decodes to: a " b é c
        let s = SourceText::new("f", r#"x = "a\"b\u00e9c""#);
        let span = span_of(&s, r#""a\"b\u00e9c""#);
        assert_eq!(char_at(&s, span.clone(), 0), 'a');
        assert_eq!(char_at(&s, span.clone(), 1), '\\'); // the escape \" maps to its backslash
        assert_eq!(char_at(&s, span.clone(), 2), 'b');
        assert_eq!(char_at(&s, span.clone(), 3), '\\'); // \u00e9
        assert_eq!(char_at(&s, span.clone(), 4), 'c');
        assert_eq!(s.offset_in_string(span.clone(), 5), span.end - 1);
    }

    #[test]
    fn multi_line_strings_skip_the_first_newline() {
        let s = SourceText::new("f", "x = \"\"\"\nab \\\n   cd\"\"\"\ny = '''\nuv'''\n");
        let span = span_of(&s, "\"\"\"\nab \\\n   cd\"\"\"");
        assert_eq!(char_at(&s, span.clone(), 0), 'a');
        assert_eq!(char_at(&s, span.clone(), 2), ' ');
        // The line-ending backslash and the indentation vanish: "ab cd".
        assert_eq!(char_at(&s, span.clone(), 3), 'c');
        assert_eq!(s.location(s.offset_in_string(span.clone(), 3)).line, 3);
        assert_eq!(s.offset_in_string(span.clone(), 5), span.end - 3);

        let span = span_of(&s, "'''\nuv'''");
        assert_eq!(char_at(&s, span.clone(), 1), 'v');
        assert_eq!(s.location(s.offset_in_string(span, 0)).line, 5);
    }

    #[test]
    fn bare_keys_map_directly() {
        let s = SourceText::new("f", "[definitions]\nz_1 = \"x\"\n");
        let span = span_of(&s, "z_1");
        assert_eq!(char_at(&s, span.clone(), 2), '1');
        assert_eq!(s.offset_in_string(span.clone(), 3), span.end);
    }

    #[test]
    fn bad_spans_are_clamped() {
        let s = SourceText::new("f", "x = \"ab\"");
        assert_eq!(s.offset_in_string(100..200, 0), s.text().len());
        #[allow(clippy::reversed_empty_ranges)]
        let reversed = 5..3;
        assert_eq!(s.offset_in_string(reversed, 0), 3);
    }
}
