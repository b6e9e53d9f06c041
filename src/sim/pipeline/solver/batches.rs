//! The order in which a solve visits its rows: batches of up to [`LANES`] rows that share no
//! body.
//!
//! Gauss–Seidel visits the rows one after the other, each starting from the velocities the last
//! left. Rows of different bodies do not see each other's updates, so a batch of rows with no
//! body in common can be updated at once (one row per vector lane, [`super::fast`]) and still be
//! exactly a Gauss–Seidel sweep in the batch's order. A row goes into the first batch after the
//! last one that holds either of its bodies, so each body's rows keep their order. The floor
//! belongs to no batch: it does not move.

/// Rows updated together.
pub(crate) const LANES: usize = 4;

/// The rows of `bodies` (each row's two bodies, `None` the floor), in batches: the row indices in
/// visiting order and where each batch starts in it (with the end as the last entry).
pub(crate) fn batches(
    bodies: usize,
    rows: impl Iterator<Item = (usize, Option<usize>)>,
) -> (Vec<usize>, Vec<usize>) {
    // The last batch holding each body, plus one (0: none yet).
    let mut after = vec![0usize; bodies];
    // Each batch's rows (the first `len` of them).
    let mut members: Vec<([usize; LANES], usize)> = Vec::new();
    // Batches before this one are full.
    let mut open = 0;
    let mut count = 0;
    for (k, (a, b)) in rows.enumerate() {
        let earliest = after[a].max(b.map_or(0, |b| after[b]));
        let mut at = earliest.max(open);
        while at < members.len() && members[at].1 == LANES {
            at += 1;
        }
        if at == members.len() {
            members.push(([0; LANES], 0));
        }
        let (batch, len) = &mut members[at];
        batch[*len] = k;
        *len += 1;
        after[a] = at + 1;
        if let Some(b) = b {
            after[b] = at + 1;
        }
        while open < members.len() && members[open].1 == LANES {
            open += 1;
        }
        count += 1;
    }
    let mut starts = Vec::with_capacity(members.len() + 1);
    let mut order = Vec::with_capacity(count);
    for (batch, len) in &members {
        starts.push(order.len());
        order.extend_from_slice(&batch[..*len]);
    }
    starts.push(order.len());
    (order, starts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batches_share_no_body_and_keep_each_bodys_order() {
        // A chain of pairs, floor rows, and repeats.
        let rows: Vec<(usize, Option<usize>)> = (0..200)
            .map(|k| {
                let a = (k * 7) % 23;
                let b = (k % 3 != 0).then_some((a + 1 + k % 5) % 23);
                (a, b)
            })
            .collect();
        let (order, starts) = batches(23, rows.iter().copied());
        let mut seen = order.clone();
        seen.sort();
        assert_eq!(seen, (0..rows.len()).collect::<Vec<_>>());
        for w in starts.windows(2) {
            let batch = &order[w[0]..w[1]];
            assert!(!batch.is_empty() && batch.len() <= LANES);
            let mut bodies: Vec<usize> = batch
                .iter()
                .flat_map(|&k| std::iter::once(rows[k].0).chain(rows[k].1))
                .collect();
            let n = bodies.len();
            bodies.sort();
            bodies.dedup();
            assert_eq!(bodies.len(), n, "a body twice in one batch");
        }
        // Each body's rows in their original order.
        for body in 0..23 {
            let visits: Vec<usize> = order
                .iter()
                .copied()
                .filter(|&k| rows[k].0 == body || rows[k].1 == Some(body))
                .collect();
            assert!(visits.windows(2).all(|w| w[0] < w[1]), "body {body}: {visits:?}");
        }
        // Mostly full batches.
        assert!(starts.len() - 1 < rows.len() / LANES * 2);
    }
}
