//! Progress bars of single runs on stderr: one bar per replicate with its phase (filling,
//! settling, lifting, final settling), simulated time and ETA. Hidden when stderr is not a
//! terminal or with `--quiet`; the spinner of a diagnosis's simulations.

use std::io::IsTerminal;

use clumpdem::experiments::repose::{Phase, Progress};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

/// The bars of a `repose` command's replicates.
pub struct ReposeBars {
    bars: Vec<ProgressBar>,
    seeds: usize,
}

impl ReposeBars {
    /// Bars for `replicates` runs of `seeds` seeds, or `None` when they are not to be shown.
    pub fn new(replicates: usize, seeds: usize, quiet: bool) -> Option<Self> {
        if quiet || !std::io::stderr().is_terminal() {
            return None;
        }
        let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
        let style = ProgressStyle::with_template("{prefix} [{bar:30}] {msg} (ETA {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
        let bars = (0..replicates)
            .map(|k| {
                let b = multi.add(ProgressBar::new(1000));
                b.set_style(style.clone());
                b.set_prefix(format!("replicate {}/{replicates}", k + 1));
                b.set_message("waiting");
                b
            })
            .collect();
        Some(ReposeBars { bars, seeds })
    }

    /// Show replicate `k`'s progress: the bar is the simulated time over the time the run ends
    /// at the latest (it ends earlier when the pile comes to rest).
    pub fn observe(&self, k: usize, p: &Progress) {
        let Some(bar) = self.bars.get(k) else { return };
        let phase = match p.phase {
            Phase::Fill if p.seeds < self.seeds => "filling",
            Phase::Fill => "settling",
            Phase::Lift => "lifting",
            Phase::Settle => "final settling",
        };
        let ms = |t: f64| (1e3 * t).max(0.0) as u64;
        bar.set_length(ms(p.end_at_most).max(1));
        bar.set_position(ms(p.time));
        bar.set_message(format!(
            "{phase:<14} t = {:.3} s simulated, {} seeds",
            p.time, p.seeds
        ));
    }

    /// Clear the bars.
    pub fn finish(&self) {
        for b in &self.bars {
            b.finish_and_clear();
        }
    }
}

/// A spinner on stderr counting the simulations of a diagnosis, with the one in progress and
/// the elapsed time; hidden when stderr is not a terminal or with `quiet`.
pub fn simulations_spinner(quiet: bool) -> indicatif::ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new_spinner();
    b.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} {pos} simulations in {elapsed} ({per_sec}): {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
    );
    b.enable_steady_tick(std::time::Duration::from_millis(200));
    b
}
