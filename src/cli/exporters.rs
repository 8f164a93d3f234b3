//! `msml exporters [--format json]`: registered exporters and the features they declare.

use msml_core::exporter::registered_exporters;

use super::check::Format;
use super::EXIT_OK;

/// Arguments of `msml exporters`.
#[derive(Debug, Clone, clap::Args)]
pub struct ExportersArgs {
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Run `msml exporters`.
pub fn main(args: ExportersArgs) -> i32 {
    let regs = registered_exporters();
    match args.format {
        Format::Json => {
            let v: Vec<serde_json::Value> = regs
                .iter()
                .map(|r| {
                    let f = (r.features)();
                    serde_json::json!({
                        "name": r.name, "aliases": r.aliases, "version": r.version, "description": r.description,
                        "features": {
                            "element_tags": f.element_tags, "linear_solvers": f.linear_solvers,
                            "preconditioners": f.preconditioners, "processing_units": f.processing_units,
                            "time_integrations": f.time_integrations, "structural": f.structural,
                        }
                    })
                })
                .collect();
            println!("{}", serde_json::to_string_pretty(&serde_json::json!({ "exporters": v })).unwrap_or_default());
        }
        Format::Text => {
            if regs.is_empty() {
                println!("no exporter is registered in this build");
            }
            for r in regs {
                let f = (r.features)();
                let aliases =
                    if r.aliases.is_empty() { String::new() } else { format!(" (aliases: {})", r.aliases.join(", ")) };
                println!("{} {}{} — {}", r.name, r.version, aliases, r.description);
                println!("  elements:          {}", f.element_tags.join(", "));
                println!("  linearSolver:      {}", f.linear_solvers.join(", "));
                println!("  preconditioner:    {}", f.preconditioners.join(", "));
                println!("  processingUnit:    {}", f.processing_units.join(", "));
                println!("  timeIntegration:   {}", f.time_integrations.join(", "));
                println!("  structural:        {}", f.structural.join(", "));
            }
        }
    }
    EXIT_OK
}
