//! The CLI's one error type: every library error, with the file it concerns.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Anything that stops a command. Display is one line that names the file and the problem.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Reading or writing a file failed (the io crate's message names the file).
    #[error(transparent)]
    Io(#[from] hmorph_io::IoError),
    /// The surface was read but the pipeline does not accept it.
    #[error("{}: {source}", path.display())]
    Surface {
        /// The surface file.
        path: PathBuf,
        /// What is wrong with it.
        source: hmorph_topo::surface::SurfaceError,
    },
    /// The input is readable but unusable for the command (no cells, say).
    #[error("{}: {msg}", path.display())]
    Input {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        msg: String,
    },
    /// A pipeline stage failed (its message names the file).
    #[error(transparent)]
    Pipeline(#[from] hmorph_pipeline::PipelineError),
    /// Writing to stdout failed.
    #[error("cannot write output: {0}")]
    Output(String),
}

impl CliError {
    /// An input problem with `path`.
    pub fn input(path: &Path, msg: impl Into<String>) -> Self {
        CliError::Input { path: path.to_path_buf(), msg: msg.into() }
    }

    /// Exit code: 1 for bad input (what a user must fix), 2 for an output failure.
    pub fn exit_code(&self) -> ExitCode {
        match self {
            CliError::Output(_) => ExitCode::from(2),
            _ => ExitCode::from(1),
        }
    }
}
