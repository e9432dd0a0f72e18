//! Free text in every file and on the terminal: the one escaping function per target.
//!
//! Descriptions, units, labels, file paths and error messages come from the user and land in
//! generated C, Rust, MATLAB and TOML (as comments), in LaTeX, Markdown and HTML documents,
//! and on the terminal. Each target has one function here, and nothing else in ridegen writes
//! free text into an output. All of them start from the same allow-list ([`is_printable`]):
//! a character is kept when it is visible text — not a control character (C0, DEL, C1), not a
//! format character (the bidirectional controls of Trojan Source, zero-width characters, the
//! BOM), not a line or paragraph separator, not private-use or unassigned — and shown as
//! `<U+XXXX>` otherwise, so nothing invisible or terminal-driving passes through. Line breaks
//! and tabs become spaces (free text is one line in every target; [`lines`] splits a
//! multi-line description first). Then each target neutralizes its own syntax: comment
//! terminators for the code targets, every special character for LaTeX, Markdown and HTML.
//!
//! The spec loader rejects the worst of these characters before any of this runs (see
//! `crate::spec`); this module is what makes the outputs safe whatever text reaches them —
//! a path, an error message quoting the input, a description set by a library caller.

use unicode_properties::{GeneralCategory, UnicodeGeneralCategory};

/// Whether `c` is visible text that every target may carry as it is (before that target's
/// own escaping): not a control, format, separator, surrogate, private-use or unassigned
/// character. Spaces (U+0020 and the other space separators) are printable.
pub fn is_printable(c: char) -> bool {
    // ASCII without a table search (reports are nearly all ASCII): its only characters outside
    // the allow-list are the controls (C0 and DEL); a test checks all 128 against the table.
    if c.is_ascii() {
        return !c.is_ascii_control();
    }
    is_printable_category(c.general_category())
}

/// Whether characters of `category` are visible text (see [`is_printable`]).
fn is_printable_category(category: GeneralCategory) -> bool {
    !matches!(
        category,
        GeneralCategory::Control
            | GeneralCategory::Format
            | GeneralCategory::LineSeparator
            | GeneralCategory::ParagraphSeparator
            | GeneralCategory::Surrogate
            | GeneralCategory::PrivateUse
            | GeneralCategory::Unassigned
    )
}

/// Whether `c` reorders how text is displayed: the bidirectional embedding, override and
/// isolate controls and the implicit marks (what gcc's `-Wbidi-chars=any` and Rust's
/// `text_direction_codepoint_in_*` lints look for).
pub fn is_bidi_control(c: char) -> bool {
    matches!(
        c,
        '\u{061C}' | '\u{200E}' | '\u{200F}' | '\u{202A}'..='\u{202E}' | '\u{2066}'..='\u{2069}'
    )
}

/// How a character outside the allow-list is shown.
fn code_point(c: char) -> String {
    format!("<U+{:04X}>", c as u32)
}

/// `text` on one line of visible characters: each line break (`\r\n`, `\r`, `\n`) and tab
/// becomes a space, every other character outside [`is_printable`] is shown as `<U+XXXX>`.
/// The base of every target below.
pub fn printable_line(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\r' => {
                chars.next_if_eq(&'\n');
                out.push(' ');
            }
            '\n' | '\t' => out.push(' '),
            c if is_printable(c) => out.push(c),
            c => out.push_str(&code_point(c)),
        }
    }
    out
}

/// The lines of a multi-line text (split at `\r\n`, `\r` and `\n`), for targets that keep a
/// description's line structure; each line still goes through a target function. An empty
/// text has no lines.
pub fn lines(text: &str) -> Vec<&str> {
    if text.is_empty() {
        return Vec::new();
    }
    text.split('\n')
        .flat_map(|line| line.strip_suffix('\r').unwrap_or(line).split('\r'))
        .collect()
}

/// Pushes `c`, first separating it with a space from the previous character where the pair
/// would form one of `pairs` (two-character sequences the target gives a meaning).
fn push_separated(out: &mut String, c: char, pairs: &[(char, char)]) {
    if let Some(previous) = out.chars().next_back()
        && pairs.contains(&(previous, c))
    {
        out.push(' ');
    }
    out.push(c);
}

/// Text inside a C block comment `/* … */` (and safe in a `//` comment): one printable line,
/// with `*/` and `/*` broken apart (the first ends the comment, the second is
/// `-Wcomment`) and `??` too (C99 trigraphs: `??/` is a backslash). The caller keeps a space
/// or a letter between this text and a `*` or `/` of its own.
pub fn c_comment(text: &str) -> String {
    const PAIRS: &[(char, char)] = &[('*', '/'), ('/', '*'), ('?', '?')];
    let mut out = String::with_capacity(text.len());
    for c in printable_line(text).chars() {
        push_separated(&mut out, c, PAIRS);
    }
    out
}

/// Text inside a Rust line or doc comment (`//`, `//!`, `///`): one printable line, so it
/// cannot end the comment, and without the bidirectional controls rustc denies. Rust comments
/// have no other terminator.
pub fn rust_comment(text: &str) -> String {
    printable_line(text)
}

/// Text inside a MATLAB/Octave `%` comment: one printable line (a line break would end the
/// comment and make the rest code). Block-comment markers `%{` and `%}` only count alone on
/// their line, and every comment ridegen writes starts with `%` and a space before the text.
pub fn matlab_comment(text: &str) -> String {
    printable_line(text)
}

/// Text inside a TOML `#` comment: one printable line (TOML forbids control characters in
/// comments, and a line break would end it).
pub fn toml_comment(text: &str) -> String {
    printable_line(text)
}

/// A word of a POSIX shell command line (the `Regenerate:` command in banners): as it is when
/// it only has characters no shell treats specially, else in single quotes. The result is
/// still free text for the comment it goes into.
pub fn shell_word(text: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "_-./:@%+=,".contains(c);
    if !text.is_empty() && text.chars().all(plain) {
        text.to_string()
    } else {
        format!("'{}'", text.replace('\'', r"'\''"))
    }
}

/// Text in a LaTeX document (text mode): one printable line with every character LaTeX gives
/// a meaning escaped (`\ { } $ & # ^ _ % ~`, and `< > |`, which the default font encoding
/// prints as other glyphs), so no command, comment, alignment tab or group can come from it.
/// Other characters are kept; non-ASCII text needs a UTF-8 LaTeX (the default since 2018).
pub fn latex_text(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in printable_line(text).chars() {
        match c {
            '\\' => out.push_str(r"\textbackslash{}"),
            '{' | '}' | '$' | '&' | '#' | '_' | '%' => {
                out.push('\\');
                out.push(c);
            }
            '^' => out.push_str(r"\textasciicircum{}"),
            '~' => out.push_str(r"\textasciitilde{}"),
            '<' => out.push_str(r"\textless{}"),
            '>' => out.push_str(r"\textgreater{}"),
            '|' => out.push_str(r"\textbar{}"),
            c => out.push(c),
        }
    }
    out
}

/// The ASCII punctuation that Markdown (CommonMark with GitHub's tables, strikethrough and
/// `$` math) gives a meaning somewhere: emphasis, code, links and images, raw HTML, entities,
/// headings, lists, table cells, math. (CommonMark allows a backslash before any ASCII
/// punctuation; the others are left alone for readability.)
const MARKDOWN_SPECIAL: &str = "\\`*_{}[]()<>#+-.!|~&$^=";

/// Text in a Markdown document (a paragraph, heading or table cell): one printable line with
/// every `MARKDOWN_SPECIAL` character backslash-escaped, so no markup, link, raw HTML,
/// entity, math or table cell boundary can come from it.
pub fn markdown_text(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in printable_line(text).chars() {
        if MARKDOWN_SPECIAL.contains(c) {
            out.push('\\');
        }
        out.push(c);
    }
    out
}

/// Text in HTML or XML (element content or a quoted attribute value): one printable line with
/// `< > & " '` as character references.
pub fn html_text(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in printable_line(text).chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// Text for the terminal (reports on stdout, messages on stderr): line breaks (`\n`) and tabs
/// are kept, every other character outside [`is_printable`] — escape sequences, bells,
/// carriage returns that would overwrite a line, bidirectional controls — is shown as
/// `<U+XXXX>`.
pub fn terminal_text(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    // Reports are nearly all ASCII: each run of printable ASCII, line breaks and tabs is copied
    // as it is, and only the characters after a run go through the table.
    while !rest.is_empty() {
        let run = rest
            .bytes()
            .position(|b| !(b == b'\n' || b == b'\t' || (b' '..=b'~').contains(&b)))
            .unwrap_or(rest.len());
        out.push_str(&rest[..run]);
        rest = &rest[run..];
        let mut chars = rest.chars();
        let Some(c) = chars.next() else { break };
        if is_printable(c) {
            out.push(c);
        } else {
            out.push_str(&code_point(c));
        }
        rest = chars.as_str();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The ASCII shortcut of `is_printable` agrees with the general-category table.
    #[test]
    fn ascii_is_printable_as_the_table_says() {
        for c in (0u8..=127).map(char::from) {
            let by_table = is_printable_category(c.general_category());
            assert_eq!(is_printable(c), by_table, "{c:?}");
        }
    }

    #[test]
    fn invisible_and_control_characters_are_shown_as_code_points() {
        assert_eq!(
            printable_line("a\u{202E}b\u{1b}[31mc"),
            "a<U+202E>b<U+001B>[31mc"
        );
        assert_eq!(printable_line("x\r\ny\rz\n\tw"), "x y z  w");
        assert_eq!(
            printable_line("zero\u{200B}width\u{FEFF}"),
            "zero<U+200B>width<U+FEFF>"
        );
        assert_eq!(
            printable_line("\u{2028}\u{E000}\u{10FFFF}"),
            "<U+2028><U+E000><U+10FFFF>"
        );
        // Visible non-ASCII text, combining marks and other spaces are text.
        assert_eq!(
            printable_line("Größe µ m/s² e\u{301} a\u{00A0}b"),
            "Größe µ m/s² e\u{301} a\u{00A0}b"
        );
        assert_eq!(
            terminal_text("ok\n\tnext\u{7}\u{9b}"),
            "ok\n\tnext<U+0007><U+009B>"
        );
        for c in [
            '\u{061C}', '\u{200E}', '\u{200F}', '\u{202A}', '\u{202E}', '\u{2066}', '\u{2069}',
        ] {
            assert!(is_bidi_control(c) && !is_printable(c), "{c:?}");
        }
    }

    #[test]
    fn lines_split_at_every_line_break() {
        assert_eq!(lines("a\r\nb\rc\nd"), ["a", "b", "c", "d"]);
        assert_eq!(lines("one"), ["one"]);
        assert!(lines("").is_empty());
    }

    #[test]
    fn code_comments_cannot_be_closed() {
        assert_eq!(
            c_comment("x */ int evil; /* y\n??/"),
            "x * / int evil; / * y ? ?/"
        );
        assert_eq!(c_comment("*/*/"), "* / * /");
        assert_eq!(rust_comment("a\n}\nfn evil() {}"), "a } fn evil() {}");
        assert_eq!(matlab_comment("a\nsystem('x')\r"), "a system('x') ");
        assert_eq!(shell_word("specs/car.toml"), "specs/car.toml");
        assert_eq!(shell_word("it's $HOME"), r"'it'\''s $HOME'");
        assert_eq!(shell_word(""), "''");
    }

    #[test]
    fn documents_escape_their_syntax() {
        assert_eq!(
            latex_text(r"\input{/etc/passwd} 50% & #1 a_b ^~ <|>"),
            r"\textbackslash{}input\{/etc/passwd\} 50\% \& \#1 a\_b \textasciicircum{}\textasciitilde{} \textless{}\textbar{}\textgreater{}"
        );
        assert_eq!(
            markdown_text("<script>x</script> *a* [l](u) | &amp; 2-DOF, $x$"),
            r"\<script\>x\</script\> \*a\* \[l\]\(u\) \| \&amp; 2\-DOF, \$x\$"
        );
        assert_eq!(
            html_text("<a href='x'>\"&\""),
            "&lt;a href=&#39;x&#39;&gt;&quot;&amp;&quot;"
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        /// Whatever the text, no target's output has a line break, a control or an invisible
        /// character, and each keeps the syntax of its target closed.
        #[test]
        fn outputs_keep_to_their_allow_lists(text in "(\\PC|\\pC|[*/?\\\\{}$&#^_%~<>|`\\[\\]()!\"'])*") {
            for out in [
                printable_line(&text), c_comment(&text), rust_comment(&text), matlab_comment(&text),
                toml_comment(&text), latex_text(&text), markdown_text(&text), html_text(&text),
            ] {
                prop_assert!(out.chars().all(is_printable), "{out:?}");
            }
            let c = c_comment(&text);
            prop_assert!(!c.contains("*/") && !c.contains("/*") && !c.contains("??"), "{c:?}");
            // LaTeX: every special character is part of an escape.
            let latex = latex_text(&text);
            let mut rest = latex.as_str();
            while let Some(c) = rest.chars().next() {
                let escape = ["\\textbackslash{}", "\\textasciicircum{}", "\\textasciitilde{}",
                    "\\textless{}", "\\textgreater{}", "\\textbar{}", "\\{", "\\}", "\\$", "\\&",
                    "\\#", "\\_", "\\%"].into_iter().find(|e| rest.starts_with(e));
                match escape {
                    Some(e) => rest = &rest[e.len()..],
                    None => {
                        prop_assert!(!"\\{}$&#^_%~<>|".contains(c), "{latex:?}");
                        rest = &rest[c.len_utf8()..];
                    }
                }
            }
            // Markdown: every special character is escaped.
            let markdown = markdown_text(&text);
            let mut chars = markdown.chars();
            while let Some(c) = chars.next() {
                if c == '\\' {
                    prop_assert!(chars.next().is_some_and(|n| MARKDOWN_SPECIAL.contains(n)), "{markdown:?}");
                } else {
                    prop_assert!(!MARKDOWN_SPECIAL.contains(c), "{markdown:?}");
                }
            }
            let html = html_text(&text);
            prop_assert!(!html.contains(['<', '>', '"', '\'']), "{html:?}");
            prop_assert!(html.split('&').skip(1).all(|r| ["lt;", "gt;", "amp;", "quot;", "#39;"]
                .iter().any(|e| r.starts_with(e))), "{html:?}");
            let terminal = terminal_text(&text);
            prop_assert!(terminal.chars().all(|c| c == '\n' || c == '\t' || is_printable(c)));
        }
    }
}
