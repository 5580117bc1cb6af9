//! Regions the caller keeps free of hexes: a ball no node of a new hex may lie in. The pipeline
//! uses them where the pyramid stage could not close a quad on the front's mesh: the front runs
//! again with a ball round that quad, which costs the hexes there instead of half the run.

use hmorph_topo::DVec3;
use serde::{Deserialize, Serialize};

/// A ball of space that no node of a hex formed from now on may lie in (its boundary included).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct KeepOut {
    /// The centre.
    pub centre: DVec3,
    /// The radius.
    pub radius: f64,
}

impl KeepOut {
    /// The ball round the nodes `points` (their centroid, out to the farthest of them) grown by
    /// `factor`.
    pub fn around(points: &[DVec3], factor: f64) -> KeepOut {
        let n = points.len().max(1) as f64;
        let centre = points.iter().copied().sum::<DVec3>() / n;
        let radius = points.iter().map(|p| p.distance(centre)).fold(0.0, f64::max) * factor;
        KeepOut { centre, radius }
    }

    /// Whether `p` lies in the ball.
    pub fn contains(&self, p: DVec3) -> bool {
        p.distance_squared(self.centre) <= self.radius * self.radius
    }

    /// Whether `p` lies in any of `regions`.
    pub fn any_contains(regions: &[KeepOut], p: DVec3) -> bool {
        regions.iter().any(|k| k.contains(p))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ball_round_a_square_holds_its_corners_and_not_what_is_beyond() {
        let sq = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        let k = KeepOut::around(&sq, 1.0);
        assert!((k.radius - 0.5f64.sqrt()).abs() < 1e-15);
        assert!(sq.iter().all(|&p| k.contains(p)));
        assert!(!k.contains(DVec3::new(1.1, 1.1, 0.0)));
        assert!(!k.contains(DVec3::new(0.5, 0.5, 0.75)));
        assert!(KeepOut::around(&sq, 1.5).contains(DVec3::new(0.5, 0.5, 0.75)));
    }
}
