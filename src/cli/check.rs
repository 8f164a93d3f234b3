//! `msml check FILE [--exporter NAME] [--strict] [--format text|json] [--alphabet DIR]… [--set N=V]…`

use super::{diagnostics_json, print_diagnostics, FileOptions, EXIT_INVALID, EXIT_OK};

/// Output format of `check`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// `file:line:col: error[E012]: …` lines on stderr.
    Text,
    /// `{"diagnostics":[{"severity","code","message","file","line","column"}]}` on stdout.
    Json,
}

/// Arguments of `msml check`.
#[derive(Debug, Clone, clap::Args)]
pub struct CheckArgs {
    #[command(flatten)]
    pub opts: FileOptions,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Run `msml check`; returns the exit code (0 clean, 1 errors).
pub fn main(args: CheckArgs) -> i32 {
    let outcome = match crate::scenario_switch::check(args.opts.check_options()) {
        Ok(s) => s.outcome,
        Err(e) => {
            eprintln!("msml check: {e}");
            return crate::cli::EXIT_USAGE;
        }
    };
    match args.format {
        Format::Json => {
            println!("{}", serde_json::to_string_pretty(&diagnostics_json(&outcome.diagnostics)).unwrap_or_default())
        }
        Format::Text => {
            print_diagnostics(&outcome.diagnostics);
            if let Some(plan) = &outcome.plan {
                let conv =
                    plan.tasks.iter().filter(|t| matches!(t.kind, msml_core::TaskKind::Converter { .. })).count();
                println!(
                    "ok: {} — {} task(s), {} converter(s){}",
                    args.opts.file.display(),
                    plan.tasks.len(),
                    conv,
                    plan.exporter.as_ref().map(|e| format!(", exporter {e}")).unwrap_or_default()
                );
            }
        }
    }
    if outcome.plan.is_some() {
        EXIT_OK
    } else {
        EXIT_INVALID
    }
}
