//! Gymnasium's ground-contact flags, emulated on our one-polyline ground.
//!
//! Gymnasium sets a lower leg's `ground_contact` in Box2D's `BeginContact` and clears it in
//! `EndContact`. Its ground is one body per terrain segment, so a foot that slides from one
//! segment onto the next gets the next segment's Begin and then the previous one's End in the
//! same step — Box2D walks its contact list newest first, so the older contact's event comes
//! last — and the flag reads 0 while the foot is on the ground. Our ground is one polyline, and
//! the plain flag says whether the shin touches it at all. [`ContactFlag`] replays Box2D's
//! events instead, per terrain piece (a polyline segment, or a hardcore obstacle): a contact
//! exists from the step its piece is first near the shin (rapier keeps a manifold for it), and
//! each step the event of the oldest contact that began or stopped touching decides the flag.

use std::collections::{BTreeMap, BTreeSet};

/// One lower leg's flag as Gymnasium's callbacks leave it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ContactFlag {
    flag: bool,
    /// The terrain pieces near the shin (a Box2D contact would exist) and the step each came near.
    near: BTreeMap<u64, u32>,
    /// The pieces it touched after the last step.
    touching: BTreeSet<u64>,
}

impl ContactFlag {
    /// Takes in step `step`'s contacts, each `(terrain piece, touching)`, and returns the flag.
    pub fn update(&mut self, contacts: &[(u64, bool)], step: u32) -> bool {
        let touching: BTreeSet<u64> = contacts.iter().filter(|c| c.1).map(|c| c.0).collect();
        let near: BTreeMap<u64, u32> =
            contacts.iter().map(|&(piece, _)| (piece, *self.near.get(&piece).unwrap_or(&step))).collect();
        let created = |piece: &u64| near.get(piece).or(self.near.get(piece)).copied().unwrap_or(step);
        // (contact created at, piece, began?): the oldest contact's event is processed last; among
        // contacts created in the same step, the lower piece (further back) counts as older.
        let began = touching.difference(&self.touching).map(|p| (created(p), *p, true));
        let ended = self.touching.difference(&touching).map(|p| (created(p), *p, false));
        if let Some(last) = began.chain(ended).min_by_key(|e| (e.0, e.1)) {
            self.flag = last.2;
        }
        (self.near, self.touching) = (near, touching);
        self.flag
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_foot_sliding_forward_onto_the_next_segment_reads_no_contact_as_in_box2d() {
        let mut f = ContactFlag::default();
        assert!(f.update(&[(4, true)], 1), "lands on segment 4");
        assert!(f.update(&[(4, true), (5, false)], 2), "segment 5 comes near");
        assert!(f.update(&[(4, true), (5, true)], 3), "touches both: Begin(5)");
        // Leaves 4: End(4) comes after any event of the newer contact, so the flag drops while the
        // foot stands on segment 5.
        assert!(!f.update(&[(5, true)], 4));
        assert!(!f.update(&[(5, true)], 5), "no new event: the flag stays 0");
        assert!(!f.update(&[], 6), "lifts off");
        assert!(f.update(&[(5, true)], 7), "lands again: Begin(5)");
    }

    #[test]
    fn within_one_step_the_older_contacts_event_decides() {
        // Segment 4 near since step 1, segment 5 touched from step 2.
        let mut f = ContactFlag::default();
        assert!(!f.update(&[(4, false)], 1));
        assert!(f.update(&[(4, false), (5, true)], 2));
        // One step: Begin(4) and End(5). Contact 4 is the older, so its Begin comes last: 1.
        assert!(f.update(&[(4, true), (5, false)], 3));
        // The other way round: End(4) is the older contact's event: 0, though 5 is touched.
        let mut g = ContactFlag::default();
        assert!(g.update(&[(4, true)], 1));
        assert!(!g.update(&[(4, false), (5, true)], 2));
        let mut h = ContactFlag::default();
        assert!(h.update(&[(4, true), (5, true)], 1), "two Begins at once");
    }
}
