//! How a library message names the setting that fixes it, so that each
//! front end says it in its own words: the CLI as a flag (`--lenient`,
//! `--stamp log`), Python as a keyword (`lenient=True`, `stamp="log"`).
//!
//! A library message writes ``setting `NAME` `` for a setting, or
//! ``setting `NAME=VALUE` `` with the value to give it; `NAME` is the
//! setting's field name (`rate_hz`, `lenient`, `output`). A front end passes
//! every message it shows through [`render`], once, with its own wording.
//!
//! ```
//! use mtdata_output::setting::render;
//! let message = "stamps go backwards; use setting `stamp=log`, or setting `lenient`";
//! let flag = |name: &str, value: Option<&str>| match value {
//!     Some(v) => format!("--{} {v}", name.replace('_', "-")),
//!     None => format!("--{}", name.replace('_', "-")),
//! };
//! assert_eq!(render(message, &flag), "stamps go backwards; use --stamp log, or --lenient");
//! ```

const OPEN: &str = "setting `";

/// Rewrites each ``setting `NAME` `` and ``setting `NAME=VALUE` `` of
/// `message` with `say(NAME, VALUE)`.
pub fn render(message: &str, say: &dyn Fn(&str, Option<&str>) -> String) -> String {
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(at) = rest.find(OPEN) {
        let after = &rest[at + OPEN.len()..];
        let Some(end) = after.find('`') else {
            break;
        };
        let inner = &after[..end];
        let (name, value) = match inner.split_once('=') {
            Some((n, v)) => (n, Some(v)),
            None => (inner, None),
        };
        let plain = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c == '_' || c.is_ascii_digit());
        out.push_str(&rest[..at]);
        if plain {
            out.push_str(&say(name, value));
        } else {
            out.push_str(&rest[at..at + OPEN.len() + end + 1]);
        }
        rest = &after[end + 1..];
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::render;

    fn python(name: &str, value: Option<&str>) -> String {
        match value {
            Some(v) => format!("{name}={v:?}"),
            None => format!("{name}=True"),
        }
    }

    #[test]
    fn every_setting_is_rewritten_and_nothing_else() {
        let m = "sequence `a` is short; lower setting `rate_hz=5`, or setting `lenient`; `x`";
        assert_eq!(
            render(m, &python),
            "sequence `a` is short; lower rate_hz=\"5\", or lenient=True; `x`"
        );
        assert_eq!(render("no settings here", &python), "no settings here");
        // Not a setting name: left as it is.
        assert_eq!(
            render("setting `Not A Name`", &python),
            "setting `Not A Name`"
        );
        assert_eq!(render("setting `open", &python), "setting `open");
    }
}
