//! An 8-wide BVH over boxes (Wald et al. 2008, "Getting rid of packets"; Embree's BVH8): each
//! node holds the boxes of up to eight children side by side, one child to a lane of an 8-wide
//! vector (an AVX register), so one ray is tested against all eight with the instructions a
//! 8-wide node needs. A tree half as deep (in levels) is visited in fewer nodes per ray.
//!
//! The tree shape comes from obvhs's binary builder (PLOC with SAH-driven reinsertion and leaf
//! collapse); here it is only regrouped: each 8-wide node takes a binary node's two children and
//! keeps opening the child with the largest surface area until it has eight (Wald's collapse).
//!
//! The box test is the slab test of pbrt-v4 §6.8.2 made conservative: the exit distance is
//! rounded up by 1 + 2γ(3) and the entry distance down by 1 − 2γ(3), so a ray grazing a box that
//! holds an edge never culls it (the watertight triangle test then decides), nor does a hit found
//! a few ulps farther in another box. A NaN lane (a ray exactly in a box's face plane with a
//! zero direction component: 0·∞) leaves its bound unconstrained, which again only keeps boxes.

use std::time::Duration;

use glam::Vec3A;
use obvhs::{BvhBuildParams, aabb::Aabb, bvh2::Bvh2, bvh2::builder::build_bvh2};
use wide::{CmpLe, f32x8};

use super::triangle::LANES;
use crate::render::ray::gamma;

/// Most primitives in one leaf: as many as the triangle test takes at once.
pub const MAX_LEAF: u32 = LANES as u32;

/// Children of one node.
const WIDTH: usize = 8;

/// Stack entries kept on the call stack; a tree that may need more gets a heap stack.
const LOCAL_STACK: usize = 32;

/// Eight children: their boxes (`bounds[axis][0]` the lows, `[1]` the highs; lane = child), and
/// for each the index of a leaf (as `Bvh8::build` numbers them) or of an inner node. An unused
/// lane has an empty box (lo = +∞, hi = −∞), which no ray enters. Four cache lines.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct Node {
    bounds: [[f32x8; 2]; 3],
    child: [u32; WIDTH],
    /// Bit `lane` set when that child is a leaf.
    leaf_lanes: u32,
}

const EMPTY: Node = Node {
    bounds: [[
        f32x8::new([f32::INFINITY; WIDTH]),
        f32x8::new([f32::NEG_INFINITY; WIDTH]),
    ]; 3],
    child: [0; WIDTH],
    leaf_lanes: 0,
};

/// Writes the lanes set in `mask` into `order`, farthest entry first; returns how many.
#[inline(always)]
fn sorted_lanes(mut mask: u32, t: &[f32; WIDTH], order: &mut [usize; WIDTH]) -> usize {
    let mut n = 0;
    while mask != 0 {
        // (`& 7` lets the compiler drop the bounds checks.)
        let lane = mask.trailing_zeros() as usize & 7;
        mask &= mask - 1;
        let mut at = n & 7;
        while at > 0 && t[order[at - 1] & 7] < t[lane] {
            order[at] = order[at - 1];
            at -= 1;
        }
        order[at] = lane;
        n += 1;
    }
    n
}

#[derive(Debug, Clone)]
pub struct Bvh8 {
    nodes: Vec<Node>,
    /// Stack entries a traversal may need: over the inner nodes on one path from the root, the
    /// most of their inner children's counts less one each, summed (at least 1).
    stack_size: usize,
}

/// The per-ray part of the box test, splatted across the eight lanes.
#[derive(Debug, Clone, Copy)]
pub struct BoxRay {
    origin: [f32x8; 3],
    inv_dir: [f32x8; 3],
    /// Per axis, 1 when the ray runs towards −∞: it enters a box through its high side.
    negative: [usize; 3],
}

impl BoxRay {
    pub fn new(origin: Vec3A, dir: Vec3A) -> BoxRay {
        BoxRay::with_recip(origin, dir, dir.recip())
    }

    /// The same given `inv = dir.recip()`.
    #[inline]
    pub fn with_recip(origin: Vec3A, dir: Vec3A, inv: Vec3A) -> BoxRay {
        let negative = |k: usize| dir[k].is_sign_negative() as usize;
        BoxRay {
            origin: origin.to_array().map(f32x8::splat),
            inv_dir: inv.to_array().map(f32x8::splat),
            negative: [negative(0), negative(1), negative(2)],
        }
    }

    /// Entry distances into the eight boxes of `node` and which of them the ray enters before
    /// `t_max` (as bits 0..8).
    #[inline(always)]
    fn enter(&self, node: &Node, t_max: f32) -> (f32x8, u32) {
        // `a.fast_max(b)` is one maxps, which keeps b when a is NaN, so a NaN distance leaves its
        // bound open (`rays_in_a_face_plane_enter_the_box` checks it).
        let mut near = f32x8::ZERO;
        let mut far = f32x8::splat(f32::INFINITY);
        for k in 0..3 {
            let side = self.negative[k] & 1;
            let (o, inv) = (self.origin[k], self.inv_dir[k]);
            near = ((node.bounds[k][side] - o) * inv).fast_max(near);
            far = ((node.bounds[k][side ^ 1] - o) * inv).fast_min(far);
        }
        // The entry distance is also compared with hits found so far (`t_max`, and the pruning in
        // `closest`): rounded down, a box holding a hit a few ulps nearer than the current one
        // (another triangle at a shared vertex) is still entered.
        let near = near * f32x8::splat(1.0 - 2.0 * gamma(3));
        let far = (far * f32x8::splat(1.0 + 2.0 * gamma(3))).fast_min(f32x8::splat(t_max));
        (near, near.cmp_le(far).move_mask() as u32)
    }
}

impl Bvh8 {
    /// Builds over primitive boxes; `None` when there are none. Also returns each leaf's boxes
    /// (indices into `boxes`, at most `MAX_LEAF`): traversal names a leaf by its index there.
    pub fn build(boxes: &[Aabb]) -> Option<(Bvh8, Vec<Vec<u32>>)> {
        if boxes.is_empty() {
            return None;
        }
        // A leaf costs one 8-wide test whatever it holds, so fuller leaves are nearly free. Measured
        // on the benchmark with the earlier 4-wide tree (closest-hit rays, against the medium build
        // with a node cost of 1): obvhs's most thorough reinsertion pass, 23 % fewer node visits and
        // 2 % fewer leaf tests per ray; obvhs's default cost of 3 had shadow rays test four times as
        // many leaves of up to 4. With this 8-wide tree and 8-wide leaves (callgrind, whole render):
        // leaves of up to 8 and a node cost of 4 take 1.5 % fewer instructions than leaves of up to
        // 4 and a cost of 2 (costs 3, 6 and 8: 0.1-0.2 % more than 4). The thorough build costs
        // about 1 µs more per triangle (30 ms for the 29k triangles of cornell_ice_water), once
        // per mesh and per change of the static part.
        let params = BvhBuildParams {
            max_prims_per_leaf: MAX_LEAF,
            collapse_traversal_cost: 4.0,
            ..BvhBuildParams::very_slow_build()
        };
        let bvh2 = build_bvh2(boxes, params, &mut Duration::default());
        let mut bvh = Bvh8 {
            nodes: vec![EMPTY],
            stack_size: 0,
        };
        let mut leaves = Vec::new();
        let root = &bvh2.nodes[0];
        let need = if root.is_leaf() {
            bvh.set_child(0, 0, &bvh2, 0, &mut leaves);
            0
        } else {
            bvh.collapse(&bvh2, 0, 0, &mut leaves)
        };
        bvh.stack_size = need.max(1);
        Some((bvh, leaves))
    }

    /// Puts binary node `from`'s box in lane `lane` of `node`, and a leaf's primitives in a new
    /// leaf.
    fn set_child(&mut self, node: usize, lane: usize, bvh2: &Bvh2, from: usize, leaves: &mut Vec<Vec<u32>>) {
        let from = &bvh2.nodes[from];
        if from.is_leaf() {
            // Leaves hold at most MAX_LEAF primitives (the builder's cap).
            debug_assert!(from.prim_count <= MAX_LEAF);
            let first = from.first_index as usize;
            let prims = &bvh2.primitive_indices[first..first + from.prim_count as usize];
            self.nodes[node].child[lane] = leaves.len() as u32;
            self.nodes[node].leaf_lanes |= 1 << lane;
            leaves.push(prims.to_vec());
        }
        let b = from.aabb();
        let n = &mut self.nodes[node];
        for k in 0..3 {
            let mut lo = n.bounds[k][0].to_array();
            let mut hi = n.bounds[k][1].to_array();
            lo[lane] = b.min[k];
            hi[lane] = b.max[k];
            n.bounds[k] = [f32x8::new(lo), f32x8::new(hi)];
        }
    }

    /// Fills 8-wide node `node` with the children of binary inner node `inner`; returns the stack
    /// entries a traversal of its subtree may add. A visit pushes its `k` inner children (`any`)
    /// or all but the one it goes on into (`closest`); `any` then pops one of them, so the
    /// subtree needs `k` entries, or `k − 1` plus the most that one child's subtree needs.
    fn collapse(&mut self, bvh2: &Bvh2, inner: usize, node: usize, leaves: &mut Vec<Vec<u32>>) -> usize {
        let first = bvh2.nodes[inner].first_index as usize;
        let mut group = vec![first, first + 1];
        while group.len() < WIDTH {
            // Open the inner child with the largest surface area.
            let Some((at, _)) = group
                .iter()
                .enumerate()
                .filter(|(_, c)| !bvh2.nodes[**c].is_leaf())
                .map(|(at, c)| (at, bvh2.nodes[*c].aabb().half_area()))
                .max_by(|a, b| a.1.total_cmp(&b.1))
            else {
                break;
            };
            let c = bvh2.nodes[group[at]].first_index as usize;
            group[at] = c;
            group.push(c + 1);
        }
        let mut below = 0;
        let mut inner_children = 0;
        for (lane, &c) in group.iter().enumerate() {
            self.set_child(node, lane, bvh2, c, leaves);
            if !bvh2.nodes[c].is_leaf() {
                let index = self.nodes.len();
                self.nodes.push(EMPTY);
                self.nodes[node].child[lane] = index as u32;
                inner_children += 1;
                below = below.max(self.collapse(bvh2, c, index, leaves));
            }
        }
        if inner_children == 0 {
            0
        } else {
            inner_children - 1 + below.max(1)
        }
    }

    /// Visits the leaves the ray enters before its current `t_max`, nearer boxes first, skipping
    /// boxes entered beyond it. `leaf(index, t_max)` tests the primitives of leaf `index` and
    /// returns a closer hit's `t`, which then shortens the ray.
    #[inline]
    pub fn closest(
        &self,
        ray: &BoxRay,
        mut t_max: f32,
        mut leaf: impl FnMut(u32, f32) -> Option<f32>,
    ) -> Option<f32> {
        let mut local = [(0u32, 0.0f32); LOCAL_STACK];
        // (Left unset on the usual path: no vector to make or drop per ray.)
        let mut heap;
        let stack: &mut [(u32, f32)] = if self.stack_size <= local.len() {
            &mut local
        } else {
            heap = vec![(0, 0.0); self.stack_size.next_power_of_two()];
            &mut heap
        };
        // The stack's length is a power of two of at least `stack_size`: indices masked by
        // `last` are unchanged and need no bounds checks.
        let last = stack.len().checked_sub(1)?;
        let mut top = 0;
        let mut found = None;
        let mut current = 0u32;
        loop {
            let node = &self.nodes[current as usize];
            let (t_near_v, mask) = ray.enter(node, t_max);
            let t_near = t_near_v.to_array();
            // Leaves first: a hit shortens the ray before the inner children are entered.
            let mut leaves = mask & node.leaf_lanes;
            let mut inner = mask & !node.leaf_lanes;
            while leaves != 0 {
                let lane = leaves.trailing_zeros() as usize & 7;
                leaves &= leaves - 1;
                if let Some(t) = leaf(node.child[lane], t_max) {
                    t_max = t;
                    found = Some(t);
                    // Children entered beyond the closest hit need no visit (`enter` kept only
                    // boxes entered before the old `t_max`: without a hit the masks stand).
                    let open = t_near_v.cmp_le(f32x8::splat(t_max)).move_mask() as u32;
                    leaves &= open;
                    inner &= open;
                }
            }
            // Then into the nearest inner child; the others wait on the stack, nearest on top.
            if inner != 0 {
                let first = inner.trailing_zeros() as usize & 7;
                let rest = inner & (inner - 1);
                if rest == 0 {
                    current = node.child[first];
                    continue;
                }
                if rest & (rest - 1) == 0 {
                    let second = rest.trailing_zeros() as usize & 7;
                    let (near, far) = if t_near[second] < t_near[first] {
                        (second, first)
                    } else {
                        (first, second)
                    };
                    stack[top & last] = (node.child[far], t_near[far]);
                    top += 1;
                    current = node.child[near];
                    continue;
                }
                let mut order = [0usize; WIDTH];
                let n = sorted_lanes(inner, &t_near, &mut order);
                for &lane in &order[..n - 1] {
                    let lane = lane & 7;
                    stack[top & last] = (node.child[lane], t_near[lane]);
                    top += 1;
                }
                current = node.child[order[n - 1] & 7];
                continue;
            }
            // Pop the nearest pending node that the ray still enters before `t_max`.
            loop {
                if top == 0 {
                    return found;
                }
                top -= 1;
                let (index, t_enter) = stack[top & last];
                if t_enter <= t_max {
                    current = index;
                    break;
                }
            }
        }
    }

    /// True as soon as `leaf(index)` reports a hit in a leaf the ray enters before `t_max`.
    #[inline]
    pub fn any(&self, ray: &BoxRay, t_max: f32, mut leaf: impl FnMut(u32) -> bool) -> bool {
        let mut local = [0u32; LOCAL_STACK];
        let mut heap;
        let stack: &mut [u32] = if self.stack_size <= local.len() {
            &mut local
        } else {
            heap = vec![0; self.stack_size.next_power_of_two()];
            &mut heap
        };
        // As in `closest`: masked indices, no bounds checks.
        let last = stack.len() - 1;
        // The root waits in entry 0 (zero from the start).
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top & last] as usize];
            let (_, mask) = ray.enter(node, t_max);
            let mut leaves = mask & node.leaf_lanes;
            while leaves != 0 {
                let lane = leaves.trailing_zeros() as usize & 7;
                leaves &= leaves - 1;
                if leaf(node.child[lane]) {
                    return true;
                }
            }
            let mut inner = mask & !node.leaf_lanes;
            while inner != 0 {
                let lane = inner.trailing_zeros() as usize & 7;
                inner &= inner - 1;
                stack[top & last] = node.child[lane];
                top += 1;
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::accel::test_util::{random_box, random_point};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Entry distance into a box by the plain slab test, if the ray meets it.
    fn slab(b: &Aabb, o: Vec3A, d: Vec3A) -> Option<f32> {
        let inv = d.recip();
        let (t0, t1) = ((b.min - o) * inv, (b.max - o) * inv);
        let near = t0.min(t1).max_element().max(0.0);
        let far = t0.max(t1).min_element();
        (near <= far).then_some(near)
    }

    /// Every leaf holds every box once; traversal reaches every box the plain slab test meets
    /// (`any` with a leaf that never reports a hit visits all such leaves), and `closest`, with
    /// each box's entry distance as its hit, finds the nearest of them. Returns how many boxes the
    /// rays' leaves held in all.
    fn check_traversal(boxes: &[Aabb], rays: &[(Vec3A, Vec3A)]) -> usize {
        let n = boxes.len() as u32;
        let (bvh, leaves) = Bvh8::build(boxes).unwrap();
        let mut all: Vec<u32> = leaves.iter().flatten().copied().collect();
        all.sort();
        assert_eq!(all, (0..n).collect::<Vec<u32>>());
        assert!(
            leaves
                .iter()
                .all(|l| !l.is_empty() && l.len() <= MAX_LEAF as usize)
        );
        let mut visited = 0;
        for &(o, d) in rays {
            let ray = BoxRay::new(o, d);
            let mut seen = Vec::new();
            bvh.any(&ray, f32::INFINITY, |leaf| {
                seen.extend(&leaves[leaf as usize]);
                false
            });
            let met: Vec<(u32, f32)> = (0..n)
                .filter_map(|i| slab(&boxes[i as usize], o, d).map(|t| (i, t)))
                .collect();
            assert!(
                met.iter().all(|(i, _)| seen.contains(i)),
                "{met:?} not in {seen:?}"
            );
            visited += seen.len();

            let nearest = met.iter().map(|m| m.1).fold(f32::INFINITY, f32::min);
            let found = bvh.closest(&ray, f32::INFINITY, |leaf, t_max| {
                leaves[leaf as usize]
                    .iter()
                    .filter_map(|&i| slab(&boxes[i as usize], o, d))
                    .filter(|&t| t <= t_max)
                    .fold(None, |a: Option<f32>, t| Some(a.map_or(t, |a| a.min(t))))
            });
            assert_eq!(found.unwrap_or(f32::INFINITY), nearest);
        }
        visited
    }

    #[test]
    fn traversal_finds_every_box_the_ray_meets_and_the_nearest() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let boxes: Vec<Aabb> = (0..500)
            .map(|_| {
                let (lo, hi) = random_box(&mut rng);
                Aabb::new(lo, hi)
            })
            .collect();
        let rays: Vec<_> = (0..300)
            .map(|_| (random_point(&mut rng, 6.0), random_point(&mut rng, 1.0)))
            .collect();
        let visited = check_traversal(&boxes, &rays);
        // Without pruning it would be 500 per ray.
        assert!(visited < 300 * 60, "{visited} boxes visited by 300 rays");
    }

    /// Boxes shrinking geometrically towards the origin, each level with a cluster of small boxes
    /// beside it (more than a leaf holds), make a tree whose nodes have several inner children
    /// all the way down: too many waiting nodes for the traversal's stack on the call stack, so
    /// the heap stack must give the same answers.
    #[test]
    fn a_tree_deeper_than_the_local_stack_is_traversed_from_the_heap() {
        let boxes: Vec<Aabb> = (0..60)
            .flat_map(|k| {
                let s = 0.5f32.powi(k);
                let slab = Aabb::new(Vec3A::new(s, -s, -s) * 0.75, Vec3A::new(s, s, s));
                let cluster = (0..2 * MAX_LEAF + 1).map(move |i| {
                    let c = Vec3A::new(0.8 + 0.005 * i as f32, 0.0, 0.0) * s;
                    Aabb::new(c - 0.002 * s, c + 0.002 * s)
                });
                std::iter::once(slab).chain(cluster)
            })
            .collect();
        let (bvh, _) = Bvh8::build(&boxes).unwrap();
        assert!(
            bvh.stack_size > LOCAL_STACK,
            "stack of {} entries: not deep enough",
            bvh.stack_size
        );
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        // Rays down the chain's axis towards the origin, from outside it or from between two of
        // its boxes, so they reach its deepest nodes.
        let rays: Vec<_> = (0..200)
            .map(|i| {
                let p = random_point(&mut rng, 1.0);
                let x = if i % 2 == 0 { 2.0 } else { p.x.abs() };
                (Vec3A::new(x, p.y * 1e-30, p.z * 1e-30), -Vec3A::X)
            })
            .collect();
        let visited = check_traversal(&boxes, &rays);
        assert!(visited > 200 * 60, "the rays met too few boxes: {visited}");
    }

    /// A ray along a box face, with zero direction components (0·∞ = NaN in the slab test),
    /// still enters the box.
    #[test]
    fn rays_in_a_face_plane_enter_the_box() {
        let (bvh, _) = Bvh8::build(&[Aabb::new(Vec3A::ZERO, Vec3A::ONE)]).unwrap();
        for (o, d) in [
            (Vec3A::new(0.0, 0.5, -1.0), Vec3A::Z),
            (Vec3A::new(1.0, 1.0, -1.0), Vec3A::Z),
            (Vec3A::new(-1.0, 0.0, 0.0), Vec3A::X),
            (Vec3A::new(0.5, 2.0, 1.0), -Vec3A::Y),
        ] {
            assert!(bvh.any(&BoxRay::new(o, d), f32::INFINITY, |_| true), "{o} {d}");
        }
    }
}
