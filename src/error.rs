//! Errors the user can fix (bad files, keys, values): the binary exits with code 2 on these.

use std::fmt;

/// An input error: a message that names the file, key and value at fault.
#[derive(Debug, Clone)]
pub struct InputError(pub String);

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

/// Build an `anyhow::Error` that the binary reports with exit code 2.
pub fn input_error(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(InputError(msg.into()))
}

/// Load a model file, turning its validation error into an input error.
pub fn load_model(path: &std::path::Path) -> anyhow::Result<orbits::Model> {
    orbits::Model::from_file(path).map_err(|e| input_error(e.to_string()))
}

/// Is this error (or anything in its chain) the user's input?
pub fn is_input_error(e: &anyhow::Error) -> bool {
    e.chain().any(|c| c.is::<InputError>() || c.is::<orbits::ModelError>())
}
