//! Which segment of a path one wrap acts on, as OpenSim's `GeometryPath::applyWrapObjects`
//! chooses it.

use nalgebra::Vector3;

use super::{WrapPath, WrapResult};

/// Wrap each segment `points[i] -> points[i + 1]` in turn and choose the one OpenSim 4.6 would:
/// the first whose straight line crosses the surface ([`WrapPath::mandatory`]) at once,
/// otherwise the wrapped segment that lengthens the path least ([`WrapPath::length_change`]).
/// Returns the index `i` of the chosen segment and its wrap, or `None` if no segment wraps.
///
/// `points` are the path points in the wrap's [`WrapRange`](super::WrapRange) that are active,
/// expressed in the wrap object's frame (m). The path module also skips, as OpenSim does, a
/// segment between two tangent points of the same wrap object, and repeats the wraps of a path
/// with several of them until its length settles; that belongs to it, not here.
pub fn choose_segment(
    points: &[Vector3<f64>],
    mut wrap_line: impl FnMut(&Vector3<f64>, &Vector3<f64>) -> WrapResult,
) -> Option<(usize, WrapPath)> {
    let mut best: Option<(usize, WrapPath, f64)> = None;
    for (i, pair) in points.windows(2).enumerate() {
        let (p1, p2) = (&pair[0], &pair[1]);
        if let WrapResult::Wrapped(w) = wrap_line(p1, p2) {
            if w.mandatory {
                return Some((i, w));
            }
            let change = w.length_change(p1, p2);
            if best.as_ref().is_none_or(|(_, _, c)| change < *c) {
                best = Some((i, w, change));
            }
        }
    }
    best.map(|(i, w, _)| (i, w))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wrap::{CylinderTangency, Quadrant, WrapCylinder, WrapSphere};

    #[test]
    fn a_segment_crossing_the_surface_is_chosen_over_a_shorter_wrap() {
        // Segment 0 misses the cylinder; segment 1 crosses it.
        let cylinder = WrapCylinder::new(0.02, 0.2).unwrap();
        let points = [
            Vector3::new(-0.1, 0.05, 0.0),
            Vector3::new(-0.05, 0.021, 0.0),
            Vector3::new(0.1, 0.0, 0.0),
        ];
        let wrap = |a: &Vector3<f64>, b: &Vector3<f64>| {
            cylinder.wrap_line(a, b, Quadrant::All, CylinderTangency::SingleWrap)
        };
        let (i, w) = choose_segment(&points, wrap).expect("segment 1 crosses");
        assert_eq!(i, 1);
        assert!(w.mandatory);
    }

    #[test]
    fn among_optional_wraps_the_least_lengthening_is_chosen() {
        // An unconstrained sphere never reports `mandatory` (OpenSim's `wrapped`), so the
        // segments compete on length change: the one passing nearer the rim lengthens less.
        let sphere = WrapSphere::new(0.02).unwrap();
        let points = [
            Vector3::new(-0.1, 0.0, 0.001),
            Vector3::new(0.1, 0.0, 0.0),
            Vector3::new(0.1, 0.0195, 0.0),
            Vector3::new(-0.1, 0.0195, 0.0),
        ];
        let wrap = |a: &Vector3<f64>, b: &Vector3<f64>| sphere.wrap_line(a, b, Quadrant::All);
        let changes: Vec<Option<f64>> = points
            .windows(2)
            .map(|p| {
                wrap(&p[0], &p[1])
                    .wrapped()
                    .map(|w| w.length_change(&p[0], &p[1]))
            })
            .collect();
        assert!(changes[0].is_some() && changes[2].is_some() && changes[1].is_none());
        assert!(changes[2].unwrap() < changes[0].unwrap());
        let (i, w) = choose_segment(&points, wrap).unwrap();
        assert_eq!(i, 2);
        assert!(!w.mandatory);
        assert!(choose_segment(&points[1..3], wrap).is_none());
    }
}
