//! The paper's published numbers, read from `data/reference/englmaier_gerhard.toml` (embedded
//! at build time, so the binary works from any directory). Nothing else repeats them.

use std::sync::OnceLock;

/// The reference file's text.
pub const TEXT: &str = include_str!("../data/reference/englmaier_gerhard.toml");

/// The parsed reference table.
pub fn table() -> &'static toml::Table {
    static T: OnceLock<toml::Table> = OnceLock::new();
    T.get_or_init(|| TEXT.parse().expect("data/reference/englmaier_gerhard.toml is valid TOML"))
}

/// `section.key.field` as a number, e.g. `number("section_2_1", "r_l1", "value")`.
pub fn number(section: &str, key: &str, field: &str) -> f64 {
    let v = &table()[section][key][field];
    v.as_float()
        .or_else(|| v.as_integer().map(|i| i as f64))
        .unwrap_or_else(|| panic!("reference {section}.{key}.{field} is not a number"))
}
