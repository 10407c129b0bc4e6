//! Input and output: scenario files and presets, the Parquet tables and the
//! manifest of a result directory, the lock of its writer, and the
//! temporaries every file is written under.

pub mod compact;
pub mod lock;
pub mod manifest;
pub mod parquet;
#[cfg(test)]
mod roundtrip;
pub mod scenario_file;
pub mod schema;
pub mod table;
pub mod temp;
