//! [`TomlReader`]: typed, validated reads of keys from a TOML table, shared by the model file
//! (this crate) and the run file (`sim`).

use crate::model::ModelError;
use std::path::Path;

/// The first bytes of every HDF5 file (the superblock's format signature).
pub const HDF5_SIGNATURE: &[u8] = b"\x89HDF\r\n\x1a\n";

/// Reads keys from a parsed TOML file and checks them: unknown keys, sections, numbers
/// (required or with a default), integers and booleans. Every error is a [`ModelError`] naming
/// the file, the full (dotted) key and the value as written, so a model file and a run file
/// report bad input alike.
///
/// `prefix` arguments are the section the table came from, with its dot (`"bar."`), or `""` at
/// the top level; they only build the key named in errors.
#[derive(Clone, Copy, Debug)]
pub struct TomlReader<'a> {
    file: &'a str,
}

impl<'a> TomlReader<'a> {
    /// A reader whose errors name `file`.
    pub fn new(file: &'a str) -> Self {
        TomlReader { file }
    }

    /// The text of the file at `path` (`what` says which kind of file in the error, e.g.
    /// `"model file"`); an I/O error names the file only.
    pub fn read(&self, path: &Path, what: &str) -> Result<String, ModelError> {
        let fail = |message: String| ModelError { file: self.file.to_string(), key: None, value: None, message };
        // A FIFO or a device would block or never end; a directory gives an unclear OS error.
        match std::fs::metadata(path) {
            Ok(m) if !m.is_file() => return Err(fail(format!("cannot read {what}: not a regular file"))),
            Err(e) => return Err(fail(format!("cannot read {what}: {e}"))),
            Ok(_) => {}
        }
        // A snapshot given for a run or model file: say so, not that it is no UTF-8 (from its
        // first bytes, not the whole of a 50 MB file).
        let mut head = [0u8; 8];
        let n = std::fs::File::open(path)
            .and_then(|mut f| std::io::Read::read(&mut f, &mut head))
            .map_err(|e| fail(format!("cannot read {what}: {e}")))?;
        if head[..n] == *HDF5_SIGNATURE {
            return Err(fail(format!("cannot read {what}: an HDF5 file (a snapshot?), not TOML")));
        }
        let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read {what}: {e}")))?;
        String::from_utf8(bytes).map_err(|e| fail(format!("cannot read {what}: not UTF-8 text ({e})")))
    }

    /// Parse TOML text into a table. A syntax error is one line, `FILE:LINE:COL: not valid TOML:
    /// MESSAGE`, as compilers print it, so an editor can jump there.
    pub fn parse(&self, text: &str) -> Result<toml::Table, ModelError> {
        text.parse().map_err(|e: toml::de::Error| {
            let file = match e.span() {
                Some(span) => {
                    let (line, col) = line_col(text, span.start);
                    format!("{}:{line}:{col}", self.file)
                }
                None => self.file.to_string(),
            };
            // toml puts a heading and its detail on separate lines ("invalid table header" /
            // "duplicate key ..."): one line, heading first.
            let message = e.message().lines().map(str::trim).filter(|l| !l.is_empty()).collect::<Vec<_>>().join(": ");
            ModelError { file, key: None, value: None, message: format!("not valid TOML: {message}") }
        })
    }

    /// An error about `key` (full dotted name) and its value, if it has one.
    pub fn err(&self, key: &str, value: Option<&toml::Value>, message: &str) -> ModelError {
        ModelError {
            file: self.file.to_string(),
            key: Some(key.to_string()),
            value: value.map(show),
            message: message.to_string(),
        }
    }

    /// Refuse any key of `t` not in `allowed`.
    pub fn check_keys(&self, t: &toml::Table, prefix: &str, allowed: &[&str]) -> Result<(), ModelError> {
        for (k, v) in t {
            if !allowed.contains(&k.as_str()) {
                let msg = format!("unknown key (allowed here: {})", allowed.join(", "));
                return Err(self.err(&format!("{prefix}{k}"), Some(v), &msg));
            }
        }
        Ok(())
    }

    /// The optional top-level section `[name]`, its keys checked against `keys`.
    pub fn section<'t>(
        &self,
        t: &'t toml::Table,
        name: &str,
        keys: &[&str],
    ) -> Result<Option<&'t toml::Table>, ModelError> {
        match t.get(name) {
            None => Ok(None),
            Some(toml::Value::Table(s)) => {
                self.check_keys(s, &format!("{name}."), keys)?;
                Ok(Some(s))
            }
            Some(v) => Err(self.err(name, Some(v), "must be a table ([section])")),
        }
    }

    /// `key` as a number (float or integer), `None` if absent; not yet checked for finiteness.
    fn number(&self, t: &toml::Table, prefix: &str, key: &str) -> Result<Option<f64>, ModelError> {
        match t.get(key) {
            None => Ok(None),
            Some(toml::Value::Float(x)) => Ok(Some(*x)),
            Some(toml::Value::Integer(i)) => Ok(Some(*i as f64)),
            // TOML keeps a number too large for a float (`--set x=1e400`) as text.
            Some(v @ toml::Value::String(text)) if text.parse::<f64>().is_ok_and(f64::is_infinite) => {
                Err(self.err(&format!("{prefix}{key}"), Some(v), "is too large for a number (at most about 1.8e308)"))
            }
            Some(v) => Err(self.err(&format!("{prefix}{key}"), Some(v), "must be a number")),
        }
    }

    /// A required number that must be positive and finite.
    pub fn required_positive(&self, t: &toml::Table, prefix: &str, key: &str) -> Result<f64, ModelError> {
        let full = format!("{prefix}{key}");
        let x = self.number(t, prefix, key)?.ok_or_else(|| self.err(&full, None, "missing required key"))?;
        if !(x.is_finite() && x > 0.0) {
            return Err(self.err(&full, t.get(key), "must be positive and finite"));
        }
        Ok(x)
    }

    /// A finite number, `default` if absent.
    pub fn float(&self, t: &toml::Table, prefix: &str, key: &str, default: f64) -> Result<f64, ModelError> {
        match self.number(t, prefix, key)? {
            None => Ok(default),
            Some(x) if !x.is_finite() => Err(self.err(&format!("{prefix}{key}"), t.get(key), "must be finite")),
            Some(x) => Ok(x),
        }
    }

    /// A finite number > 0, `default` if absent.
    pub fn positive(&self, t: &toml::Table, prefix: &str, key: &str, default: f64) -> Result<f64, ModelError> {
        let x = self.float(t, prefix, key, default)?;
        if x <= 0.0 {
            return Err(self.err(&format!("{prefix}{key}"), t.get(key), "must be > 0"));
        }
        Ok(x)
    }

    /// A boolean, `default` if absent.
    pub fn boolean(&self, t: &toml::Table, prefix: &str, key: &str, default: bool) -> Result<bool, ModelError> {
        match t.get(key) {
            None => Ok(default),
            Some(toml::Value::Boolean(b)) => Ok(*b),
            Some(v) => Err(self.err(&format!("{prefix}{key}"), Some(v), "must be true or false")),
        }
    }

    /// An integer (a whole float below 1e15 in magnitude counts), `default` if absent.
    pub fn integer(&self, t: &toml::Table, prefix: &str, key: &str, default: i64) -> Result<i64, ModelError> {
        match t.get(key) {
            None => Ok(default),
            Some(toml::Value::Integer(i)) => Ok(*i),
            Some(toml::Value::Float(x)) if x.fract() == 0.0 && x.abs() < 1e15 => Ok(*x as i64),
            // `--set k=N` past i64 arrives as a string; a quoted small number is just a string.
            Some(v @ toml::Value::String(text)) if text.parse::<i64>().is_err() && text.parse::<i128>().is_ok() => {
                Err(self.err(
                    &format!("{prefix}{key}"),
                    Some(v),
                    "is outside the integer range (-9223372036854775808 to 9223372036854775807)",
                ))
            }
            Some(v) => Err(self.err(&format!("{prefix}{key}"), Some(v), "must be an integer")),
        }
    }
}

/// 1-based line and column (in characters) of byte `offset` of `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (before.matches('\n').count() + 1, before[line_start..].chars().count() + 1)
}

/// A value as written in TOML, except that a finite float is shown the short way (`1e300`, not
/// its 301 digits as `toml` writes it), so an error stays one readable line.
fn show(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(x) if x.is_finite() => format!("{x:?}"),
        v => v.to_string(),
    }
}

/// `s` as a TOML basic string, quoted and escaped as TOML escapes (Rust's `{:?}` writes
/// `\u{301}` for a combining accent, which TOML does not read back).
pub fn toml_string(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// A bound `x` > 0 for a message, to three significant digits, rounded towards the side that
/// passes (`up` for a least value, down for a greatest), as the decimal it reads: the value
/// printed then passes the check it names (0.0614 had been printed for a least 0.061437, and
/// 0.009590000000000001 for a greatest 0.0095907). Anything else (0, NaN, ∞) prints as it is.
pub fn bound_to_read(x: f64, up: bool) -> String {
    if !(x > 0.0 && x.is_finite()) {
        return format!("{x}");
    }
    // x ≈ n × 10^e with n of three digits, written out exactly as a decimal; n then moves by
    // one until the decimal read back passes (x·10^−e rounds, so the first n may miss by an ulp).
    let e = x.log10().floor() as i32 - 2;
    let decimal = |n: i64| {
        let digits = n.to_string();
        let point = digits.len() as i32 + e;
        if e >= 0 {
            digits + &"0".repeat(e as usize)
        } else if point > 0 {
            format!("{}.{}", &digits[..point as usize], &digits[point as usize..])
        } else {
            format!("0.{}{digits}", "0".repeat(-point as usize))
        }
    };
    let scaled = x / 10f64.powi(e);
    let mut n = if up { scaled.ceil() } else { scaled.floor() } as i64;
    let passes = |s: &str| s.parse::<f64>().is_ok_and(|v| if up { v >= x } else { v <= x });
    while !passes(&decimal(n)) {
        n += if up { 1 } else { -1 };
    }
    decimal(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bound_reads_as_a_value_that_passes() {
        for (x, up, want) in [
            (0.061437, true, "0.0615"),
            (0.0095907, false, "0.00959"),
            (0.00384, false, "0.00384"),
            (1234.5, false, "1230"),
            (6.14e-4, false, "0.000614"),
            // One ulp past a three-digit decimal, on the side that fails: the next one.
            (1.2900000000000001e-8, true, "0.0000000130"),
            (f64::from_bits(0.00129f64.to_bits() - 1), false, "0.00128"),
        ] {
            let s = bound_to_read(x, up);
            assert_eq!(s, want, "{x}");
            let v: f64 = s.parse().unwrap();
            assert!(if up { v >= x } else { v <= x }, "{s} against {x}");
        }
    }

    fn table(text: &str) -> toml::Table {
        TomlReader::new("t.toml").parse(text).unwrap()
    }

    #[test]
    fn only_regular_files_are_read() {
        // A folder, or a FIFO that would block for ever, is refused before reading.
        let dir = std::env::temp_dir();
        let e = TomlReader::new("d").read(&dir, "model file").unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let e = TomlReader::new("m").read(Path::new("/nonexistent/m.toml"), "model file").unwrap_err();
        assert!(e.to_string().contains("cannot read model file"), "{e}");
    }

    #[test]
    fn defaults_apply_only_to_absent_keys() {
        let r = TomlReader::new("t.toml");
        let t = table("x = 2\nb = true\nn = 3.0\n");
        assert_eq!(r.positive(&t, "", "x", 9.0).unwrap(), 2.0);
        assert_eq!(r.positive(&t, "", "y", 9.0).unwrap(), 9.0);
        assert!(r.boolean(&t, "", "b", false).unwrap());
        assert_eq!(r.integer(&t, "", "n", 0).unwrap(), 3);
        let e = r.required_positive(&t, "s.", "y").unwrap_err();
        assert_eq!((e.key.as_deref(), e.message.as_str()), (Some("s.y"), "missing required key"));
    }

    #[test]
    fn errors_name_file_full_key_and_value() {
        let r = TomlReader::new("t.toml");
        let t = table("[s]\nx = -1\nz = \"a\"\n");
        let s = r.section(&t, "s", &["x", "z"]).unwrap().unwrap();
        let e = r.positive(s, "s.", "x", 1.0).unwrap_err();
        assert_eq!(e.to_string(), "t.toml: key `s.x` = -1: must be > 0");
        let e = r.required_positive(s, "s.", "z").unwrap_err();
        assert_eq!(e.to_string(), "t.toml: key `s.z` = \"a\": must be a number");
        let e = r.section(&t, "s", &["x"]).unwrap_err();
        assert_eq!(e.to_string(), "t.toml: key `s.z` = \"a\": unknown key (allowed here: x)");
        assert!(r.parse("x = = 1").unwrap_err().message.starts_with("not valid TOML"));
        // Text a number overflows (as `--set` keeps 1e400) is called too large, not "not a number".
        let t = table("f = \"1e400\"\nn = \"99999999999999999999\"\n");
        assert!(r.float(&t, "", "f", 0.0).unwrap_err().message.starts_with("is too large for a number"));
        assert!(r.integer(&t, "", "n", 0).unwrap_err().message.starts_with("is outside the integer range"));
        // A small number in quotes is a string, not an overflow.
        let t = table("n = \"500\"\n");
        assert_eq!(r.integer(&t, "", "n", 0).unwrap_err().to_string(), "t.toml: key `n` = \"500\": must be an integer");
    }

    #[test]
    fn syntax_errors_give_line_and_column_on_one_line() {
        let r = TomlReader::new("m.toml");
        let e = r.parse("name = \"m\"\n[disk]\nmass = 1\n[disk]\nscale = 2\n").unwrap_err();
        let text = e.to_string();
        assert!(text.starts_with("m.toml:4:1: not valid TOML: "), "{text}");
        assert!(text.contains("duplicate key `disk`"), "{text}");
        assert!(!text.contains('\n'), "{text}");
        let e = r.parse("a = 1\n  b = = 2\n").unwrap_err().to_string();
        assert!(e.starts_with("m.toml:2:7: not valid TOML: "), "{e}");
        assert_eq!(line_col("é = 1\nxy", 8), (2, 2));
        assert_eq!(line_col("ab", 99), (1, 3));
    }
}
