//! The blind-test campaign of the closed loop: `synth --effect random --seed s` then
//! `diagnose` for s = 1..=N in one process (one shared simulator, so the declared model's
//! runs are simulated once), printing a Markdown table and the success rate.
//!
//! `cargo run --release --example blind_campaign -- [N] [plan] [--no-verify]`

use clumpdem::study::closed_loop::synth::{plan, synth, SynthConfig};
use clumpdem::study::closed_loop::{diagnose, warm, DiagnoseConfig, Simulator};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: u64 = args.first().and_then(|a| a.parse().ok()).unwrap_or(10);
    let plan_name = args
        .get(1)
        .filter(|a| !a.starts_with("--"))
        .map_or("cheap", |s| s);
    let cfg = DiagnoseConfig {
        verify: !args.iter().any(|a| a == "--no-verify"),
        ..DiagnoseConfig::default()
    };
    let runs = plan(plan_name)?;
    let sim = Simulator::new(cfg.lab.clone());
    let t0 = std::time::Instant::now();
    warm(&cfg, &sim, &runs)?;
    println!("| seed | truth | named | fitted RMS before -> after | held-out before -> after |");
    println!("|---|---|---|---|---|");
    let mut right = 0;
    for seed in 1..=n {
        let (data, truth) = synth(
            &SynthConfig::new(cfg.lab.model.clone()),
            &sim,
            &runs,
            "random",
            seed,
        )?;
        let d = diagnose(&cfg, &sim, &data)?;
        let ok = d.effect == truth.effect;
        right += usize::from(ok);
        let fmt = |p: &std::collections::BTreeMap<String, f64>| -> String {
            p.values().map(|v| format!(" ({v:.3})")).collect()
        };
        println!(
            "| {seed} | {}{} | {}{}{} | {:.2} -> {:.2} | {:.2} -> {:.2} |",
            truth.effect,
            fmt(&truth.parameters),
            d.effect,
            fmt(&d.effect_parameters),
            if ok { "" } else { " (wrong)" },
            d.error_before,
            d.error_after,
            d.held_out_error_before,
            d.held_out_error_after
        );
    }
    println!(
        "\n{right} of {n} named correctly ({} plan, {} simulations, {:.0} s, errors {})",
        plan_name,
        sim.simulations.load(std::sync::atomic::Ordering::SeqCst),
        t0.elapsed().as_secs_f64(),
        if cfg.verify {
            "re-simulated"
        } else {
            "first-order"
        }
    );
    Ok(())
}
