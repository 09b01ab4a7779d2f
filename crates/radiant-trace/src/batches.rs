//! The order in which a pixel's path-traced samples are summed, fixed by their indices alone,
//! so that a render split into sample batches (on a farm, or to add samples to a finished
//! render) merges to the single render's every bit.
//!
//! Floating-point addition is not associative: `(a + b) + c` and `a + (b + c)` can differ in
//! the last bit. So the sum of samples `[A, B)` is defined as one tree over the sample
//! indices, whatever range is asked for:
//!
//! - samples are grouped in **blocks** of [`BLOCK`] (64), aligned to multiples of 64;
//! - inside a block, the samples are summed in **rounds** `[0, 1)`, `[1, 2)`, `[2, 4)`, …,
//!   `[32, 64)` from the block's start (each round sample by sample, then the rounds in
//!   order), which is also what a progress bar reports;
//! - blocks are combined by a **binary tree aligned to powers of two**: the sum of blocks
//!   `[0, 4)` is `([0, 2) + [2, 4))`, never `(([0, 1) + [1, 2)) + [2, 3)) + [3, 4)`.
//!
//! A range is that tree clipped to it. Two batches that are nodes of the tree (`0..128` and
//! `128..256`, or `0..32` and `32..64` inside a block, or `0..1024` in four batches of 256)
//! therefore add to exactly the node above them, and [`combine`] puts batches back together
//! in the tree's order. Batches that are not nodes (`0..100` and `100..256`) merge within
//! f32 rounding of the sum instead: each pixel's sum is regrouped, an error of a few units in
//! the last place (bounded in [`regrouping_bound`]: 1.4·10⁻⁶ relative for two batches of
//! 256 samples; measured 2.4·10⁻⁷).

use std::collections::VecDeque;
use std::ops::Range;

use glam::Vec3;

/// Samples per block: the unit the tree is built over.
pub const BLOCK: u32 = 64;

/// The sums, per pixel, of samples `range` in the canonical order, from `leaf`, which sums a
/// contiguous run of samples sample by sample (one round or part of one) into a fresh vector
/// per pixel. `leaf` is called in increasing sample order; `None` for an empty range.
pub fn canonical_sum(
    range: Range<u32>,
    leaf: &mut impl FnMut(Range<u32>) -> Vec<Vec3>,
) -> Option<Vec<Vec3>> {
    if range.is_empty() {
        return None;
    }
    let last_block = (range.end - 1) / BLOCK;
    let mut span = 1u32;
    while span <= last_block {
        span *= 2;
    }
    node(0, span, &range, leaf)
}

/// The tree node over blocks `[lo, lo + span)`, clipped to `range`.
fn node(
    lo: u32,
    span: u32,
    range: &Range<u32>,
    leaf: &mut impl FnMut(Range<u32>) -> Vec<Vec3>,
) -> Option<Vec<Vec3>> {
    let (start, end) = (lo * BLOCK, (lo + span) * BLOCK);
    if end <= range.start || start >= range.end {
        return None;
    }
    if span == 1 {
        return block(start, range, leaf);
    }
    let half = span / 2;
    let a = node(lo, half, range, leaf);
    let b = node(lo + half, half, range, leaf);
    add(a, b)
}

/// One block starting at `start`, clipped to `range`: its rounds in order.
fn block(
    start: u32,
    range: &Range<u32>,
    leaf: &mut impl FnMut(Range<u32>) -> Vec<Vec3>,
) -> Option<Vec<Vec3>> {
    let mut acc: Option<Vec<Vec3>> = None;
    for r in rounds(start) {
        let clipped = r.start.max(range.start)..r.end.min(range.end);
        if clipped.is_empty() {
            continue;
        }
        acc = add(acc, Some(leaf(clipped)));
    }
    acc
}

/// The rounds of the block starting at `start`: `[0, 1)`, `[1, 2)`, `[2, 4)`, …, `[32, 64)`.
fn rounds(start: u32) -> impl Iterator<Item = Range<u32>> {
    std::iter::once(start..start + 1)
        .chain((0..BLOCK.trailing_zeros()).map(move |k| start + (1 << k)..start + (2 << k)))
}

/// `a + b` pixel by pixel, either side absent.
fn add(a: Option<Vec<Vec3>>, b: Option<Vec<Vec3>>) -> Option<Vec<Vec3>> {
    match (a, b) {
        (Some(mut a), Some(b)) => {
            for (x, y) in a.iter_mut().zip(b) {
                *x += y;
            }
            Some(a)
        }
        (a, None) => a,
        (None, b) => b,
    }
}

/// Sample batches (each its range and its per-pixel sums) put back together, and whether
/// exactly. Where the batches are pieces of the canonical tree (nodes of it, or within a
/// block a prefix of whole rounds followed by single rounds) the result is exactly what
/// [`canonical_sum`] gives for their union; otherwise the batches are added in order of their
/// first sample, within [`regrouping_bound`]. The batches must tile their union without gaps
/// or overlaps (the caller checks). `None` without batches.
pub fn combine(mut batches: Vec<(Range<u32>, Vec<Vec3>)>) -> Option<(Range<u32>, Vec<Vec3>, bool)> {
    batches.sort_by_key(|(r, _)| r.start);
    let union = batches.first()?.0.start..batches.last()?.0.end;
    // A dry run over the ranges alone says whether the tree can be rebuilt from them.
    let mut ranges: VecDeque<(Range<u32>, ())> =
        batches.iter().map(|(r, _)| (r.clone(), ())).collect();
    let exact = tree(&union, &mut ranges, &|_, _| ()).is_ok() && ranges.is_empty();
    if exact {
        let mut pieces: VecDeque<(Range<u32>, Vec<Vec3>)> = batches.into();
        let sum = tree(&union, &mut pieces, &|a, b| {
            add(Some(a), Some(b)).unwrap_or_default()
        })
        .ok()
        .flatten()?;
        return Some((union, sum, true));
    }
    let mut it = batches.into_iter();
    let (_, first) = it.next()?;
    let sum = it.fold(first, |acc, (_, b)| {
        add(Some(acc), Some(b)).unwrap_or_default()
    });
    Some((union, sum, false))
}

/// The canonical tree over `union` rebuilt from `pieces` (in sample order, consumed as
/// used), combined by `add`; `Err` where a piece is not a part of the tree.
fn tree<T>(
    union: &Range<u32>,
    pieces: &mut VecDeque<(Range<u32>, T)>,
    add: &impl Fn(T, T) -> T,
) -> Result<Option<T>, ()> {
    if union.is_empty() {
        return Ok(None);
    }
    let last_block = (union.end - 1) / BLOCK;
    let mut span = 1u32;
    while span <= last_block {
        span *= 2;
    }
    tree_node(0, span, union, pieces, add)
}

fn tree_node<T>(
    lo: u32,
    span: u32,
    union: &Range<u32>,
    pieces: &mut VecDeque<(Range<u32>, T)>,
    add: &impl Fn(T, T) -> T,
) -> Result<Option<T>, ()> {
    let (start, end) = (lo * BLOCK, (lo + span) * BLOCK);
    let clipped = start.max(union.start)..end.min(union.end);
    if clipped.is_empty() {
        return Ok(None);
    }
    if pieces.front().is_some_and(|(r, _)| *r == clipped) {
        return Ok(pieces.pop_front().map(|(_, t)| t));
    }
    if span > 1 {
        let half = span / 2;
        let a = tree_node(lo, half, union, pieces, add)?;
        let b = tree_node(lo + half, half, union, pieces, add)?;
        return Ok(join(a, b, add));
    }
    // Inside a block: a piece from the block's start may cover several rounds (it was summed
    // round by round from nothing, as the block is); after it, each piece is one round.
    let mut acc: Option<T> = None;
    let mut covered = clipped.start;
    for r in rounds(start) {
        let r = r.start.max(union.start)..r.end.min(union.end);
        if r.is_empty() || r.end <= covered {
            continue;
        }
        let Some((p, _)) = pieces.front() else {
            return Err(());
        };
        let prefix = acc.is_none() && p.start == clipped.start && p.end >= r.end;
        let boundary = p.end == clipped.end || rounds(start).any(|q| q.end == p.end);
        if !(p.start == r.start && (p.end == r.end || (prefix && boundary))) {
            return Err(());
        }
        let (p, t) = pieces.pop_front().expect("a piece");
        covered = p.end;
        acc = join(acc, Some(t), add);
    }
    if covered < clipped.end {
        return Err(());
    }
    Ok(acc)
}

fn join<T>(a: Option<T>, b: Option<T>, add: &impl Fn(T, T) -> T) -> Option<T> {
    match (a, b) {
        (Some(a), Some(b)) => Some(add(a, b)),
        (a, None) => a,
        (None, b) => b,
    }
}

/// A bound on the relative difference, per pixel and channel, between a merge of `batches`
/// sample batches of `spp` samples that are not tree pieces and the single render: both are
/// sums of the same non-negative samples, each reached through at most
/// `7 + ⌈log₂ blocks⌉` levels of additions (the rounds of a block, then the tree over the
/// blocks), and the merge adds `batches` sums and converts each batch's mean back to its sum
/// and the total to a mean (four roundings). Each level rounds by at most a relative `2⁻²⁴`
/// of the running sum, which is at most the pixel's sum.
pub fn regrouping_bound(batches: usize, spp: u32) -> f32 {
    let blocks = spp.div_ceil(BLOCK).max(1);
    let levels = BLOCK.trailing_zeros() + 1 + blocks.next_power_of_two().trailing_zeros();
    (2 * levels as usize + batches + 4) as f32 * (f32::EPSILON / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Per "pixel" (one here), samples whose sums show every regrouping: values of very
    /// different magnitudes.
    fn sample(i: u32) -> Vec3 {
        let x = ((i as f32 + 0.37) * 12.9898).sin().abs();
        Vec3::new(x * 1e3, x * 1e-3 + 0.1, 1.0 / (1.0 + i as f32))
    }

    fn sequential(r: Range<u32>) -> Vec<Vec3> {
        let mut acc = Vec3::ZERO;
        for i in r {
            acc += sample(i);
        }
        vec![acc]
    }

    fn sum(r: Range<u32>) -> Vec3 {
        canonical_sum(r, &mut sequential).map_or(Vec3::ZERO, |v| v[0])
    }

    /// `0..total` cut at `cuts`, each piece with its canonical sum.
    fn cut(total: u32, cuts: &[u32]) -> Vec<(Range<u32>, Vec<Vec3>)> {
        let edges: Vec<u32> = std::iter::once(0)
            .chain(cuts.iter().copied())
            .chain(std::iter::once(total))
            .collect();
        edges
            .windows(2)
            .map(|w| (w[0]..w[1], vec![sum(w[0]..w[1])]))
            .collect()
    }

    #[test]
    fn the_rounds_cover_a_block_in_order() {
        let r: Vec<Range<u32>> = rounds(128).collect();
        assert_eq!(
            r,
            vec![
                128..129,
                129..130,
                130..132,
                132..136,
                136..144,
                144..160,
                160..192
            ]
        );
    }

    #[test]
    fn batches_that_are_tree_nodes_merge_exactly() {
        for (total, cuts) in [
            (256u32, vec![128u32]),
            (1024, vec![256, 512, 768]),
            (64, vec![32]),
            (64, vec![16, 32]),
            (128, vec![64, 96]),
            (8, vec![1, 2, 4]),
        ] {
            let whole = sum(0..total);
            let batches = cut(total, &cuts);
            let (union, merged, exact) = combine(batches).expect("batches");
            assert_eq!(union, 0..total);
            assert!(exact, "{total} cut at {cuts:?}: not recognised as exact");
            assert_eq!(
                merged[0].to_array().map(f32::to_bits),
                whole.to_array().map(f32::to_bits),
                "{total} cut at {cuts:?}"
            );
        }
    }

    #[test]
    fn other_batches_merge_within_the_bound() {
        for (total, cuts) in [(256u32, vec![100u32]), (200, vec![37, 150]), (70, vec![65])] {
            let whole = sum(0..total);
            let batches = cut(total, &cuts);
            let n = batches.len();
            let (_, merged, _) = combine(batches).expect("batches");
            let rel = ((merged[0] - whole).abs() / whole).max_element();
            assert!(
                rel <= regrouping_bound(n, total),
                "{total} cut at {cuts:?}: {rel:e} over the bound {:e}",
                regrouping_bound(n, total)
            );
        }
    }
}
