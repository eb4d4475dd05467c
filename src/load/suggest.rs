//! "Did you mean" for a misspelt key: serde names the unknown key and the keys it expected, and
//! the closest of those (by Jaro–Winkler similarity, the `strsim` crate clap uses for flags) is
//! suggested when it is close.

/// `message` with a suggestion appended when it is serde's "unknown field `x`, expected one of
/// `a`, `b`" and one of the expected keys is close to `x`.
pub fn with_suggestion(message: &str) -> String {
    match closest(message) {
        Some(key) => format!("{message} (did you mean `{key}`?)"),
        None => message.to_string(),
    }
}

fn closest(message: &str) -> Option<&str> {
    let rest = message.split("unknown field `").nth(1)?;
    let (unknown, rest) = rest.split_once('`')?;
    let expected = rest.split("expected").nth(1)?;
    let keys = expected.split('`').skip(1).step_by(2);
    keys.map(|k| (strsim::jaro_winkler(unknown, k), k))
        .filter(|(score, _)| *score >= 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, k)| k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_close_key_is_suggested_and_a_far_one_is_not() {
        let m = "unknown field `widht`, expected one of `width`, `height`, `samples`";
        assert!(with_suggestion(m).ends_with("(did you mean `width`?)"));
        let m = "unknown field `colour`, expected one of `width`, `height`";
        assert_eq!(with_suggestion(m), m);
        assert_eq!(with_suggestion("line 3: something else"), "line 3: something else");
    }
}
