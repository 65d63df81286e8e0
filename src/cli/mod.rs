//! One module per subcommand: argument struct and `run`; here what they share: the config
//! flags, the standard-output writer and the parsers of numeric flags.

pub mod calibrate;
pub mod campaign;
pub mod clump;
pub mod config;
pub mod diagnose;
pub mod doe;
pub mod identify;
pub mod impact;
pub mod progress;
pub mod repose;
pub mod sphere_study;
pub mod synth;

use std::io::Write;
use std::path::PathBuf;

use clumpdem::config::{load, read_text, to_toml, Config};

/// Write to standard output like `print!`, returning the error (a closed pipe ends the
/// program quietly in `main`) instead of panicking.
macro_rules! out {
    ($($t:tt)*) => {
        $crate::cli::write_out(format_args!($($t)*))?
    };
}

/// Write a line to standard output like `println!` (see [`out!`]).
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::cli::write_out(format_args!("{}\n", format_args!($($t)*)))?
    };
}

pub(crate) use {out, outln};

/// Write `args` to standard output and flush.
pub fn write_out(args: std::fmt::Arguments) -> std::io::Result<()> {
    let mut o = std::io::stdout().lock();
    o.write_fmt(args)?;
    o.flush()
}

/// The config flags of a command that runs simulations: a file, `--set` assignments and
/// `--print-config`. Order: defaults < `--config` < `--set` < the command's own flags.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ConfigArgs {
    /// Config file (TOML): any subset of the fields `clumpdem config <command>` prints; the rest
    /// keep their defaults.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Set one config field over the file, e.g. `--set cylinder.lift_speed=0.05` (the value
    /// in TOML: 0.05, true, "text", [0, 0, -1]; a plain word is text). Repeatable. A table
    /// with `kind` (e.g. `--set clump.kind=chain --set clump.spheres=5`) replaces the default
    /// table of another kind.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Print the effective config (TOML, runnable with --config) and exit without running.
    #[arg(long)]
    pub print_config: bool,
}

impl ConfigArgs {
    /// The effective config: `base`, the file merged over it, the `--set` assignments, then
    /// `flags` (the command's own flags), checked.
    pub fn resolve<T: Config>(
        &self,
        base: &T,
        flags: impl FnOnce(&mut T) -> anyhow::Result<()>,
    ) -> anyhow::Result<T> {
        let (text, source) = match &self.config {
            Some(p) => (
                Some(read_text(T::ROLE, p)?),
                format!("{} {}", T::ROLE, p.display()),
            ),
            None => (None, T::ROLE.to_string()),
        };
        let mut cfg = load(base, text.as_deref(), &self.set, &source)?;
        flags(&mut cfg)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// With `--print-config`, print `cfg` as TOML and return true (the command then stops).
    pub fn print<T: Config>(&self, cfg: &T) -> anyhow::Result<bool> {
        if self.print_config {
            out!("{}", to_toml(cfg)?);
        }
        Ok(self.print_config)
    }
}

/// A flag's help with the default it overrides: `text [default: value]`.
pub fn with_default(text: &str, value: impl std::fmt::Display) -> String {
    format!("{text} [default: {value}]")
}

/// A parser of a whole-number flag of at least `lo`: a negative or smaller value is refused
/// with the allowed range (pair it with `allow_negative_numbers`, so `-1` reaches it).
pub fn at_least<T>(lo: u64) -> impl Fn(&str) -> Result<T, String> + Clone + Send + Sync + 'static
where
    T: TryFrom<u64> + 'static,
{
    move |s: &str| {
        let v: i128 = s
            .trim()
            .parse()
            .map_err(|_| format!("not a whole number; allowed [{lo}, inf)"))?;
        if v < i128::from(lo) {
            return Err(format!("allowed [{lo}, inf)"));
        }
        u64::try_from(v)
            .ok()
            .and_then(|v| T::try_from(v).ok())
            .ok_or_else(|| "too large".to_string())
    }
}

/// A parser of a random-seed flag: a whole number in [0, 9223372036854775807], what a TOML
/// integer holds (so the config a run records reads back).
pub fn seed_value(s: &str) -> Result<u64, String> {
    let max = i64::MAX as u64;
    match s.trim().parse::<i128>() {
        Ok(v) if (0..=i128::from(max)).contains(&v) => Ok(v as u64),
        _ => Err(format!("allowed [0, {max}]")),
    }
}
