//! Spec texts the tests derive from the committed specs.
#![allow(dead_code)]

/// `specs/quarter_car.toml` without its `[synthesis]` section (its last), for tests that
/// write their own synthesis settings or need a spec without any.
pub fn quarter_car_without_synthesis() -> String {
    let text = std::fs::read_to_string("specs/quarter_car.toml").unwrap();
    let at = text
        .find("\n[synthesis]")
        .expect("specs/quarter_car.toml has a [synthesis] section");
    let rest = &text[at + 1..];
    assert!(
        !rest
            .lines()
            .skip(1)
            .any(|l| l.starts_with('[') && !l.starts_with("[synthesis")),
        "[synthesis] is the last section of specs/quarter_car.toml"
    );
    format!("{}\n", text[..at].trim_end())
}
