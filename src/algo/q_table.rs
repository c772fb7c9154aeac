//! Q-learning's table: the discretiser (observations to keys, action indices to actions), the
//! sparse Q-table that acts exactly like the study's dense zero-initialised one, and its greedy
//! policy.

use std::collections::HashMap;
use std::hash::BuildHasherDefault;

use serde::{Deserialize, Serialize};

use super::q_learning::Feature;
use crate::env::bipedal_walker::ACT_DIM;
use crate::env::{Action, Observation};
use crate::hash::Fnv1a;

/// Maps observations to table keys and action indices to actions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Discretizer {
    pub features: Vec<Feature>,
    pub levels: usize,
}

impl Discretizer {
    /// Bin indices packed into one integer, each feature in as many bits as its bins need.
    pub fn key(&self, obs: &Observation) -> u128 {
        let mut key = 0u128;
        for f in &self.features {
            let bits = usize::BITS - (f.bins - 1).leading_zeros();
            let x = (obs[f.index] as f64 - f.low) / (f.high - f.low) * f.bins as f64;
            let bin = if x.is_nan() { 0 } else { (x.floor().max(0.0) as usize).min(f.bins - 1) };
            key = (key << bits) | bin as u128;
        }
        key
    }

    /// Action index → action, joint 0 most significant (numpy's C-order unravel).
    pub fn action(&self, mut index: usize) -> Action {
        let mut a = [0.0f32; ACT_DIM];
        for j in (0..ACT_DIM).rev() {
            let k = index % self.levels;
            index /= self.levels;
            a[j] = (-1.0 + 2.0 * k as f64 / (self.levels - 1) as f64) as f32;
        }
        a
    }
}

/// A sparse Q-table: per state, the updated actions (sorted) and their values; the rest are 0.
#[derive(Clone, Debug, Default)]
pub struct QTable {
    pub actions: usize,
    pub rows: HashMap<u128, Vec<(u16, f32)>, BuildHasherDefault<Fnv1a>>,
}

impl QTable {
    pub fn new(actions: usize) -> Self {
        Self { actions, rows: HashMap::default() }
    }

    /// (argmax, max) over a row, ties to the lowest index, unset actions counting as 0.
    pub fn best(&self, key: u128) -> (usize, f32) {
        let Some(row) = self.rows.get(&key) else { return (0, 0.0) };
        let mut best: Option<(usize, f32)> = None;
        for &(a, v) in row {
            if best.is_none_or(|(_, bv)| v > bv) {
                best = Some((a as usize, v));
            }
        }
        if row.len() == self.actions {
            return best.expect("a full row");
        }
        // The lowest action never updated (value 0).
        let first_unset = row.iter().enumerate().find(|&(i, &(a, _))| a as usize != i).map_or(row.len(), |(i, _)| i);
        match best {
            Some((a, v)) if v > 0.0 => (a, v),
            Some((a, 0.0)) => (a.min(first_unset), 0.0),
            _ => (first_unset, 0.0),
        }
    }

    pub fn get(&self, key: u128, action: usize) -> f32 {
        self.rows
            .get(&key)
            .and_then(|row| row.binary_search_by_key(&(action as u16), |e| e.0).ok().map(|i| row[i].1))
            .unwrap_or(0.0)
    }

    pub fn set(&mut self, key: u128, action: usize, value: f32) {
        let row = self.rows.entry(key).or_default();
        match row.binary_search_by_key(&(action as u16), |e| e.0) {
            Ok(i) => row[i].1 = value,
            Err(i) => row.insert(i, (action as u16, value)),
        }
    }

    pub fn entries(&self) -> usize {
        self.rows.values().map(Vec::len).sum()
    }

    /// Heap bytes held: rows (key, vector header, hash-table slot) and their entries.
    pub fn bytes(&self) -> usize {
        let slot = std::mem::size_of::<(u128, Vec<(u16, f32)>)>() + 1;
        self.rows.capacity() * slot
            + self.rows.values().map(|r| r.capacity() * std::mem::size_of::<(u16, f32)>()).sum::<usize>()
    }

    pub fn stats(&self) -> QTableStats {
        QTableStats { states: self.rows.len(), entries: self.entries(), bytes: self.bytes(), actions: self.actions }
    }
}

/// How big a Q-table has grown.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct QTableStats {
    /// States seen.
    pub states: usize,
    /// (state, action) values stored (the rest are 0).
    pub entries: usize,
    /// Heap bytes held by the table.
    pub bytes: usize,
    /// Joint actions per state.
    pub actions: usize,
}

/// The greedy policy of a table.
#[derive(Clone, Debug)]
pub struct TabularPolicy {
    pub discretizer: Discretizer,
    pub table: QTable,
}

impl TabularPolicy {
    pub fn act(&self, obs: &Observation) -> Action {
        self.discretizer.action(self.table.best(self.discretizer.key(obs)).0)
    }
}
