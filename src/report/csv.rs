//! Comma-separated tables as RFC 4180 text: a header line, then one line per row; a field that holds
//! a comma, a quote or a line break is quoted, with inner quotes doubled. Numbers are written in
//! Rust's shortest round-trip form, so a reader gets back the exact f64.

/// The CSV text of a table.
pub fn table(header: &[&str], rows: impl IntoIterator<Item = Vec<String>>) -> String {
    let mut out = line(header.iter().copied());
    for row in rows {
        out.push_str(&line(row.iter().map(String::as_str)));
    }
    out
}

/// A number in shortest round-trip form (`0.1`, `1e-5`, `NaN`, `inf`).
pub fn number(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-3..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn line<'a>(fields: impl Iterator<Item = &'a str>) -> String {
    let mut out = fields.map(field).collect::<Vec<_>>().join(",");
    out.push('\n');
    out
}

fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quotes_only_what_needs_it() {
        let text = table(
            &["kind", "note"],
            [
                vec!["a".into(), "x, y".into()],
                vec!["b".into(), "say \"hi\"".into()],
            ],
        );
        assert_eq!(text, "kind,note\na,\"x, y\"\nb,\"say \"\"hi\"\"\"\n");
    }

    #[test]
    fn numbers_round_trip() {
        for x in [0.0, 0.1, 1.0 / 24.0, 1e-5, 3.2e-17, 12345.678, 1e7, -2.5e-9] {
            assert_eq!(number(x).parse::<f64>().unwrap(), x, "{}", number(x));
        }
        assert_eq!(number(1e-5), "1e-5");
        assert_eq!(number(0.25), "0.25");
        assert_eq!(number(f64::NAN), "NaN");
    }
}
