//! Plane geometry in arena units (d.u., y up): points, segments, discs and the
//! ray and distance queries the simulator needs. Everything is `f64` and uses
//! only IEEE basic operations (and `sqrt`, which IEEE rounds exactly), so the
//! results are bit-identical on every platform.

use serde::{Deserialize, Serialize};

/// A point or vector in the arena plane.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Vec2 {
    /// Horizontal coordinate, d.u.
    pub x: f64,
    /// Vertical coordinate, d.u. (y points up).
    pub y: f64,
}

impl Vec2 {
    /// The point `(x, y)`.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// The unit vector at `angle_rad` from the +x axis (counter-clockwise).
    pub fn from_angle(angle_rad: f64) -> Self {
        Self::new(libm::cos(angle_rad), libm::sin(angle_rad))
    }

    /// Component-wise sum `self + o`.
    pub fn plus(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }

    /// Component-wise difference `self - o` (the vector from `o` to `self`).
    pub fn minus(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }

    /// The vector multiplied by `k`.
    pub fn scale(self, k: f64) -> Vec2 {
        Vec2::new(self.x * k, self.y * k)
    }

    /// The dot product `x * o.x + y * o.y`.
    pub fn dot(self, o: Vec2) -> f64 {
        self.x * o.x + self.y * o.y
    }

    /// The z component of the 3D cross product: positive when `o` lies
    /// counter-clockwise of `self`.
    pub fn cross(self, o: Vec2) -> f64 {
        self.x * o.y - self.y * o.x
    }

    /// Euclidean length, `sqrt(x * x + y * y)`.
    pub fn length(self) -> f64 {
        self.dot(self).sqrt()
    }

    /// Whether both coordinates are finite (neither NaN nor infinite).
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

/// A line segment from `a` to `b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// First end point, d.u.
    pub a: Vec2,
    /// Second end point, d.u.
    pub b: Vec2,
}

impl Segment {
    /// The segment from `a` to `b`.
    pub const fn new(a: Vec2, b: Vec2) -> Self {
        Self { a, b }
    }

    /// Distance from `a` to `b`, d.u.
    pub fn length(&self) -> f64 {
        self.b.minus(self.a).length()
    }

    /// The point of the segment nearest to `p`.
    pub fn closest_point(&self, p: Vec2) -> Vec2 {
        let ab = self.b.minus(self.a);
        let len2 = ab.dot(ab);
        if len2 == 0.0 {
            return self.a;
        }
        let t = (p.minus(self.a).dot(ab) / len2).clamp(0.0, 1.0);
        self.a.plus(ab.scale(t))
    }

    /// Euclidean distance from `p` to the segment.
    pub fn distance_to(&self, p: Vec2) -> f64 {
        self.closest_point(p).minus(p).length()
    }

    /// Distance along the ray `origin + t * dir` (`dir` a unit vector) to the
    /// segment, if the ray meets it at some `t >= 0`.
    pub fn ray_hit(&self, origin: Vec2, dir: Vec2) -> Option<f64> {
        let e = self.b.minus(self.a);
        let denom = dir.cross(e);
        let w = self.a.minus(origin);
        if denom == 0.0 {
            // Parallel: a collinear segment is hit at its nearer end.
            if w.cross(dir) != 0.0 {
                return None;
            }
            let ta = w.dot(dir);
            let tb = self.b.minus(origin).dot(dir);
            let t = match (ta >= 0.0, tb >= 0.0) {
                (true, true) => ta.min(tb),
                (false, false) => return None,
                _ => 0.0,
            };
            return Some(t);
        }
        let t = w.cross(e) / denom;
        let s = w.cross(dir) / denom;
        if t >= 0.0 && (0.0..=1.0).contains(&s) {
            Some(t)
        } else {
            None
        }
    }
}

/// A disc with its centre and radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    /// Centre, d.u.
    pub center: Vec2,
    /// Radius, d.u. (positive in a validated arena).
    pub radius: f64,
}

impl Disc {
    /// Distance from `p` to the disc (0 inside it).
    pub fn distance_to(&self, p: Vec2) -> f64 {
        (p.minus(self.center).length() - self.radius).max(0.0)
    }

    /// Distance along the ray `origin + t * dir` (`dir` a unit vector) to the
    /// disc's boundary; 0 when the origin is inside.
    pub fn ray_hit(&self, origin: Vec2, dir: Vec2) -> Option<f64> {
        let oc = origin.minus(self.center);
        let b = oc.dot(dir);
        let c = oc.dot(oc) - self.radius * self.radius;
        if c <= 0.0 {
            return Some(0.0);
        }
        let disc = b * b - c;
        if disc < 0.0 {
            return None;
        }
        let t = -b - disc.sqrt();
        (t >= 0.0).then_some(t)
    }
}

/// Whether `p` lies inside the closed polygon `points` (even-odd rule).
pub fn point_in_polygon(p: Vec2, points: &[Vec2]) -> bool {
    let mut inside = false;
    let n = points.len();
    for i in 0..n {
        let a = points[i];
        let b = points[(i + n - 1) % n];
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if p.x < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// Twice the signed area of a polygon (positive when counter-clockwise).
pub fn polygon_area2(points: &[Vec2]) -> f64 {
    let n = points.len();
    (0..n).map(|i| points[i].cross(points[(i + 1) % n])).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_meets_segment_at_exact_distance() {
        let wall = Segment::new(Vec2::new(10.0, -5.0), Vec2::new(10.0, 5.0));
        assert_eq!(wall.ray_hit(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0)), Some(10.0));
        assert_eq!(wall.ray_hit(Vec2::new(0.0, 0.0), Vec2::new(-1.0, 0.0)), None);
        // Misses past the end.
        assert_eq!(wall.ray_hit(Vec2::new(0.0, 6.0), Vec2::new(1.0, 0.0)), None);
    }

    #[test]
    fn collinear_segment_is_hit_at_near_end() {
        let s = Segment::new(Vec2::new(3.0, 0.0), Vec2::new(8.0, 0.0));
        assert_eq!(s.ray_hit(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0)), Some(3.0));
    }

    #[test]
    fn ray_meets_disc() {
        let d = Disc { center: Vec2::new(0.0, 20.0), radius: 5.0 };
        assert_eq!(d.ray_hit(Vec2::new(0.0, 0.0), Vec2::new(0.0, 1.0)), Some(15.0));
        assert_eq!(d.ray_hit(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0)), None);
        assert_eq!(d.ray_hit(Vec2::new(0.0, 18.0), Vec2::new(1.0, 0.0)), Some(0.0));
    }

    #[test]
    fn segment_distance_and_polygon_inside() {
        let s = Segment::new(Vec2::new(0.0, 0.0), Vec2::new(10.0, 0.0));
        assert_eq!(s.distance_to(Vec2::new(5.0, 3.0)), 3.0);
        assert_eq!(s.distance_to(Vec2::new(13.0, 4.0)), 5.0);
        let square = [Vec2::new(0.0, 0.0), Vec2::new(4.0, 0.0), Vec2::new(4.0, 4.0), Vec2::new(0.0, 4.0)];
        assert!(point_in_polygon(Vec2::new(2.0, 2.0), &square));
        assert!(!point_in_polygon(Vec2::new(5.0, 2.0), &square));
        assert_eq!(polygon_area2(&square), 32.0);
    }
}
