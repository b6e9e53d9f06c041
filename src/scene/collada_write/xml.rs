//! Small helpers over quick-xml's writer: an element with text, an empty element, an element
//! with children, and number formatting that round-trips f64.

use std::fmt::Write as _;
use std::io::{self, Write};

use quick_xml::events::BytesText;

pub type Xml<W> = quick_xml::Writer<W>;

/// `<name attrs>text</name>` (the text is escaped).
pub fn leaf<W: Write>(w: &mut Xml<W>, name: &str, attrs: &[(&str, &str)], text: &str) -> io::Result<()> {
    w.create_element(name)
        .with_attributes(attrs.iter().copied())
        .write_text_content(BytesText::new(text))?;
    Ok(())
}

/// `<name attrs/>`.
pub fn empty<W: Write>(w: &mut Xml<W>, name: &str, attrs: &[(&str, &str)]) -> io::Result<()> {
    w.create_element(name)
        .with_attributes(attrs.iter().copied())
        .write_empty()?;
    Ok(())
}

/// `<name attrs>…</name>` with children written by `inner`.
pub fn open<W: Write, F>(w: &mut Xml<W>, name: &str, attrs: &[(&str, &str)], inner: F) -> io::Result<()>
where
    F: FnOnce(&mut Xml<W>) -> io::Result<()>,
{
    w.create_element(name)
        .with_attributes(attrs.iter().copied())
        .write_inner_content(inner)?;
    Ok(())
}

/// Numbers separated by single spaces, each in the shortest form that parses back to the same
/// f64: plain decimals in the everyday range, exponent form for tiny or huge magnitudes (so 1e-300
/// is not 300 zeros).
pub fn nums<I: IntoIterator<Item = f64>>(values: I) -> String {
    let mut s = String::new();
    for (i, v) in values.into_iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        push_num(&mut s, v);
    }
    s
}

/// Appends one number to `s` (see [`nums`]).
pub fn push_num(s: &mut String, v: f64) {
    let a = v.abs();
    // Writing into a String cannot fail.
    let _ = if v == 0.0 || (1e-5..1e15).contains(&a) || !v.is_finite() {
        write!(s, "{v}")
    } else {
        write!(s, "{v:e}")
    };
}

/// Unsigned integers separated by single spaces.
pub fn ints<I: IntoIterator<Item = u32>>(values: I) -> String {
    let mut s = String::new();
    for (i, v) in values.into_iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        let _ = write!(s, "{v}");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_exactly() {
        let values = [
            0.0,
            -0.0,
            1.0,
            0.1,
            1.0 / 3.0,
            -2.5e-7,
            1e-300,
            6.02e23,
            f64::MIN_POSITIVE,
            f64::MAX,
            123456.789,
        ];
        let text = nums(values);
        let back: Vec<f64> = text.split(' ').map(|t| t.parse().unwrap()).collect();
        assert_eq!(back.len(), values.len());
        for (a, b) in values.iter().zip(&back) {
            assert_eq!(a.to_bits(), b.to_bits(), "{a} came back as {b} from {text}");
        }
        assert!(text.len() < 200, "no runaway digits: {text}");
    }

    #[test]
    fn everyday_numbers_are_plain_decimals() {
        assert_eq!(nums([1.0, 0.5, -3.25, 1e-5]), "1 0.5 -3.25 0.00001");
        assert_eq!(nums([1e-6, 2e20]), "1e-6 2e20");
    }
}
