//! A run's *identity*: a SHA-256 over everything that determines its
//! results — the command, the effective parameters, grids, schedule, engine
//! and precision, record choices and a format version — and nothing that
//! does not (output paths, threads). Checkpoint journals and shard manifests
//! carry it, so a resume or merge of different runs is refused with what
//! differs. It lives with the analyses (whose journals check it); the run
//! records of `output` carry it.

use crate::model::params::{TireContact, TABLE};
use crate::model::Params;
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};
use sha2::{Digest, Sha256};
use std::path::Path;

/// Version of what the identity covers and of the record's layout.
pub const FORMAT: u32 = 1;

/// The SHA-256 of `bytes`, in lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

pub(crate) fn hex(digest: &[u8]) -> String {
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// The effective parameter table: every key with its value.
pub fn params_json(p: &Params) -> Value {
    let mut m = Map::new();
    for s in TABLE {
        m.insert(s.key.into(), json!(p.get(s.key)));
    }
    m.insert(TireContact::KEY.into(), json!(p.tire_contact.name()));
    Value::Object(m)
}

/// What determines a run's results, and its hash.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Identity {
    /// SHA-256 over the format, the command and the determinants (hex).
    pub hash: String,
    /// The determinants: parameters, schedule, grids, engine.
    pub determinants: Value,
}

impl Identity {
    /// The identity of `command` run on `determinants` (a JSON object:
    /// serde_json's maps are sorted, so equal determinants hash equally).
    pub fn new(command: &str, determinants: Value) -> Identity {
        let d = json!({ "format": FORMAT, "command": command, "run": determinants });
        Identity {
            hash: sha256_hex(d.to_string().as_bytes()),
            determinants: d,
        }
    }

    /// This identity with one more determinant `key` (what a file's content
    /// depends on beyond the run's: a checkpoint journal of one shard holds
    /// that shard's members only, so the shard is part of its identity while
    /// the shards of one run share the run's).
    pub fn with(&self, key: &str, value: Value) -> Identity {
        let mut d = self.determinants.clone();
        if let Value::Object(m) = &mut d {
            m.insert(key.to_string(), value);
        }
        Identity {
            hash: sha256_hex(d.to_string().as_bytes()),
            determinants: d,
        }
    }

    /// What differs between `self` (this run) and `other` (a file's), one
    /// "key: value here, value there" each; empty when they are the same run.
    pub fn differences(&self, other: &Identity) -> Vec<String> {
        let mut out = Vec::new();
        diff("", &self.determinants, &other.determinants, &mut out);
        if out.is_empty() && self.hash != other.hash {
            out.push(format!("hash {} here, {} there", self.hash, other.hash));
        }
        out
    }

    /// Refuses `other` (the identity `file` carries) unless it is this run's.
    pub fn require_same(
        &self,
        other: &Identity,
        file: &Path,
    ) -> Result<(), crate::ensemble::checkpoint::OtherRun> {
        let differences = self.differences(other);
        if differences.is_empty() {
            return Ok(());
        }
        Err(crate::ensemble::checkpoint::OtherRun {
            file: file.to_path_buf(),
            differences,
        })
    }
}

fn diff(at: &str, a: &Value, b: &Value, out: &mut Vec<String>) {
    let name = |k: &str| {
        if at.is_empty() {
            k.to_string()
        } else {
            format!("{at}.{k}")
        }
    };
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys: std::collections::BTreeSet<&String> = x.keys().chain(y.keys()).collect();
            for k in keys {
                let null = Value::Null;
                diff(
                    &name(k),
                    x.get(k).unwrap_or(&null),
                    y.get(k).unwrap_or(&null),
                    out,
                );
            }
        }
        _ if a != b => out.push(format!(
            "{}: {} here, {} there",
            if at.is_empty() { "run" } else { at },
            short(a),
            short(b)
        )),
        _ => {}
    }
}

/// A value as a difference shows it: whole when short, else its kind.
fn short(v: &Value) -> String {
    let text = v.to_string();
    match v {
        _ if text.len() <= 48 => text,
        Value::Object(_) => "{...}".into(),
        Value::Array(_) => "[...]".into(),
        _ => {
            let cut = text.char_indices().nth(40).map_or(text.len(), |c| c.0);
            format!("{}...", &text[..cut])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identities_hash_their_determinants_and_say_what_differs() {
        let p = Params::default();
        let a = Identity::new("sweep", json!({"params": params_json(&p), "step": 0.001}));
        let same = Identity::new("sweep", json!({"step": 0.001, "params": params_json(&p)}));
        assert_eq!(a, same, "key order does not matter");
        let q = Params { d_n: 1.2, ..p };
        let b = Identity::new("sweep", json!({"params": params_json(&q), "step": 0.001}));
        assert_ne!(a.hash, b.hash);
        assert_eq!(
            a.differences(&b),
            vec!["run.params.d_n: 1.0 here, 1.2 there"]
        );
        let err = a.require_same(&b, Path::new("j.json")).unwrap_err();
        assert_eq!(err.differences.len(), 1);
        let err = err.to_string();
        assert!(
            err.contains("j.json belongs to another run") && err.contains("d_n"),
            "{err}"
        );
        let c = Identity::new("basin", json!({"params": params_json(&p), "step": 0.001}));
        assert_eq!(
            a.differences(&c),
            vec!["command: \"sweep\" here, \"basin\" there"]
        );
        assert_eq!(sha256_hex(b"abc").len(), 64);
        assert!(sha256_hex(b"abc").starts_with("ba7816bf"));
    }
}
