//! `msml solve SCENE.xml` / `msml solve DECK.inp -o DIR`.
//!
//! An Abaqus/CalculiX deck (a `.inp` whose first line that is not a comment is a `*KEYWORD`) is read by
//! msml-abaqus, solved by the msml-fem nonlinear solver and written as `DIR/<deck stem>.pvd` with one `.vtu` per
//! converged increment (see `msml_abaqus::results`); any other file is a HiFlow3 scene, as before.
//!
//! Scenes: run the msml elasticity solver on a HiFlow3 scene file (as written by the `hiflow3`
//! exporter, e.g. after `numParallelProcessesOnCPU="0"`), with its `.inp` mesh and BC data resolved against the
//! scene's folder. Results go to `OutputPathAndPrefix` (default `SimResults/hf3_elastsim_`): by default one
//! `<prefix>_solution.vtkhdf` series (the mesh once, the displacement every `VisPerXTs` steps), with
//! `--format pvd` one `.vtu` per `VisPerXTs` steps and a `.pvd` index; both with a `.series.json` sidecar
//! (material, contact area, largest displacement).
//!
//! Exit codes: 0 ok, 1 invalid input (scene, BC data, mesh or an unsupported setting; the message names
//! `file:line:column` where the file has positions), 2 the solve failed (non-convergence, NaN, output error),
//! 130 interrupted by Ctrl-C.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use msml_hiflow3::solve::{solve_scene_file_as, ResultFormat, SolveHooks};

/// Arguments of `msml solve`.
#[derive(Debug, clap::Args)]
pub struct SolveArgs {
    /// The HiFlow3 scene file (`<namebase>_<object>_hf3.xml`), or an Abaqus/CalculiX deck (`.inp`).
    pub scene: PathBuf,
    /// Output folder for a deck's results (`<deck stem>.pvd` and its `.vtu` files); required for decks. Scenes
    /// name their output in the scene (`OutputPathAndPrefix`).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Print only errors and the final summary (no progress, no notes).
    #[arg(short, long)]
    pub quiet: bool,
    /// Result series of a scene: `vtkhdf` (one `<prefix>_solution.vtkhdf`, the mesh once, the displacement per
    /// step) or `pvd` (a `.vtu` per output step with the mesh and `u0,u1,u2`, and the `.pvd` index).
    #[arg(long, value_name = "FORMAT", default_value = "vtkhdf", value_parser = ["vtkhdf", "pvd"])]
    pub format: String,
    /// Store the displacement as Float32 (`--format vtkhdf` only).
    #[arg(long)]
    pub float32: bool,
}

/// Where progress and notes go: an indicatif bar on a terminal, plain lines otherwise.
enum Sink {
    Bar(indicatif::ProgressBar),
    Lines { last_percent: Mutex<i64> },
}

impl Sink {
    fn new(quiet: bool) -> Sink {
        if !quiet && std::io::stderr().is_terminal() {
            let style = indicatif::ProgressStyle::with_template(
                "{spinner} step {pos}/{len} [{bar:40}] {percent:>3}% {elapsed:>4} eta {eta:>4} {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> ");
            Sink::Bar(indicatif::ProgressBar::new(1).with_style(style))
        } else {
            Sink::Lines { last_percent: Mutex::new(-1) }
        }
    }
    fn progress(&self, done: usize, total: usize, quiet: bool) {
        match self {
            Sink::Bar(b) => {
                b.set_length(total.max(1) as u64);
                b.set_position(done as u64);
            }
            Sink::Lines { last_percent } => {
                if quiet {
                    return;
                }
                // One line per 10 % (and the last step), so logs of long runs stay short.
                let pct = if total == 0 { 100 } else { (100 * done / total) as i64 };
                let mut last = last_percent.lock().unwrap();
                if pct / 10 > *last / 10 || (done == total && *last != 100) {
                    *last = pct;
                    eprintln!("msml solve: step {done}/{total} ({pct} %)");
                }
            }
        }
    }
    fn line(&self, s: &str, quiet: bool) {
        if quiet && !s.contains("warning") {
            return;
        }
        match self {
            Sink::Bar(b) => b.println(s),
            Sink::Lines { .. } => eprintln!("{s}"),
        }
    }
    fn finish(&self) {
        if let Sink::Bar(b) = self {
            b.finish_and_clear();
        }
    }
}

/// Whether `path` is an Abaqus/CalculiX deck: a `.inp` whose first meaningful line is a `*KEYWORD`.
fn is_deck(path: &std::path::Path) -> bool {
    let inp = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("inp"));
    // The first 64 KiB decide (a UCD mesh starts with its counts, a deck with `*HEADING`/`*NODE` or comments).
    inp && std::fs::File::open(path).ok().is_some_and(|f| {
        use std::io::Read;
        let mut head = Vec::new();
        let _ = f.take(65536).read_to_end(&mut head);
        msml_abaqus::looks_like_deck(&String::from_utf8_lossy(&head))
    })
}

fn main_deck(args: &SolveArgs, cancel: Arc<AtomicBool>) -> i32 {
    let Some(out) = &args.output else {
        eprintln!(
            "msml solve: usage: `{}` is an Abaqus/CalculiX deck: give the output folder with -o DIR",
            args.scene.display()
        );
        return 64;
    };
    let t0 = Instant::now();
    let quiet = args.quiet;
    let mut log = |m: &str| {
        if !quiet || m.contains("warning") {
            eprintln!("{m}");
        }
    };
    let cancelled = || cancel.load(Ordering::SeqCst);
    match msml_abaqus::solve_deck(&args.scene, out, &mut log, &cancelled) {
        Ok(o) => {
            println!(
                "msml solve: {} increments ({} Newton iterations, {} cutbacks) in {:.1} s; {} result files, index {}",
                o.increments,
                o.iterations,
                o.cutbacks,
                t0.elapsed().as_secs_f64(),
                o.files.len(),
                o.index.display()
            );
            0
        }
        Err(e) => {
            let what = match e.exit_code() {
                1 => "invalid input",
                130 => "interrupted",
                _ => "solve failed",
            };
            eprintln!("msml solve: {what}: {e}");
            e.exit_code()
        }
    }
}

/// Entry point of `msml solve`; returns the process exit code.
pub fn main(args: SolveArgs) -> i32 {
    let cancel = Arc::new(AtomicBool::new(false));
    if is_deck(&args.scene) {
        crate::run::install_ctrlc(cancel.clone());
        return main_deck(&args, cancel);
    }
    if args.output.is_some() {
        eprintln!(
            "msml solve: usage: -o applies to Abaqus/CalculiX decks; a scene names its output in OutputPathAndPrefix"
        );
        return 64;
    }
    crate::run::install_ctrlc(cancel.clone());
    let sink = Sink::new(args.quiet);
    let quiet = args.quiet;
    let t0 = Instant::now();
    let mut progress = |done: usize, total: usize| sink.progress(done, total, quiet);
    let mut log = |m: &str| sink.line(m, quiet);
    let cancelled = || cancel.load(Ordering::SeqCst);
    let format = match args.format.as_str() {
        "pvd" => ResultFormat::Pvd,
        _ => ResultFormat::VtkHdf { float32: args.float32 },
    };
    let result = solve_scene_file_as(
        &args.scene,
        &mut SolveHooks { progress: &mut progress, log: &mut log, cancelled: &cancelled },
        format,
    );
    sink.finish();
    match result {
        Ok(out) => {
            println!(
                "msml solve: {} steps in {:.1} s ({} factorisations, {} linear iterations); {} result files, index {}; final contact area {:.1} mm²",
                out.steps,
                t0.elapsed().as_secs_f64(),
                out.factorisations,
                out.linear_iterations,
                out.files.len(),
                out.index.display(),
                out.final_contact_area
            );
            0
        }
        Err(e) => {
            let what = if e.is_invalid_input() { "invalid input" } else { "solve failed" };
            eprintln!("msml solve: {what}: {}", crate::cli::render_coded(&e));
            if matches!(e, msml_hiflow3::solve::SolveError::Cancelled) {
                crate::cli::EXIT_CANCELLED
            } else if e.is_invalid_input() {
                crate::cli::EXIT_INVALID
            } else {
                crate::cli::EXIT_TASK_FAILED
            }
        }
    }
}
