//! `msml alphabet list|show NAME [--alphabet DIR]… [--format json]`.

use std::path::PathBuf;

use msml_core::alphabet::{Alphabet, ArgDef, EntryKind};
use msml_core::operator::find_operator;

use super::check::Format;
use super::{print_diagnostics, EXIT_INVALID, EXIT_OK};

/// Arguments of `msml alphabet`.
#[derive(Debug, Clone, clap::Args)]
pub struct AlphabetArgs {
    #[command(subcommand)]
    pub cmd: AlphabetCmd,
    /// Additional alphabet directory (overrides embedded definitions of the same name).
    #[arg(long = "alphabet", value_name = "DIR", global = true)]
    pub alphabet: Vec<PathBuf>,
    /// Use only the `--alphabet` directories, not the alphabet embedded in the binary.
    #[arg(long, global = true)]
    pub no_embedded_alphabet: bool,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text, global = true)]
    pub format: Format,
}

/// `alphabet` subcommands.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum AlphabetCmd {
    /// Every operator and element, with its kind and whether this build implements it.
    List,
    /// One definition in full.
    Show {
        /// Operator or element name.
        name: String,
    },
}

fn arg_json(a: &ArgDef) -> serde_json::Value {
    serde_json::json!({
        "name": a.name, "physical": a.physical.unwrap_or(&a.physical_raw), "logical": a.logical,
        "default": a.default, "optional": a.optional, "target": a.target, "doc": a.doc,
    })
}

fn kind_of(e: &EntryKind) -> String {
    match e {
        EntryKind::Operator(_) => "operator".into(),
        EntryKind::Element(el) => format!("element/{}", el.category.as_str()),
    }
}

fn implemented(e: &EntryKind, name: &str) -> Option<bool> {
    matches!(e, EntryKind::Operator(_)).then(|| find_operator(name).is_some())
}

/// Run `msml alphabet`.
pub fn main(args: AlphabetArgs) -> i32 {
    let (alphabet, diags): (Alphabet, _) = msml_core::load_alphabet(
        &args.alphabet,
        &if args.no_embedded_alphabet { Vec::new() } else { crate::embedded::embedded_alphabet() },
    );
    let errors = diags.iter().any(|d| d.is_error());
    if !diags.is_empty() {
        print_diagnostics(&diags);
    }
    match &args.cmd {
        AlphabetCmd::List => {
            match args.format {
                Format::Json => {
                    let v: Vec<_> = alphabet
                        .entries
                        .values()
                        .map(|e| serde_json::json!({"name": e.name(), "kind": kind_of(&e.kind), "implemented": implemented(&e.kind, e.name()), "file": e.file.display().to_string()}))
                        .collect();
                    println!(
                        "{}",
                        serde_json::to_string_pretty(&serde_json::json!({ "entries": v })).unwrap_or_default()
                    );
                }
                Format::Text => {
                    for e in alphabet.entries.values() {
                        let imp = match implemented(&e.kind, e.name()) {
                            Some(true) => "implemented",
                            Some(false) => "NOT IMPLEMENTED",
                            None => "",
                        };
                        println!("{:<55} {:<20} {:<16} {}", e.name(), kind_of(&e.kind), imp, e.file.display());
                    }
                }
            }
            if errors {
                EXIT_INVALID
            } else {
                EXIT_OK
            }
        }
        AlphabetCmd::Show { name } => {
            let Some(e) = alphabet.entries.get(name) else {
                let help = msml_core::diag::did_you_mean(name, alphabet.entries.keys().map(String::as_str))
                    .unwrap_or_else(|| "see `msml alphabet list`".into());
                eprintln!("error: no alphabet entry `{name}`\n  help: {help}");
                return EXIT_INVALID;
            };
            match args.format {
                Format::Json => {
                    let v = match &e.kind {
                        EntryKind::Operator(o) => serde_json::json!({
                            "name": o.name, "kind": "operator", "doc": o.doc, "implemented": find_operator(&o.name).is_some(),
                            "file": e.file.display().to_string(),
                            "inputs": o.inputs.iter().map(arg_json).collect::<Vec<_>>(),
                            "outputs": o.outputs.iter().map(arg_json).collect::<Vec<_>>(),
                            "parameters": o.parameters.iter().map(arg_json).collect::<Vec<_>>(),
                        }),
                        EntryKind::Element(el) => serde_json::json!({
                            "name": el.name, "kind": "element", "category": el.category, "quantity": el.quantity,
                            "description": el.description, "file": e.file.display().to_string(),
                            "parameters": el.parameters.iter().map(arg_json).collect::<Vec<_>>(),
                        }),
                    };
                    println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
                }
                Format::Text => {
                    let line = |a: &ArgDef| {
                        let mut s = format!("    {:<28} {:<10}", a.name, a.physical.unwrap_or(&a.physical_raw));
                        if let Some(l) = &a.logical {
                            s.push_str(&format!(" logical={l}"));
                        }
                        if let Some(d) = &a.default {
                            s.push_str(&format!(" default={d:?}"));
                        }
                        if a.optional {
                            s.push_str(" optional");
                        }
                        if a.target {
                            s.push_str(" target");
                        }
                        if !a.doc.is_empty() {
                            s.push_str(&format!("\n        {}", a.doc));
                        }
                        s
                    };
                    println!("{} ({}) — {}", e.name(), kind_of(&e.kind), e.file.display());
                    match &e.kind {
                        EntryKind::Operator(o) => {
                            if !o.doc.is_empty() {
                                println!("  {}", o.doc);
                            }
                            println!(
                                "  implemented in this build: {}",
                                if find_operator(&o.name).is_some() { "yes" } else { "no" }
                            );
                            for (title, list) in
                                [("inputs", &o.inputs), ("outputs", &o.outputs), ("parameters", &o.parameters)]
                            {
                                println!("  {title}:");
                                for a in list {
                                    println!("{}", line(a));
                                }
                            }
                        }
                        EntryKind::Element(el) => {
                            if !el.description.is_empty() {
                                println!("  {}", el.description);
                            }
                            println!("  parameters:");
                            for a in &el.parameters {
                                println!("{}", line(a));
                            }
                        }
                    }
                }
            }
            if errors {
                EXIT_INVALID
            } else {
                EXIT_OK
            }
        }
    }
}
