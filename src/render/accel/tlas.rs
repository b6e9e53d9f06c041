//! Top level: a binary BVH over the world bounds of the instances (meshes under a transform,
//! spheres, area lights). It is rebuilt every frame from the instances' new bounds, which costs
//! O(n log n) over instances, not triangles; obvhs has no transform-aware two-level traversal,
//! so this one is ours. Leaves hand each instance to a callback that moves the ray into the
//! instance's space.

use glam::Vec3A;

use crate::render::ray::gamma;

const MAX_LEAF: usize = 2;

/// Traversal stack entries. Median splits make a tree at most ⌈log₂ n⌉ ≤ 32 levels deep for
/// u32-indexed instances, and a depth-first walk that pushes both children holds at most one
/// entry per level plus one, so indices masked by `STACK - 1` (which spares the bounds checks)
/// are never changed by the mask.
const STACK: usize = 64;

#[derive(Debug, Clone, Copy)]
struct Node {
    lo: Vec3A,
    hi: Vec3A,
    /// Leaf: first index into `order`; inner: index of the left child (the right is `left + 1`).
    start: u32,
    /// Leaf: number of instances; inner: 0.
    count: u32,
}

#[derive(Debug, Clone, Default)]
pub struct Tlas {
    nodes: Vec<Node>,
    /// Instance indices, grouped by leaf.
    order: Vec<u32>,
}

impl Tlas {
    /// Builds over instance bounds `(lo, hi)` by median splits on the widest centroid axis.
    pub fn build(bounds: &[(Vec3A, Vec3A)]) -> Tlas {
        let mut tlas = Tlas {
            nodes: Vec::with_capacity(2 * bounds.len()),
            order: (0..bounds.len() as u32).collect(),
        };
        if !bounds.is_empty() {
            tlas.nodes.push(Node {
                lo: Vec3A::ZERO,
                hi: Vec3A::ZERO,
                start: 0,
                count: 0,
            });
            tlas.build_node(0, 0, bounds.len(), bounds);
        }
        tlas
    }

    /// When the whole tree is one leaf (a few instances: the area lights of a static scene, a
    /// piece or two), the instances the ray may meet before `t_max`: all of them, or none when
    /// it misses their common box. A caller can then visit them without a traversal. `None`
    /// when the tree has more than one node.
    /// `inv_dir` is the ray direction's reciprocal.
    #[inline]
    pub fn single_leaf(&self, origin: Vec3A, inv_dir: Vec3A, t_max: f32) -> Option<&[u32]> {
        match self.nodes.as_slice() {
            [leaf] => Some(match slab(leaf, origin, inv_dir, t_max) {
                Some(_) => &self.order[leaf.start as usize..(leaf.start + leaf.count) as usize],
                None => &[],
            }),
            _ => None,
        }
    }

    /// The bounds of all instances, `None` when there are none.
    pub fn bounds(&self) -> Option<(Vec3A, Vec3A)> {
        self.nodes.first().map(|n| (n.lo, n.hi))
    }

    fn build_node(&mut self, node: usize, start: usize, end: usize, bounds: &[(Vec3A, Vec3A)]) {
        let items = &mut self.order[start..end];
        let (mut lo, mut hi) = (Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY));
        let (mut clo, mut chi) = (lo, hi);
        for &i in items.iter() {
            let (a, b) = bounds[i as usize];
            lo = lo.min(a);
            hi = hi.max(b);
            let c = 0.5 * (a + b);
            clo = clo.min(c);
            chi = chi.max(c);
        }
        self.nodes[node].lo = lo;
        self.nodes[node].hi = hi;
        if items.len() <= MAX_LEAF {
            self.nodes[node].start = start as u32;
            self.nodes[node].count = items.len() as u32;
            return;
        }
        let axis = (chi - clo).max_position();
        let mid = items.len() / 2;
        let key = |i: &u32| {
            let (a, b) = bounds[*i as usize];
            a[axis] + b[axis]
        };
        items.select_nth_unstable_by(mid, |x, y| key(x).total_cmp(&key(y)));
        let left = self.nodes.len();
        let blank = Node {
            lo,
            hi,
            start: 0,
            count: 0,
        };
        self.nodes.push(blank);
        self.nodes.push(blank);
        self.nodes[node].start = left as u32;
        self.build_node(left, start, start + mid, bounds);
        self.build_node(left + 1, start + mid, end, bounds);
    }

    /// Visits the instances whose bounds the ray enters before `t_max`, nearer boxes first.
    /// `visit(instance, t_max)` returns a closer hit's `t`, which then shortens the ray.
    #[inline]
    pub fn closest(
        &self,
        origin: Vec3A,
        dir: Vec3A,
        mut t_max: f32,
        mut visit: impl FnMut(u32, f32) -> Option<f32>,
    ) -> Option<f32> {
        let inv = dir.recip();
        if let Some(leaf) = self.single_leaf(origin, inv, t_max) {
            let mut found = None;
            for &i in leaf {
                if let Some(t) = visit(i, t_max) {
                    t_max = t;
                    found = Some(t);
                }
            }
            return found;
        }
        let mut found = None;
        let mut stack = [0u32; STACK];
        let mut top = 0;
        if self.nodes.is_empty() || slab(&self.nodes[0], origin, inv, t_max).is_none() {
            return None;
        }
        stack[0] = 0;
        top += 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top & (STACK - 1)] as usize];
            if slab(node, origin, inv, t_max).is_none() {
                continue;
            }
            if node.count > 0 {
                for &i in &self.order[node.start as usize..(node.start + node.count) as usize] {
                    if let Some(t) = visit(i, t_max) {
                        t_max = t;
                        found = Some(t);
                    }
                }
                continue;
            }
            let (l, r) = (node.start, node.start + 1);
            let tl = slab(&self.nodes[l as usize], origin, inv, t_max);
            let tr = slab(&self.nodes[r as usize], origin, inv, t_max);
            // Push the farther child first so the nearer is visited next.
            match (tl, tr) {
                (Some(a), Some(b)) => {
                    let (near, far) = if a <= b { (l, r) } else { (r, l) };
                    stack[top & (STACK - 1)] = far;
                    stack[(top + 1) & (STACK - 1)] = near;
                    top += 2;
                }
                (Some(_), None) => {
                    stack[top & (STACK - 1)] = l;
                    top += 1;
                }
                (None, Some(_)) => {
                    stack[top & (STACK - 1)] = r;
                    top += 1;
                }
                (None, None) => {}
            }
        }
        found
    }

    /// True as soon as `hit(instance)` reports an occluder on the ray before `t_max`.
    #[inline]
    pub fn any(&self, origin: Vec3A, dir: Vec3A, t_max: f32, mut hit: impl FnMut(u32) -> bool) -> bool {
        let inv = dir.recip();
        if let Some(leaf) = self.single_leaf(origin, inv, t_max) {
            return leaf.iter().any(|&i| hit(i));
        }
        let mut stack = [0u32; STACK];
        let mut top = 0;
        if !self.nodes.is_empty() {
            stack[0] = 0;
            top = 1;
        }
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top & (STACK - 1)] as usize];
            if slab(node, origin, inv, t_max).is_none() {
                continue;
            }
            if node.count > 0 {
                if self.order[node.start as usize..(node.start + node.count) as usize]
                    .iter()
                    .any(|&i| hit(i))
                {
                    return true;
                }
            } else {
                stack[top & (STACK - 1)] = node.start;
                stack[(top + 1) & (STACK - 1)] = node.start + 1;
                top += 2;
            }
        }
        false
    }
}

/// Entry distance of the ray into the node's box, if it enters before `t_max`. The far distance
/// is widened by 2γ(3) so rounding never culls a box the ray grazes (pbrt-v4 §6.8.2).
#[inline]
fn slab(node: &Node, origin: Vec3A, inv: Vec3A, t_max: f32) -> Option<f32> {
    let t0 = (node.lo - origin) * inv;
    let t1 = (node.hi - origin) * inv;
    let near = t0.min(t1).max_element().max(0.0);
    let far = t0.max(t1).min_element() * (1.0 + 2.0 * gamma(3));
    (near <= far.min(t_max)).then_some(near)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::accel::test_util::{random_box, random_point};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Random boxes: the BVH visits every box a brute-force slab test finds (leaves may add a
    /// neighbour), and prunes most of the others.
    #[test]
    fn traversal_visits_every_box_the_ray_enters() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let bounds: Vec<(Vec3A, Vec3A)> = (0..300).map(|_| random_box(&mut rng)).collect();
        let tlas = Tlas::build(&bounds);
        let mut visited = 0;
        for _ in 0..200 {
            let o = random_point(&mut rng, 6.0);
            let d = random_point(&mut rng, 1.0);
            let mut seen = Vec::new();
            tlas.any(o, d, f32::INFINITY, |i| {
                seen.push(i);
                false
            });
            seen.sort();
            let brute: Vec<u32> = (0..bounds.len() as u32)
                .filter(|&i| {
                    let (lo, hi) = bounds[i as usize];
                    slab(
                        &Node {
                            lo,
                            hi,
                            start: 0,
                            count: 0,
                        },
                        o,
                        d.recip(),
                        f32::INFINITY,
                    )
                    .is_some()
                })
                .collect();
            assert!(
                brute.iter().all(|i| seen.binary_search(i).is_ok()),
                "{brute:?} not in {seen:?}"
            );
            visited += seen.len();
        }
        // Without pruning it would be 300 per ray.
        assert!(visited < 200 * 30, "{visited} instances visited by 200 rays");
    }
}
