//! The objective the swarms maximise: per-view pixel counts of a model silhouette against the
//! observed one, and how a fitness kind scores them (the CPU twin of the GPU `fitness` stage).

/// Per view: model pixels inside the observed silhouette, and all model pixels.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    pub and: u32,
    pub model: u32,
}

/// The weight of a view whose silhouette is cut by the image border in this frame: the part of
/// the subject outside the picture cannot be fitted, so the view tells less. Not tuned: a view
/// that is cut still says where the rest of the subject is.
pub const BORDER_WEIGHT: f32 = 0.5;

/// A view's weight in the fitness for this frame's silhouette `observed`.
pub fn view_weight(observed: &crate::silhouette::Bitmask) -> f32 {
    border_weight(observed.touches_border())
}

/// The weight of a view whose silhouette reaches the border (`touches_border`) or not.
pub fn border_weight(touches_border: bool) -> f32 {
    if touches_border {
        BORDER_WEIGHT
    } else {
        1.0
    }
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

crate::choices::named_choices!(FitnessKind, "fitness", { Overlap => "overlap", Dice => "dice", Iou => "iou" });

impl FitnessKind {
    /// The code `Params::fitness_kind` carries to the GPU.
    pub fn code(self) -> u32 {
        match self {
            FitnessKind::Overlap => crate::shared::FITNESS_OVERLAP,
            FitnessKind::Dice => crate::shared::FITNESS_DICE,
            FitnessKind::Iou => crate::shared::FITNESS_IOU,
        }
    }

    pub fn from_name(s: &str) -> Option<FitnessKind> {
        FitnessKind::ALL.into_iter().find(|k| k.name() == s)
    }

    /// One view's term; `z` is the observed silhouette's pixel count. A view whose silhouette is
    /// empty in this frame (the subject out of it) scores 0 whatever the model does, so it does
    /// not steer the search.
    pub fn term(self, c: Counts, z: u32) -> f64 {
        // A view that does not see the subject in this frame is left out of the sum.
        if z == 0 {
            return 0.0;
        }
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

    /// The fitness over all views, each view's term times its weight ([`view_weight`]).
    pub fn score_weighted(self, counts: &[Counts], z: &[u32], weights: &[f32]) -> f64 {
        counts.iter().zip(z).zip(weights).map(|((&c, &z), &w)| self.term(c, z) * w as f64).sum()
    }
}
