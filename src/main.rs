//! The `clumpdem` command line. Exit codes: 0 done, 1 the input was refused or a run failed,
//! 2 the command line itself is wrong (clap's usage errors).

use clap::{Parser, Subcommand};

mod cli;

/// clumpdem: DEM of seeds as sphere clumps, calibrated like the peanut paper.
#[derive(Parser)]
#[command(name = "clumpdem", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Fill a seed shape with spheres and report the clump's fidelity and mass properties.
    Clump(cli::clump::Args),
    /// A single-sphere impact on a wall or a sphere, compared with Hertz theory.
    Impact(cli::impact::Args),
    /// The hollow-cylinder angle-of-repose test.
    Repose(cli::repose::Args),
    /// The paper's sphere-count study (Table 9) on this engine.
    SphereStudy(cli::sphere_study::Args),
    /// Designs of experiments: fit Plackett-Burman, Box-Behnken or central composite data.
    #[command(subcommand)]
    Doe(cli::doe::Command),
    /// Calibrate like the paper: PB, steepest ascent, BBD, optimum, verification, report.
    Calibrate(cli::calibrate::Args),
    /// Campaigns run elsewhere: plan, run-one, status, list, merge, next, slurm (job arrays).
    #[command(subcommand)]
    Campaign(cli::campaign::Command),
    /// Blind measured-style data from a truth model with one hidden effect.
    Synth(cli::synth::Args),
    /// Find the effect the calibrated model lacks in measured data; report before/after.
    Diagnose(cli::diagnose::Args),
    /// How strongly each effect and base parameter moves each observable of a plan.
    Identify(cli::identify::Args),
    /// Print a command's complete default config as TOML (edit it, pass it back with --config).
    Config(cli::config::Args),
}

fn main() {
    clumpdem::study::schedule::run_parallel_loops_here();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Clump(a) => cli::clump::run(a),
        Command::Doe(c) => cli::doe::run(c),
        Command::Impact(a) => cli::impact::run(a),
        Command::Repose(a) => cli::repose::run(a),
        Command::SphereStudy(a) => cli::sphere_study::run(a),
        Command::Calibrate(a) => cli::calibrate::run(a),
        Command::Campaign(c) => cli::campaign::run(c),
        Command::Synth(a) => cli::synth::run(a),
        Command::Diagnose(a) => cli::diagnose::run(a),
        Command::Identify(a) => cli::identify::run(a),
        Command::Config(a) => cli::config::run(a),
    };
    if let Err(e) = result {
        // the reader of our output went away (`clumpdem ... | head`): nothing left to say
        let closed = e.chain().any(|c| {
            c.downcast_ref::<std::io::Error>()
                .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
        });
        if closed {
            std::process::exit(0);
        }
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
