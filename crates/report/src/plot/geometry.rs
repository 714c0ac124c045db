//! Polyline geometry in data coordinates: zero-order-hold steps and clipping to the plot
//! rectangle (plotters itself does not clip lines to the plotting area).

use super::decimate::Point;

/// Axis-aligned rectangle `[x0, x1] x [y0, y1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
}

impl Rect {
    fn contains(&self, (x, y): Point) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }
}

/// Zero-order hold: each sample keeps its value until the next sample's x.
pub fn step(line: &[Point]) -> Vec<Point> {
    let mut out = Vec::with_capacity(line.len().saturating_mul(2));
    let mut prev: Option<Point> = None;
    for &p in line {
        if let Some((_, y_prev)) = prev {
            out.push((p.0, y_prev));
        }
        out.push(p);
        prev = Some(p);
    }
    out
}

/// Clips a polyline to `r`, splitting it where it leaves and re-enters. A one-point polyline
/// stays a one-point polyline if inside `r` (drawn as a dot).
pub fn clip(line: &[Point], r: Rect) -> Vec<Vec<Point>> {
    let mut out = Vec::new();
    if let [p] = line {
        if r.contains(*p) {
            out.push(vec![*p]);
        }
        return out;
    }
    let mut current: Vec<Point> = Vec::new();
    for w in line.windows(2) {
        let &[p0, p1] = w else { continue };
        let Some((a, b)) = clip_segment(p0, p1, r) else {
            continue;
        };
        if current.last() != Some(&a) {
            if current.len() > 1 {
                out.push(std::mem::take(&mut current));
            } else {
                current.clear();
            }
            current.push(a);
        }
        current.push(b);
    }
    if current.len() > 1 {
        out.push(current);
    }
    out
}

/// Liang–Barsky clipping of the segment `p0 p1` (Y.-D. Liang, B. A. Barsky, "A New Concept and
/// Method for Line Clipping", ACM TOG 3(1), 1984). Unclipped ends are returned bit-exact, so
/// consecutive inside segments join.
fn clip_segment(p0: Point, p1: Point, r: Rect) -> Option<(Point, Point)> {
    let (dx, dy) = (p1.0 - p0.0, p1.1 - p0.1);
    let mut t0 = 0.0_f64;
    let mut t1 = 1.0_f64;
    for (p, q) in [
        (-dx, p0.0 - r.x0),
        (dx, r.x1 - p0.0),
        (-dy, p0.1 - r.y0),
        (dy, r.y1 - p0.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                if t > t1 {
                    return None;
                }
                t0 = t0.max(t);
            } else {
                if t < t0 {
                    return None;
                }
                t1 = t1.min(t);
            }
        }
    }
    let at = |t: f64| (p0.0 + t * dx, p0.1 + t * dy);
    let a = if t0 > 0.0 { at(t0) } else { p0 };
    let b = if t1 < 1.0 { at(t1) } else { p1 };
    let finite = a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite();
    finite.then_some((a, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    const UNIT: Rect = Rect {
        x0: 0.0,
        x1: 1.0,
        y0: 0.0,
        y1: 1.0,
    };

    #[test]
    fn step_holds_previous_value() {
        assert_eq!(
            step(&[(0.0, 0.0), (1.0, 1.0), (2.0, 0.0)]),
            vec![(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (2.0, 1.0), (2.0, 0.0)]
        );
        assert!(step(&[]).is_empty());
    }

    #[test]
    fn inside_line_is_unchanged() {
        let l = vec![(0.1, 0.1), (0.5, 0.9), (0.9, 0.2)];
        assert_eq!(clip(&l, UNIT), vec![l]);
    }

    #[test]
    fn excursion_above_splits_the_line_at_the_border() {
        // Up through y = 1 at x = 0.25, back down at x = 0.75 (hand-computed intersections).
        let l = [(0.0, 0.5), (0.5, 1.5), (1.0, 0.5)];
        assert_eq!(
            clip(&l, UNIT),
            vec![vec![(0.0, 0.5), (0.25, 1.0)], vec![(0.75, 1.0), (1.0, 0.5)]]
        );
    }

    #[test]
    fn segment_crossing_the_whole_rect_is_cut_at_both_sides() {
        let l = [(-1.0, 0.5), (2.0, 0.5)];
        assert_eq!(clip(&l, UNIT), vec![vec![(0.0, 0.5), (1.0, 0.5)]]);
        assert!(clip(&[(-1.0, 2.0), (2.0, 2.0)], UNIT).is_empty());
    }

    #[test]
    fn single_points() {
        assert_eq!(clip(&[(0.5, 0.5)], UNIT), vec![vec![(0.5, 0.5)]]);
        assert!(clip(&[(1.5, 0.5)], UNIT).is_empty());
        assert!(clip(&[], UNIT).is_empty());
    }

    #[test]
    fn overflowing_segment_is_dropped_not_drawn() {
        let l = [(-f64::MAX, -f64::MAX), (f64::MAX, f64::MAX)];
        // dx overflows to infinity; the result must not contain non-finite points.
        for part in clip(&l, UNIT) {
            assert!(part.iter().all(|p| p.0.is_finite() && p.1.is_finite()));
        }
    }
}
