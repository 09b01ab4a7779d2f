//! Spatial splits (Stich, Friedrich and Dietrich, "Spatial splits in bounding volume
//! hierarchies", HPG 2009): where the two sides of the best object split overlap, a split
//! plane may also cut triangles, each side keeping the bounds of its part of the triangle, so
//! that long or crossing triangles no longer make both sides' boxes large. A triangle cut this
//! way is referenced from more than one leaf.

use glam::Vec3;

use super::{
    BINS, Bin, Bounds, Build, Cost, MAX_DEPTH, MAX_LEAF, PrimRef, best_object_split,
    cheapest_boundary,
};
use crate::ray::gamma;

/// A spatial split is tried only where the best object split's two sides overlap by more than
/// this share of the root's surface area (Stich et al.'s α).
const MIN_OVERLAP: f32 = 1e-5;

/// At most this many references per triangle, over the whole tree.
const MAX_GROWTH: f32 = 1.5;

/// The builder's state: the triangles, the costs, and the references still allowed.
pub(super) struct SpatialBuild<'a> {
    tris: &'a [[Vec3; 3]],
    cost: Cost,
    /// `MIN_OVERLAP` times the root's area.
    min_overlap: f32,
    /// How many more references splits may add.
    budget: usize,
    /// The leaves' triangles, leaf after leaf (a triangle may appear in several).
    pub(super) order: Vec<u32>,
}

impl<'a> SpatialBuild<'a> {
    pub(super) fn new(tris: &'a [[Vec3; 3]], refs: &[PrimRef], cost: Cost) -> Self {
        let mut root = Bounds::EMPTY;
        for r in refs {
            root.grow(r.min, r.max);
        }
        Self {
            tris,
            cost,
            min_overlap: MIN_OVERLAP * root.area(),
            budget: ((MAX_GROWTH - 1.0) * refs.len() as f32) as usize,
            order: Vec::with_capacity(refs.len()),
        }
    }

    /// The subtree over `refs`, its leaves appended to `order`.
    pub(super) fn node(&mut self, refs: Vec<PrimRef>, depth: usize) -> Build {
        let n = refs.len();
        let mut bounds = Bounds::EMPTY;
        let mut centroids = Bounds::EMPTY;
        for r in &refs {
            bounds.grow(r.min, r.max);
            let c = r.centroid();
            centroids.grow(c, c);
        }
        if n <= 2 {
            return self.leaf(&refs, bounds);
        }
        let median_levels = (usize::BITS - (n / MAX_LEAF).max(1).leading_zeros()) as usize;
        let force_median = depth + median_levels + 1 >= MAX_DEPTH;
        let object = (!force_median && (centroids.max - centroids.min).max_element() > 0.0)
            .then(|| best_object_split(&refs, &centroids, &bounds, self.cost))
            .flatten();
        let overlap = object.map_or(0.0, |o| intersection(&o.left, &o.right).area());
        let spatial = (!force_median && self.budget > 0 && overlap > self.min_overlap)
            .then(|| self.best_spatial_split(&refs, &bounds))
            .flatten();
        // (A spatial split is only looked for beside an object split.)
        let best_cost = match (object, spatial) {
            (Some(o), Some(s)) => o.cost.min(s.cost),
            (Some(o), None) => o.cost,
            (None, _) => f32::INFINITY,
        };
        if best_cost >= self.cost.prims(n) && n <= MAX_LEAF {
            return self.leaf(&refs, bounds);
        }
        let (left, right) = match (object, spatial) {
            (Some(o), Some(s)) if s.cost < o.cost => self.split_at(refs, s),
            (Some(o), _) => refs.into_iter().partition(|r| o.goes_left(r)),
            (None, _) => (Vec::new(), refs),
        };
        let (left, right) = if left.is_empty() || right.is_empty() {
            let mut all = if left.is_empty() { right } else { left };
            if all.len() <= MAX_LEAF {
                return self.leaf(&all, bounds);
            }
            // Nothing separates them: halve along the widest centroid axis.
            let axis = (centroids.max - centroids.min).max_position();
            let half = all.len() / 2;
            all.select_nth_unstable_by(half, |a, b| {
                a.centroid()[axis].total_cmp(&b.centroid()[axis])
            });
            let right = all.split_off(half);
            (all, right)
        } else {
            (left, right)
        };
        let l = self.node(left, depth + 1);
        let r = self.node(right, depth + 1);
        Build::Interior {
            bounds,
            children: Box::new([l, r]),
        }
    }

    fn leaf(&mut self, refs: &[PrimRef], bounds: Bounds) -> Build {
        let first = self.order.len();
        self.order.extend(refs.iter().map(|r| r.index));
        Build::Leaf {
            bounds,
            first,
            count: refs.len(),
        }
    }

    /// The cheapest plane at a bin boundary of `bounds` on any axis, with the triangles it
    /// cuts counted on both sides and each side bounded by its parts of them.
    fn best_spatial_split(&self, refs: &[PrimRef], bounds: &Bounds) -> Option<SpatialSplit> {
        let mut best: Option<SpatialSplit> = None;
        for axis in 0..3 {
            let (lo, hi) = (bounds.min[axis], bounds.max[axis]);
            if hi <= lo {
                continue;
            }
            let width = (hi - lo) / BINS as f32;
            let plane = |i: usize| if i == BINS { hi } else { lo + width * i as f32 };
            let bin = |x: f32| (((x - lo) / width) as usize).min(BINS - 1);
            // Per bin: the bounds of the triangles' parts in it, how many start and end there.
            let mut bins = [Bin::EMPTY; BINS];
            for r in refs {
                let (first, last) = (bin(r.min[axis]), bin(r.max[axis]));
                bins[first].left += 1;
                bins[last].right += 1;
                for (b, slot) in bins.iter_mut().enumerate().take(last + 1).skip(first) {
                    let part = if first == last {
                        Bounds {
                            min: r.min,
                            max: r.max,
                        }
                    } else {
                        self.clip(r, axis, plane(b), plane(b + 1))
                    };
                    slot.bounds.grow(part.min, part.max);
                }
            }
            if let Some(c) = cheapest_boundary(&bins, bounds, self.cost)
                && best.is_none_or(|b| c.cost < b.cost)
            {
                best = Some(SpatialSplit {
                    cost: c.cost,
                    axis,
                    at: plane(c.bin),
                });
            }
        }
        best.filter(|b| b.cost.is_finite())
    }

    /// `refs` on either side of `split`'s plane; a reference that crosses it is cut in two
    /// while the budget lasts, else goes whole to the side of its centroid.
    fn split_at(
        &mut self,
        refs: Vec<PrimRef>,
        split: SpatialSplit,
    ) -> (Vec<PrimRef>, Vec<PrimRef>) {
        let (axis, at) = (split.axis, split.at);
        let (mut left, mut right) = (Vec::new(), Vec::new());
        for r in refs {
            if r.max[axis] <= at {
                left.push(r);
            } else if r.min[axis] >= at {
                right.push(r);
            } else {
                let l = self.clip(&r, axis, r.min[axis], at);
                let rr = self.clip(&r, axis, at, r.max[axis]);
                match (l.is_empty(), rr.is_empty()) {
                    (false, false) if self.budget > 0 => {
                        self.budget -= 1;
                        left.push(l.reference(r.index));
                        right.push(rr.reference(r.index));
                    }
                    (false, true) => left.push(l.reference(r.index)),
                    (true, false) => right.push(rr.reference(r.index)),
                    _ if r.centroid()[axis] < at => left.push(r),
                    _ => right.push(r),
                }
            }
        }
        (left, right)
    }

    /// The bounds of the part of `r`'s triangle between `lo` and `hi` on `axis`, within `r`'s
    /// own bounds; widened on the other axes by the rounding of the edges' crossing points, so
    /// that the part's box always holds the part.
    fn clip(&self, r: &PrimRef, axis: usize, lo: f32, hi: f32) -> Bounds {
        let t = &self.tris[r.index as usize];
        let mut b = Bounds::EMPTY;
        for i in 0..3 {
            let (p, q) = (t[i], t[(i + 1) % 3]);
            if (lo..=hi).contains(&p[axis]) {
                b.grow(p, p);
            }
            for plane in [lo, hi] {
                if (p[axis] < plane) != (q[axis] < plane) && p[axis] != q[axis] {
                    let s = (plane - p[axis]) / (q[axis] - p[axis]);
                    let mut x = p + (q - p) * s;
                    x[axis] = plane;
                    b.grow(x, x);
                }
            }
        }
        if b.min.x > b.max.x {
            return Bounds::EMPTY;
        }
        let size = t[0].abs().max(t[1].abs()).max(t[2].abs());
        let pad = size * gamma(8);
        let mut min = (b.min - pad).max(r.min);
        let mut max = (b.max + pad).min(r.max);
        min[axis] = b.min[axis].max(lo).max(r.min[axis]);
        max[axis] = b.max[axis].min(hi).min(r.max[axis]);
        Bounds { min, max }
    }
}

/// A plane that cuts triangles: `axis`, at `at`, and its SAH cost.
#[derive(Clone, Copy)]
struct SpatialSplit {
    cost: f32,
    axis: usize,
    at: f32,
}

/// The box common to `a` and `b` (empty where they do not meet).
fn intersection(a: &Bounds, b: &Bounds) -> Bounds {
    Bounds {
        min: a.min.max(b.min),
        max: a.max.min(b.max),
    }
}

impl Bounds {
    fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    fn reference(&self, index: u32) -> PrimRef {
        PrimRef {
            min: self.min,
            max: self.max,
            index,
        }
    }
}
