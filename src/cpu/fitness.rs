//! `cpu::fitness`: pixel counts of a model mask against the observed silhouette (the GPU's raster
//! counts them as it fills); `pso::fitness` turns them into the score, as the GPU `fitness` stage does.

use crate::pso::fitness::Counts;
use crate::silhouette::Bitmask;

/// The counts of one model mask against one observed mask.
pub fn fitness_counts(model: &Bitmask, observed: &Bitmask) -> Counts {
    Counts { and: model.and_count(observed) as u32, model: model.count() as u32 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pso::fitness::FitnessKind;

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
