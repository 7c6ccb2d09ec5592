//! TOML files read as the command line reads them: every error on one line,
//! with the file, line and column of the offending key or value.

use std::path::Path;

/// Parses `text` (the contents of `path`) as `T`; an error reads
/// `path: line L, column C: what is wrong`.
pub(crate) fn parse<T: serde::de::DeserializeOwned>(path: &Path, text: &str) -> Result<T, String> {
    toml::from_str(text).map_err(|e| describe(path, text, &e))
}

/// `path: line L, column C: message` (columns count characters, from 1).
pub(crate) fn describe(path: &Path, text: &str, e: &toml::de::Error) -> String {
    let message = e.message().trim().replace('\n', "; ");
    match e.span() {
        Some(span) => {
            let mut at = span.start.min(text.len());
            while !text.is_char_boundary(at) {
                at -= 1;
            }
            let before = &text[..at];
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            format!(
                "{}: line {line}, column {column}: {message}",
                path.display()
            )
        }
        None => format!("{}: {message}", path.display()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Small {
        a: f64,
    }

    #[test]
    fn an_error_names_the_line_and_column_on_one_line() {
        let p = Path::new("x.toml");
        let e = parse::<Small>(p, "a = 1.0\nb = 2\n").expect_err("unknown key");
        assert!(
            e.starts_with("x.toml: line 2, column 1: unknown field `b`"),
            "{e}"
        );
        assert!(!e.contains('\n'), "{e}");
        let e = parse::<Small>(p, "a = \"one\"\n").expect_err("wrong type");
        assert!(e.starts_with("x.toml: line 1, column 5: "), "{e}");
    }
}
