//! How the CLI fails: every failure is a message and an exit code, never a panic.

use std::process::ExitCode;

/// A failure of a command.
#[derive(Debug)]
pub enum Fail {
    /// Command-line usage (clap's own message; `--help` and `--version` also come this way).
    Clap(clap::Error),
    /// Other usage errors (exit 2).
    Usage(String),
    /// A scenario that cannot be used (exit 2).
    Scenario(wmr_scenario::load::ScenarioError),
    /// A run that failed (exit 1).
    Run(String),
    /// Already reported; exit with this code.
    Quiet(u8),
}

impl Fail {
    /// Print the message to stderr and give the exit code.
    pub fn report(self) -> ExitCode {
        match self {
            Fail::Clap(e) => {
                let code = if e.use_stderr() { 2 } else { 0 };
                let _ = e.print();
                ExitCode::from(code)
            }
            Fail::Usage(m) => {
                eprintln!("error: {m}");
                ExitCode::from(2)
            }
            Fail::Scenario(e) => {
                eprintln!("{e}");
                ExitCode::from(2)
            }
            Fail::Run(m) => {
                eprintln!("error: {m}");
                ExitCode::from(1)
            }
            Fail::Quiet(c) => ExitCode::from(c),
        }
    }
}
