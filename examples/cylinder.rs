//! The paper's hollow-cylinder angle-of-repose test (placeholder until the repose experiment lands).

fn main() {
    println!("clumpdem cylinder example: the repose experiment is being built (see issue 5).");
}
