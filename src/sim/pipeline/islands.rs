//! Islands: the groups of pieces joined by contacts, found by union–find over the touching
//! pairs. An island is solved, put to sleep and woken as one: a pile or a stack is one island.

/// Union–find with path halving and union by size.
pub(crate) struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl UnionFind {
    pub(crate) fn new(n: usize) -> UnionFind {
        UnionFind {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
        }
    }

    pub(crate) fn find(&mut self, mut i: u32) -> u32 {
        while self.parent[i as usize] != i {
            let grand = self.parent[self.parent[i as usize] as usize];
            self.parent[i as usize] = grand;
            i = grand;
        }
        i
    }

    pub(crate) fn union(&mut self, a: u32, b: u32) {
        let (mut a, mut b) = (self.find(a), self.find(b));
        if a == b {
            return;
        }
        if self.size[a as usize] < self.size[b as usize] {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b as usize] = a;
        self.size[a as usize] += self.size[b as usize];
    }
}

/// The islands of the `n` bodies joined by `pairs`: each island's members in ascending order,
/// the islands ordered by their first member; bodies in no pair are in no island.
pub(crate) fn islands(n: usize, pairs: impl Iterator<Item = (u32, u32)> + Clone) -> Vec<Vec<usize>> {
    let mut sets = UnionFind::new(n);
    let mut joined = vec![false; n];
    for (a, b) in pairs {
        sets.union(a, b);
        joined[a as usize] = true;
        joined[b as usize] = true;
    }
    // Island number of each root, in the order the roots' first members come.
    let mut number = vec![u32::MAX; n];
    let mut out: Vec<Vec<usize>> = Vec::new();
    for i in (0..n).filter(|&i| joined[i]) {
        let root = sets.find(i as u32) as usize;
        if number[root] == u32::MAX {
            number[root] = out.len() as u32;
            out.push(Vec::new());
        }
        out[number[root] as usize].push(i);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn islands_are_the_connected_components() {
        // 0-1-2 chained, 3 alone, 4-6 joined, 5 alone.
        let pairs = [(1u32, 2u32), (0, 1), (4, 6)];
        assert_eq!(islands(7, pairs.iter().copied()), vec![vec![0, 1, 2], vec![4, 6]]);
    }
}
