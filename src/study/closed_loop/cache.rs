//! The loop's simulations on disk: one JSON file per run in a folder (the diagnosis' output
//! folder), named by a hash of the complete simulation config (the lab's experiment configs,
//! the model with its random seed, the experiment and its conditions). The file holds the full
//! key, so a hash collision is a miss, not a wrong result. A re-run after a failure reads
//! every finished run back and simulates nothing twice.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// A folder of finished runs.
#[derive(Clone, Debug)]
pub struct DiskCache {
    dir: PathBuf,
}

/// One finished run as stored: the key and the observables (`null` where not a number).
#[derive(Serialize, Deserialize)]
struct Entry {
    key: String,
    observables: BTreeMap<String, Option<f64>>,
}

impl DiskCache {
    /// The cache in `dir` (created if missing).
    pub fn open(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        Ok(DiskCache { dir: dir.into() })
    }

    /// The file of `key` (`<dir>/<hash of the key, 16 hex digits>.json`).
    pub fn path(&self, key: &str) -> PathBuf {
        self.dir.join(format!("{:016x}.json", fnv1a(key)))
    }

    /// The observables stored under `key`, if any (an unreadable file is a miss).
    pub fn get(&self, key: &str) -> Option<BTreeMap<String, f64>> {
        let text = std::fs::read_to_string(self.path(key)).ok()?;
        let e: Entry = serde_json::from_str(&text).ok()?;
        (e.key == key).then(|| {
            e.observables
                .into_iter()
                .map(|(k, v)| (k, v.unwrap_or(f64::NAN)))
                .collect()
        })
    }

    /// Store `observables` under `key` (written atomically).
    pub fn put(&self, key: &str, observables: &BTreeMap<String, f64>) -> Result<()> {
        let e = Entry {
            key: key.into(),
            observables: observables
                .iter()
                .map(|(k, v)| (k.clone(), v.is_finite().then_some(*v)))
                .collect(),
        };
        let json = serde_json::to_string(&e).map_err(|e| Error::invalid(e.to_string()))?;
        crate::output::write_atomic(&self.path(key), json.as_bytes())
    }
}

/// The 64-bit FNV-1a hash of `text` (stable across builds and platforms).
pub fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stores_and_reads_back_by_the_full_key() {
        let dir = std::env::temp_dir().join(format!("clumpdem-cache-{}", std::process::id()));
        let c = DiskCache::open(&dir).unwrap();
        let v = BTreeMap::from([("a".to_string(), 1.5), ("b".to_string(), f64::NAN)]);
        assert!(c.get("k1").is_none());
        c.put("k1", &v).unwrap();
        let back = c.get("k1").unwrap();
        assert_eq!(back["a"], 1.5);
        assert!(back["b"].is_nan());
        assert!(c.get("k2").is_none());
        assert_eq!(fnv1a(""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a("a"), 0xaf63_dc4c_8601_ec8c);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
