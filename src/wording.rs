//! How messages word a count: [`count`] gives "1 state", "2 states", "1 vertex", "4 vertices",
//! so that no message says "1 controls".

/// `n` and `noun` (given in the singular), the noun in the plural unless `n` is 1: `count(1,
/// "control")` is "1 control", `count(3, "measured output")` is "3 measured outputs". The
/// last word takes the plural, by the English rules the nouns of ridegen's messages need
/// (vertex → vertices, entry → entries, matrix → matrices, …).
pub(crate) fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {}", plural(noun))
    }
}

/// A model's sizes as the messages about a controller that does not fit it give them: "4
/// states, 1 control, 2 measured outputs".
pub(crate) fn model_sizes(states: usize, controls: usize, measured: usize) -> String {
    format!(
        "{}, {}, {}",
        count(states, "state"),
        count(controls, "control"),
        count(measured, "measured output")
    )
}

/// The plural of `noun` (its last word).
fn plural(noun: &str) -> String {
    let ends_in_consonant_y =
        noun.ends_with('y') && !noun[..noun.len() - 1].ends_with(|c: char| "aeiou".contains(c));
    if let Some(stem) = noun.strip_suffix("ex").or_else(|| noun.strip_suffix("ix")) {
        format!("{stem}ices")
    } else if ends_in_consonant_y {
        format!("{}ies", &noun[..noun.len() - 1])
    } else if ["s", "x", "z", "ch", "sh"]
        .iter()
        .any(|s| noun.ends_with(s))
    {
        format!("{noun}es")
    } else {
        format!("{noun}s")
    }
}

#[cfg(test)]
mod tests {
    use super::{count, model_sizes};

    #[test]
    fn one_is_singular_and_every_other_count_plural() {
        assert_eq!(count(1, "state"), "1 state");
        assert_eq!(count(0, "state"), "0 states");
        assert_eq!(count(2, "state"), "2 states");
        assert_eq!(count(1, "control"), "1 control");
        assert_eq!(count(4, "control"), "4 controls");
        assert_eq!(count(1, "measured output"), "1 measured output");
        assert_eq!(count(2, "measured output"), "2 measured outputs");
        assert_eq!(
            model_sizes(1, 1, 1),
            "1 state, 1 control, 1 measured output"
        );
        assert_eq!(
            model_sizes(4, 2, 0),
            "4 states, 2 controls, 0 measured outputs"
        );
    }

    #[test]
    fn the_irregular_nouns_of_the_messages() {
        assert_eq!(count(1, "vertex"), "1 vertex");
        assert_eq!(count(4, "vertex"), "4 vertices");
        assert_eq!(count(2, "matrix"), "2 matrices");
        assert_eq!(count(1, "entry"), "1 entry");
        assert_eq!(count(3, "entry"), "3 entries");
        assert_eq!(count(2, "key"), "2 keys");
        assert_eq!(count(2, "disturbance input"), "2 disturbance inputs");
        assert_eq!(count(2, "iteration"), "2 iterations");
        assert_eq!(count(5, "class"), "5 classes");
    }
}
