//! `msml run` (owned by the execution back end).
/// Arguments of `msml run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The `.msml.xml` file.
    pub file: std::path::PathBuf,
}
/// Entry point of `msml run`; returns the process exit code.
pub fn main(_args: RunArgs) -> i32 {
    eprintln!("msml run: not built yet");
    64
}
