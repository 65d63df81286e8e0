//! A diagnosis as stages of independent simulations, for runs made by other processes (a
//! campaign): each stage is the set of simulations the diagnosis asks for at once that are in
//! neither cache, found by replaying the diagnosis on a [`Simulator`] in planning mode.
//!
//! The first stage is every shared model ([`shared_models`]: the declared model, each base
//! parameter step, each effect at its reference value) on every run of the data; the
//! diagnosis asks for all of them before anything else. Once they are in the disk cache, a
//! replay goes on until its first request with runs missing (a Gauss-Newton step of the
//! refinement, the verifying simulations of the chosen candidate): that request is the next
//! stage (its simulations not cached are the runs to make). A replay that finds every simulation cached is the diagnosis itself, the same as a
//! local `diagnose` on the same folder gives (with 0 simulations and every run a cache hit).

use serde::{Deserialize, Serialize};

use super::{
    diagnose, realisations, shared_models, DiagnoseConfig, Diagnosis, MeasuredData, RunKey,
    Simulator,
};
use crate::error::Result;
use crate::experiments::lab::LabModel;

/// One simulation of a diagnosis: a model on a run of the lab.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannedSimulation {
    /// The complete model.
    pub model: LabModel,
    /// The experiment and its conditions.
    pub run: RunKey,
}

/// The panic payload a planning [`Simulator`] stops a diagnosis with: every simulation of the
/// first request it could not answer from its caches (some of them may be cached).
#[derive(Clone, Debug)]
pub struct Pending(pub Vec<PlannedSimulation>);

/// What a replay of the diagnosis found.
#[derive(Debug)]
pub enum Replay {
    /// Every simulation was cached: the diagnosis.
    Finished(Box<Diagnosis>),
    /// The simulations of the first request with some not in the caches (all of them, cached
    /// or not, in the request's order: the same request gives the same list in every replay).
    Pending(Vec<PlannedSimulation>),
}

/// The first stage of a diagnosis of `data`: every shared model on every run of the data, in a
/// fixed order (models as [`shared_models`] lists them, runs sorted).
pub fn first_simulations(
    cfg: &DiagnoseConfig,
    data: &MeasuredData,
) -> Result<Vec<PlannedSimulation>> {
    let runs = data.runs();
    let k = cfg.lab.model_replicates;
    Ok(shared_models(cfg)?
        .iter()
        .flat_map(|m| {
            let models = realisations(m, k);
            runs.iter().flat_map(move |r| {
                models.clone().into_iter().map(|model| PlannedSimulation {
                    model,
                    run: r.clone(),
                })
            })
        })
        .collect())
}

/// Replay the diagnosis of `data` on `sim` (made a planning simulator here): the diagnosis when
/// every simulation it asks for is cached, else the simulations of its first request with
/// some missing.
pub fn next_simulations(
    cfg: &DiagnoseConfig,
    sim: Simulator,
    data: &MeasuredData,
) -> Result<Replay> {
    let sim = sim.planning();
    let out = quiet_pending(|| diagnose(cfg, &sim, data));
    match out {
        Ok(d) => Ok(Replay::Finished(Box::new(d?))),
        Err(p) => match p.downcast::<Pending>() {
            Ok(pending) => Ok(Replay::Pending(pending.0)),
            Err(other) => std::panic::resume_unwind(other),
        },
    }
}

/// Run `f`, catching its panic; a [`Pending`] payload is not printed by the panic hook (any
/// other panic is, as before).
fn quiet_pending<T>(f: impl FnOnce() -> T) -> std::thread::Result<T> {
    type Hook = Box<dyn Fn(&std::panic::PanicHookInfo<'_>) + Send + Sync>;
    let previous: std::sync::Arc<Hook> = std::sync::Arc::new(std::panic::take_hook());
    let p = previous.clone();
    std::panic::set_hook(Box::new(move |info| {
        if info.payload().downcast_ref::<Pending>().is_none() {
            p(info);
        }
    }));
    let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    std::panic::set_hook(Box::new(move |info| previous(info)));
    out
}
