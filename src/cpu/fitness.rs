//! `cpu::fitness`: pixel counts of a model mask against the observed silhouette, and the fitness
//! functions built on them. The GPU `fitness` stage computes the same integer counts.

use crate::silhouette::Bitmask;

/// Per view: model pixels inside the observed silhouette, and all model pixels.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    pub and: u32,
    pub model: u32,
}

/// The counts of one model mask against one observed mask.
pub fn fitness_counts(model: &Bitmask, observed: &Bitmask) -> Counts {
    Counts { and: model.and_count(observed) as u32, model: model.count() as u32 }
}

/// How counts become a score (higher is better), chosen by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FitnessKind {
    /// The paper's Eq. 5: sum over views of |O and M| / |O|. Blind to model pixels outside O.
    Overlap,
    /// Sum over views of the Dice coefficient 2|O and M| / (|O| + |M|): also penalises model pixels
    /// outside the observed silhouette.
    Dice,
    /// Sum over views of |O and M| / |O or M|.
    Iou,
}

impl FitnessKind {
    pub const ALL: [FitnessKind; 3] = [FitnessKind::Overlap, FitnessKind::Dice, FitnessKind::Iou];

    pub fn name(self) -> &'static str {
        match self {
            FitnessKind::Overlap => "overlap",
            FitnessKind::Dice => "dice",
            FitnessKind::Iou => "iou",
        }
    }

    pub fn from_name(s: &str) -> Option<FitnessKind> {
        FitnessKind::ALL.into_iter().find(|k| k.name() == s)
    }

    /// One view's term; `z` is the observed silhouette's pixel count (never zero: captures with an
    /// empty silhouette are refused on load).
    pub fn term(self, c: Counts, z: u32) -> f64 {
        let (and, m, z) = (c.and as f64, c.model as f64, z as f64);
        match self {
            FitnessKind::Overlap => and / z,
            FitnessKind::Dice => 2.0 * and / (z + m),
            FitnessKind::Iou => and / (z + m - and),
        }
    }

    /// The fitness over all views.
    pub fn score(self, counts: &[Counts], z: &[u32]) -> f64 {
        counts.iter().zip(z).map(|(&c, &z)| self.term(c, z)).sum()
    }
}

impl std::str::FromStr for FitnessKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        FitnessKind::from_name(s).ok_or_else(|| format!("unknown fitness `{s}` (choose overlap, dice or iou)"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_scores_by_hand() {
        let (mut o, mut m) = (Bitmask::new(64, 2), Bitmask::new(64, 2));
        o.set_span(0, 0, 40); // 40 observed
        m.set_span(0, 20, 60); // 40 model, 20 inside
        let c = fitness_counts(&m, &o);
        assert_eq!(c, Counts { and: 20, model: 40 });
        assert_eq!(FitnessKind::Overlap.term(c, 40), 0.5);
        assert_eq!(FitnessKind::Dice.term(c, 40), 0.5);
        assert_eq!(FitnessKind::Iou.term(c, 40), 20.0 / 60.0);
        // A model that covers everything scores 1 on the paper's fitness, but not on Dice.
        m.set_span(1, 0, 64);
        m.set_span(0, 0, 64);
        let c = fitness_counts(&m, &o);
        assert_eq!(FitnessKind::Overlap.term(c, 40), 1.0);
        assert!(FitnessKind::Dice.term(c, 40) < 0.5);
    }
}
