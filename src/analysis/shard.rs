//! Sharding: a run of the K-th of N (`--shard K/N`) runs the K-th of N contiguous, deterministic slices
//! of an ensemble's members, so a large run spreads over machines and
//! `fullcar merge` joins the slices into the file one run would have written.

use std::ops::Range;

/// Why a shard spec was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShardError {
    /// Not a shard: K outside 1 to N.
    #[error("shard {0} is not K/N with 1 <= K <= N (e.g. 3/8)")]
    Form(String),
    /// More shards than members.
    #[error("shard {k}/{n}: {members} members cannot be split into {n} non-empty shards")]
    TooMany {
        /// The shard asked for.
        k: usize,
        /// The number of shards.
        n: usize,
        /// The members to share out.
        members: usize,
    },
}

/// The K-th (1-based) of N shards.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    /// This shard's number, from 1.
    pub k: usize,
    /// The number of shards.
    pub n: usize,
}

impl Shard {
    /// This shard's members of `total`: [(k−1)·total/n, k·total/n)
    /// (computed without overflow).
    pub fn range(&self, total: usize) -> Result<Range<usize>, ShardError> {
        if self.k == 0 || self.k > self.n {
            return Err(ShardError::Form(format!("{}/{}", self.k, self.n)));
        }
        if self.n > total {
            return Err(ShardError::TooMany {
                k: self.k,
                n: self.n,
                members: total,
            });
        }
        let at = |k: usize| (k as u128 * total as u128 / self.n as u128) as usize;
        Ok(at(self.k - 1)..at(self.k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_tile_the_members() {
        let mut covered = Vec::new();
        for k in 1..=7 {
            covered.extend(Shard { k, n: 7 }.range(100).unwrap());
        }
        assert_eq!(covered, (0..100).collect::<Vec<_>>());
        assert!(Shard { k: 0, n: 3 }.range(9).is_err() && Shard { k: 4, n: 3 }.range(9).is_err());
        assert!(Shard { k: 1, n: 5 }.range(3).is_err());
    }
}
