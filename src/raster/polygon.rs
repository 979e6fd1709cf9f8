//! Watertight polygon filling: exact pixel-centre spans from fixed-point edges.
//!
//! Pixel (i, j) covers [i, i+1) × [j, j+1) and is inside a polygon when its centre
//! (i+½, j+½) is. For each pixel row the filler intersects the centre line y = j+½ with
//! every edge and fills between pairs of crossings (even–odd rule), so convex and
//! concave n-gons need no triangulation.
//!
//! Ties are broken by one rule, the top-left rule of GPUs: an edge counts for the rows
//! whose centre lies in [y_top, y_bottom) (top inclusive, bottom exclusive), and a span
//! holds the centres in [x_left, x_right) (left inclusive, right exclusive). A centre
//! exactly on an edge shared by two polygons therefore belongs to exactly one of them:
//! no gaps between neighbours and no pixel painted twice. All of it is integer
//! arithmetic on vertices snapped to 1/256 pixel, so it is exact and deterministic.

use glam::Vec2;

/// Bits of sub-pixel precision in [`Fixed`] coordinates.
pub const SUBPIXEL_BITS: u32 = 8;
/// Fixed-point units per pixel (256).
pub const SUBPIXEL: i64 = 1 << SUBPIXEL_BITS;
const HALF: i64 = SUBPIXEL / 2;

/// A screen-space vertex in fixed point: pixel coordinates × [`SUBPIXEL`], rounded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Fixed {
    /// x in 1/256 pixel.
    pub x: i64,
    /// y in 1/256 pixel.
    pub y: i64,
}

impl Fixed {
    /// Snaps a pixel-space point to the fixed-point grid (round to nearest, half away from zero).
    ///
    /// The caller keeps |p| well under 2²⁴ pixels (the renderer's guard band does), so
    /// the edge arithmetic below cannot overflow an `i64`.
    #[inline]
    pub fn from_pixels(p: Vec2) -> Fixed {
        Fixed {
            x: round_to_i64(p.x as f64 * SUBPIXEL as f64),
            y: round_to_i64(p.y as f64 * SUBPIXEL as f64),
        }
    }
}

impl Fixed {
    /// [`Fixed::from_pixels`] in 32 bits, saturating: the same point wherever it is
    /// strictly between `i32::MIN` and `i32::MAX` (then `as i32` of the rounded value is
    /// its truncation, as `as i64` is), an end of that range beyond it, 0 for NaN. With no
    /// branch, so that a loop over many points is done several at a time.
    #[inline]
    pub fn from_pixels_saturating(p: Vec2) -> [i32; 2] {
        let snap = |v: f32| {
            let s = v as f64 * SUBPIXEL as f64;
            (s + 0.5f64.copysign(s)) as i32
        };
        [snap(p.x), snap(p.y)]
    }

    /// The first pixel column and row whose centres lie at or right of and at or below
    /// this point: ⌈(x − S/2)/S⌉ and ⌈(y − S/2)/S⌉. A polygon's bounding box holds a
    /// centre of column i when min ≤ i < max of its corners' columns (⌈·⌉ is monotonic),
    /// and alike for rows: [`PolygonFiller::may_cover`] from numbers made once a vertex.
    #[inline]
    pub fn first_centres(self) -> [i32; 2] {
        // ⌈(v − S/2)/S⌉ = ⌊(v − S/2 + S − 1)/S⌋ = (v + S/2 − 1) >> log₂S: the shift floors
        // negative numbers too. |x|, |y| < 2³² (the renderer's guard band), so the sum
        // cannot overflow and the pixel numbers fit an i32.
        let first = |v: i64| ((v + (HALF - 1)) >> SUBPIXEL_BITS) as i32;
        [first(self.x), first(self.y)]
    }
}

/// An edge oriented downwards (top.y < bottom.y), stepped row by row in exact integers.
///
/// For the row with centre cy the first pixel at or right of the crossing
/// x_c = top.x + (cy − top.y)·dx/dy is the least i with i·S + S/2 ≥ x_c, that is
/// i = ⌈N / D⌉ with N = top.x·dy + (cy − top.y)·dx − (S/2)·dy and D = S·dy. Each row
/// adds S·dx to N; writing S·dx = D·q + m and keeping the remainder r = i·D − N in
/// [0, D), the next row's i follows without a division.
#[derive(Clone, Copy, Debug)]
struct Edge {
    /// First and one-past-last row whose centre the edge crosses, clamped to the image.
    first: i64,
    end: i64,
    /// The crossing pixel of the current row and its remainder r ∈ [0, D).
    i: i64,
    r: i64,
    /// Per-row step: q whole pixels and m remainder units, with D = S·dy.
    q: i64,
    m: i64,
    d: i64,
}

impl Edge {
    /// The edge from `top` to `bottom` (top.y < bottom.y), or `None` when it crosses no
    /// row centre of the rows `rows`.
    fn new(top: Fixed, bottom: Fixed, rows: (i64, i64)) -> Option<Edge> {
        let (dx, dy) = (bottom.x - top.x, bottom.y - top.y);
        // Rows whose centre j·S + S/2 lies in [top.y, bottom.y): top inclusive, bottom
        // exclusive. Its crossing on the first of them is found directly (not stepped to),
        // and exactly, so a band of rows gets the spans the whole image has there.
        let first = ceil_div(top.y - HALF, SUBPIXEL).max(rows.0);
        let end = ceil_div(bottom.y - HALF, SUBPIXEL).min(rows.1);
        if first >= end {
            return None;
        }
        let cy = first * SUBPIXEL + HALF;
        let d = SUBPIXEL * dy;
        let n = top.x * dy + (cy - top.y) * dx - HALF * dy;
        let i = ceil_div(n, d);
        // Most edges of a small face cross one row: they never step, so skip that division.
        let (q, m) = if end - first > 1 {
            (dx.div_euclid(dy), SUBPIXEL * dx.rem_euclid(dy))
        } else {
            (0, 0)
        };
        Some(Edge {
            first,
            end,
            i,
            r: i * d - n,
            q,
            m,
            d,
        })
    }

    /// Moves to the next row: N grows by D·q + m, so i grows by q and r shrinks by m,
    /// borrowing one D (and one more pixel) when it would go negative.
    #[inline]
    fn step(&mut self) {
        self.i += self.q;
        self.r -= self.m;
        if self.r < 0 {
            self.r += self.d;
            self.i += 1;
        }
    }
}

/// Fills polygons; owns the scratch buffers so that filling allocates nothing once warm.
#[derive(Clone, Debug, Default)]
pub struct PolygonFiller {
    edges: Vec<Edge>,
    crossings: Vec<i64>,
}

impl PolygonFiller {
    /// Calls `span(y, x0, x1)` for every run of covered pixels `x0..x1` (x1 exclusive) of
    /// row `y`, clipped to an image `width` pixels wide and to the rows `rows`, rows in
    /// increasing order.
    ///
    /// The polygon is closed (last vertex joins the first) and may be concave; a
    /// self-intersecting one is filled by the even–odd rule. Horizontal edges and
    /// zero-area polygons cover nothing. A triangle of at most 4 × 4 pixel centres (most
    /// faces of a detailed model) has each centre tested; any other polygon has its edges
    /// stepped down the rows. Both give the same spans.
    pub fn fill(
        &mut self,
        polygon: &[Fixed],
        width: u32,
        rows: std::ops::Range<u32>,
        span: impl FnMut(u32, u32, u32),
    ) {
        let rows = (rows.start as i64, rows.end as i64);
        if let &[a, b, c] = polygon {
            // The pixel centres of the triangle's bounding box, within the image.
            let [fa, fb, fc] = [a, b, c].map(Fixed::first_centres);
            let lo = |k: usize| fa[k].min(fb[k]).min(fc[k]) as i64;
            let hi = |k: usize| fa[k].max(fb[k]).max(fc[k]) as i64;
            let (x0, x1) = (lo(0).max(0), hi(0).min(width as i64));
            let (y0, y1) = (lo(1).max(rows.0), hi(1).min(rows.1));
            if x0 >= x1 || y0 >= y1 {
                return; // no centre inside the box, so none inside the triangle
            }
            if x1 - x0 <= SMALL_TRIANGLE && y1 - y0 <= SMALL_TRIANGLE {
                return small_triangle([a, b, c], (x0, x1), (y0, y1), span);
            }
        }
        self.fill_by_edges(polygon, width, rows, span);
    }

    /// [`PolygonFiller::fill`] by stepping every edge down the rows: any polygon.
    fn fill_by_edges(
        &mut self,
        polygon: &[Fixed],
        width: u32,
        rows: (i64, i64),
        mut span: impl FnMut(u32, u32, u32),
    ) {
        self.edges.clear();
        let Some(&last) = polygon.last() else {
            return;
        };
        let (mut j0, mut j1) = (i64::MAX, i64::MIN);
        let mut prev = last;
        for &cur in polygon {
            // Orient every edge downwards; a horizontal edge crosses no row centre.
            let (top, bottom) = downward(prev, cur);
            prev = cur;
            if top.y == bottom.y {
                continue;
            }
            if let Some(e) = Edge::new(top, bottom, rows) {
                j0 = j0.min(e.first);
                j1 = j1.max(e.end);
                self.edges.push(e);
            }
        }
        for j in j0..j1 {
            self.crossings.clear();
            for e in &mut self.edges {
                if j >= e.first && j < e.end {
                    self.crossings.push(e.i);
                    e.step();
                }
            }
            // The half-open rule gives every row an even number of crossings.
            self.crossings.sort_unstable();
            for pair in self.crossings.chunks_exact(2) {
                let x0 = pair[0].clamp(0, width as i64);
                let x1 = pair[1].clamp(0, width as i64);
                if x0 < x1 {
                    span(j as u32, x0 as u32, x1 as u32);
                }
            }
        }
    }

    /// [`PolygonFiller::may_cover`] from the corners' [`Fixed::first_centres`]: `lo` and
    /// `hi` their least and greatest column and row.
    #[inline]
    pub fn may_cover_centres(
        lo: [i32; 2],
        hi: [i32; 2],
        width: u32,
        rows: std::ops::Range<u32>,
    ) -> bool {
        let any = |lo: i32, hi: i32, from: u32, to: u32| {
            (lo as i64).max(from as i64) < (hi as i64).min(to as i64)
        };
        // (Both tested, with no branch between them: the renderer's box test ahead of the
        // filler runs over many faces in a row.)
        any(lo[0], hi[0], 0, width) & any(lo[1], hi[1], rows.start, rows.end)
    }

    /// Whether the polygon's bounding box holds a pixel centre of the rows `rows` of an
    /// image `width` pixels wide: a cheap test that skips most sub-pixel and off-screen
    /// faces before any shading is done for them.
    #[cfg(test)]
    pub fn may_cover(polygon: &[Fixed], width: u32, rows: std::ops::Range<u32>) -> bool {
        let Some(&first) = polygon.first() else {
            return false;
        };
        let (mut lo, mut hi) = (first, first);
        for p in polygon {
            lo.x = lo.x.min(p.x);
            lo.y = lo.y.min(p.y);
            hi.x = hi.x.max(p.x);
            hi.y = hi.y.max(p.y);
        }
        // Centres k·S + S/2 in [lo, hi): k from ⌈(lo − S/2)/S⌉ up to ⌈(hi − S/2)/S⌉, within the image.
        let any = |lo: i64, hi: i64, from: u32, to: u32| {
            ceil_div(lo - HALF, SUBPIXEL).max(from as i64)
                < ceil_div(hi - HALF, SUBPIXEL).min(to as i64)
        };
        any(lo.x, hi.x, 0, width) && any(lo.y, hi.y, rows.start, rows.end)
    }
}

/// The most columns and rows of pixel centres a triangle's bounding box may span to be
/// filled by testing each centre ([`small_triangle`]) rather than by stepping its edges:
/// the faces of a detailed model at terminal resolution cover a few pixels, or none.
pub(crate) const SMALL_TRIANGLE: i64 = 4;

/// [`PolygonFiller::fill`] of a triangle whose box of pixel centres `cols × rows` (within
/// the image) spans at most [`SMALL_TRIANGLE`] of each: every centre of the box's rows,
/// four columns of each, is tested without a branch or a division, and the spans are
/// read from the bits.
fn small_triangle(
    poly: [Fixed; 3],
    cols: (i64, i64),
    rows: (i64, i64),
    span: impl FnMut(u32, u32, u32),
) {
    let (cx0, cy0) = (cols.0 * SUBPIXEL + HALF, rows.0 * SUBPIXEL + HALF);
    let height = (rows.1 - rows.0) as usize;
    // The corners relative to the block's first centre. A triangle wholly near its block
    // (not one cut to the block by the image's sides) is tested in 32 bits: within 2¹²
    // units of that centre, every edge function below stays under 2²⁷.
    let rel = poly.map(|p| (p.x - cx0, p.y - cy0));
    const NEAR: u64 = 1 << 12;
    let near = rel
        .iter()
        .all(|&(x, y)| x.unsigned_abs() < NEAR && y.unsigned_abs() < NEAR);
    let inside = if near {
        inside_bits(rel.map(|(x, y)| (x as i32, y as i32)), height)
    } else {
        inside_bits(rel, height)
    };
    SmallCover::of_bits(u32::from_le_bytes(inside), cols, rows).spans(span);
}

/// The pixel centres a small triangle covers, a row of bits for each row of its box:
/// [`PolygonFiller::fill`]'s spans, found but not yet read.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SmallCover {
    /// Byte r holds row r of the box (little-endian), bit c its column c; zero past the
    /// box's rows and columns.
    bits: u32,
    /// The box's first column and row.
    x0: u32,
    y0: u32,
    /// The box's rows. (`bits` is zero past them, which `is_empty` needs; `spans` also
    /// stops at them, which kept the teapot's frame 4% faster than reading all four.)
    height: usize,
}

impl SmallCover {
    /// The centres a triangle of corners `corners` (in [`Fixed`] units, in 32 bits)
    /// covers, when its box of pixel centres spans at most [`SMALL_TRIANGLE`] columns and
    /// rows before it is cut to the image, and `cols × rows` once cut (not empty): the
    /// renderer's way to the spans of most faces of a detailed model, with nothing found
    /// twice.
    #[inline(always)]
    pub(crate) fn of(corners: [[i32; 2]; 3], cols: (i32, i32), rows: (i32, i32)) -> SmallCover {
        // The corners lie within SMALL_TRIANGLE + 1 pixels of every centre of the box, so
        // relative to its first centre they are under 2¹¹ units: the 32 bits of
        // [`small_triangle`]'s near triangles.
        let (cx0, cy0) = (cols.0 * SUBPIXEL as i32, rows.0 * SUBPIXEL as i32);
        let (cx0, cy0) = (cx0 + HALF as i32, cy0 + HALF as i32);
        let rel = corners.map(|[x, y]| (x - cx0, y - cy0));
        let wide = |(a, b): (i32, i32)| (a as i64, b as i64);
        SmallCover::of_bits(near_inside_bits(rel), wide(cols), wide(rows))
    }

    /// The bits from [`inside_bits`] (as one little-endian word) for the box of centres
    /// `cols × rows`, cut to it.
    #[inline(always)]
    fn of_bits(inside: u32, cols: (i64, i64), rows: (i64, i64)) -> Self {
        let in_box = ((1u32 << (cols.1 - cols.0)) - 1) * 0x0101_0101;
        // 1 to 4 rows: the bytes of the rows below the box cleared.
        let in_rows = u32::MAX >> (8 * (SMALL_TRIANGLE - (rows.1 - rows.0)));
        SmallCover {
            bits: inside & in_box & in_rows,
            x0: cols.0 as u32,
            y0: rows.0 as u32,
            height: (rows.1 - rows.0) as usize,
        }
    }

    /// Whether no centre is covered.
    #[inline(always)]
    pub(crate) fn is_empty(&self) -> bool {
        self.bits == 0
    }

    /// Calls `span(y, x0, x1)` for each run of covered centres, rows in increasing order.
    #[inline(always)]
    pub(crate) fn spans(&self, mut span: impl FnMut(u32, u32, u32)) {
        let rows = self.bits.to_le_bytes().into_iter().take(self.height);
        for (r, bits) in rows.enumerate() {
            let mut bits = bits;
            while bits != 0 {
                let start = bits.trailing_zeros();
                let len = (bits >> start).trailing_ones();
                let x0 = self.x0 + start;
                span(self.y0 + r as u32, x0, x0 + len);
                bits &= !((((1u16 << len) - 1) as u8) << start);
            }
        }
    }
}

/// [`inside_bits`] of a triangle near its block (corners under 2¹¹ units from its first
/// centre), for all [`SMALL_TRIANGLE`] rows, as one little-endian word: four columns at
/// once, in SSE2's lanes.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn near_inside_bits(rel: [(i32, i32); 3]) -> u32 {
    // SAFETY: SSE2 is part of x86_64, so every processor that runs this code has it.
    unsafe { near_inside_bits_sse2(rel) }
}

/// [`inside_bits`] of a triangle near its block, for all [`SMALL_TRIANGLE`] rows.
#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
fn near_inside_bits(rel: [(i32, i32); 3]) -> u32 {
    u32::from_le_bytes(inside_bits(rel, SMALL_TRIANGLE as usize))
}

/// [`near_inside_bits`] by SSE2: lane c of a row holds E at column c, each edge's lanes
/// step down the rows by one subtraction, and a centre is in where no edge's E is
/// negative: where the sign bit of the three lanes or-ed is clear.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "sse2")]
fn near_inside_bits_sse2(rel: [(i32, i32); 3]) -> u32 {
    use std::arch::x86_64::{
        __m128i, _mm_add_epi32, _mm_castsi128_ps, _mm_madd_epi16, _mm_movemask_ps, _mm_or_si128,
        _mm_set1_epi32, _mm_setr_epi32, _mm_setzero_si128, _mm_sub_epi32,
    };
    let s = SUBPIXEL as i32;
    let [a, b, c] = rel;
    let turn = (c.0 - a.0) * (b.1 - a.1) - (c.1 - a.1) * (b.0 - a.0);
    let (b, c) = if turn < 0 { (c, b) } else { (b, c) };
    // Column c's offset, S·c, as the low half (an i16) of each lane, for multiplying by
    // an i16 in the same place: the steps S·c·dy with no 32-bit multiply, which SSE2 has
    // not.
    let columns = _mm_setr_epi32(0, s, 2 * s, 3 * s);
    let mut rows = [_mm_setzero_si128(); SMALL_TRIANGLE as usize];
    for (p, q) in [(a, b), (b, c), (c, a)] {
        // |corner| < 2¹¹, so |d| < 2¹² fits an i16.
        let (dx, dy) = (q.0 - p.0, q.1 - p.1);
        // A top-left edge has dy > 0, or dy = 0 and dx < 0: exactly where this key is
        // positive (|dx| < 2¹³), so its sign less one takes one off the others' E.
        let key = dy * (1 << 13) - dx;
        let e0 = p.1 * dx - p.0 * dy + ((key - 1) >> 31);
        let dy16 = _mm_set1_epi32(dy as u16 as i32);
        let mut e: __m128i = _mm_add_epi32(_mm_set1_epi32(e0), _mm_madd_epi16(dy16, columns));
        let row_step = _mm_set1_epi32(s * dx);
        for row in &mut rows {
            *row = _mm_or_si128(*row, e);
            e = _mm_sub_epi32(e, row_step);
        }
    }
    // (Put together in a register: four byte stores read back as one word would stall.)
    let row = |r: usize| (!_mm_movemask_ps(_mm_castsi128_ps(rows[r])) as u32 & 0xf) << (8 * r);
    row(0) | row(1) | row(2) | row(3)
}

/// For [`small_triangle`]: bit c of row r is whether the centre c columns right of and r
/// rows below the block's first one is inside the triangle `rel` (corners relative to
/// that centre, in integers of type `T` wide enough for its edge functions), for the
/// first `height` rows of [`SMALL_TRIANGLE`] columns.
///
/// The filler covers a centre between a row's two crossings, the left one in and the
/// right one out, and counts an edge for the rows whose centres are in [top.y, bottom.y)
/// (see [`Edge`]). For a triangle that is the top-left rule of edge functions: wound so
/// that E(c) = (c.x − p.x)·dy − (c.y − p.y)·dx is positive inside for each edge p → q
/// (d = q − p), a centre is in when every E is positive, or zero on a left edge (going
/// down, dy > 0) or a top one (going left, dy = 0 and dx < 0). Those take E ≥ 0 and the
/// others E − 1 ≥ 0, so a centre is in when no sum is negative. A triangle of no area
/// covers nothing: its edges' functions are one line's, and one of them is not a
/// top-left edge.
#[inline(always)]
fn inside_bits<T>(rel: [(T, T); 3], height: usize) -> [u8; SMALL_TRIANGLE as usize]
where
    T: Copy
        + Ord
        + From<i16>
        + std::ops::Add<Output = T>
        + std::ops::Sub<Output = T>
        + std::ops::Mul<Output = T>,
{
    let (zero, one) = (T::from(0), T::from(1));
    let s = T::from(SUBPIXEL as i16);
    let [a, b, c] = rel;
    // E of the edge a → b at c: wound the other way when it is negative.
    let turn = (c.0 - a.0) * (b.1 - a.1) - (c.1 - a.1) * (b.0 - a.0);
    let (b, c) = if turn < zero { (c, b) } else { (b, c) };
    let mut inside = [u8::MAX; SMALL_TRIANGLE as usize];
    for (p, q) in [(a, b), (b, c), (c, a)] {
        let (dx, dy) = (q.0 - p.0, q.1 - p.1);
        let top_left = (dy > zero) | ((dy == zero) & (dx < zero));
        // E at the block's first centre (the origin), less one off the top-left edges;
        // it grows by S·dy a column and falls by S·dx a row.
        let e0 = p.1 * dx - p.0 * dy - if top_left { zero } else { one };
        let (col_step, row_step) = (s * dy, s * dx);
        let mut e = e0;
        for bits in inside.iter_mut().take(height) {
            let mut row = 0u8;
            let mut ec = e;
            for c in 0..SMALL_TRIANGLE {
                row |= ((ec >= zero) as u8) << c;
                ec = ec + col_step;
            }
            *bits &= row;
            e = e - row_step;
        }
    }
    inside
}

/// The edge from `a` to `b` oriented downwards: its top end (the lesser y) first.
#[inline(always)]
fn downward(a: Fixed, b: Fixed) -> (Fixed, Fixed) {
    if a.y < b.y { (a, b) } else { (b, a) }
}

/// Rounds half away from zero, as `f64::round` does, without a call into libm.
#[inline]
fn round_to_i64(v: f64) -> i64 {
    (v + 0.5f64.copysign(v)) as i64
}

/// ⌈n / d⌉ for d > 0, for negative n too.
#[inline]
fn ceil_div(n: i64, d: i64) -> i64 {
    -((-n).div_euclid(d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn px(x: f32, y: f32) -> Fixed {
        Fixed::from_pixels(Vec2::new(x, y))
    }

    /// Coverage counts of a set of polygons on a w × h grid.
    fn coverage(polys: &[Vec<Fixed>], w: u32, h: u32) -> Vec<u32> {
        let mut counts = vec![0u32; (w * h) as usize];
        let mut filler = PolygonFiller::default();
        for p in polys {
            filler.fill(p, w, 0..h, |y, x0, x1| {
                for x in x0..x1 {
                    counts[(y * w + x) as usize] += 1;
                }
            });
        }
        counts
    }

    fn picture(counts: &[u32], w: u32) -> String {
        counts
            .chunks(w as usize)
            .map(|r| {
                r.iter()
                    .map(|&c| char::from_digit(c, 10).unwrap_or('+'))
                    .collect::<String>()
                    + "\n"
            })
            .collect()
    }

    #[test]
    fn the_saturating_snap_is_the_snap_inside_32_bits_and_an_end_beyond() {
        let s = SUBPIXEL as f32;
        let ends = [i32::MIN as f32 / s, i32::MAX as f32 / s];
        let near_ends = ends.iter().flat_map(|&e| {
            let (down, up) = (e.next_down(), e.next_up());
            [e, down, up, down.next_down(), up.next_up()]
        });
        let inside = (-2000..2000).map(|k| k as f32 * 0.37 + 0.001953125 * (k % 7) as f32);
        let odd = [
            0.0,
            -0.0,
            0.5 / s,
            -0.5 / s,
            1.5 / s,
            -2.5 / s,
            f32::MAX,
            f32::MIN,
        ];
        let all = near_ends
            .chain(inside)
            .chain(odd)
            .chain([f32::INFINITY, f32::NEG_INFINITY]);
        for v in all {
            let exact = Fixed::from_pixels(Vec2::new(v, -v));
            let [x, y] = Fixed::from_pixels_saturating(Vec2::new(v, -v));
            for (got, want) in [(x, exact.x), (y, exact.y)] {
                if want > i32::MIN as i64 && want < i32::MAX as i64 {
                    assert_eq!(got as i64, want, "{v}");
                } else {
                    assert!(got == i32::MIN || got == i32::MAX, "{v}: {got}");
                }
            }
        }
        assert_eq!(Fixed::from_pixels_saturating(Vec2::NAN), [0, 0]);
    }

    #[test]
    fn first_centres_by_shift_is_the_ceiling_of_the_definition() {
        let edges = [
            i32::MIN as i64,
            -(1 << 31) + 1,
            (1 << 31) - 1,
            i32::MAX as i64,
        ];
        let around = (-3 * SUBPIXEL..3 * SUBPIXEL).chain(edges);
        for v in around.chain((-1000..1000).map(|k| k * 4099 + 17)) {
            let want = ceil_div(v - HALF, SUBPIXEL) as i32;
            assert_eq!(Fixed { x: v, y: -v }.first_centres()[0], want, "x = {v}");
            assert_eq!(Fixed { x: -v, y: v }.first_centres()[1], want, "y = {v}");
        }
    }

    /// Whether [`SmallCover::of`] gives the edge stepper's `spans` for the triangle
    /// `t` in an image `width` wide, rows `rows`, when the renderer would ask it: the box
    /// of `t`'s pixel centres spans at most [`SMALL_TRIANGLE`] of each before it is cut to
    /// the image, and holds a centre after.
    fn agrees(t: [Fixed; 3], width: u32, rows: (u32, u32), spans: &[(u32, u32, u32)]) -> bool {
        let c = t.map(Fixed::first_centres);
        let lo = |k: usize| c.iter().map(|c| c[k]).min().unwrap_or(0);
        let hi = |k: usize| c.iter().map(|c| c[k]).max().unwrap_or(0);
        let fits = |k: usize| (hi(k) - lo(k)) as i64 <= SMALL_TRIANGLE;
        let (x0, x1) = (lo(0).max(0), hi(0).min(width as i32));
        let (y0, y1) = (lo(1).max(rows.0 as i32), hi(1).min(rows.1 as i32));
        if !(fits(0) && fits(1)) || x0 >= x1 || y0 >= y1 {
            return true;
        }
        let corners = t.map(|p| [p.x as i32, p.y as i32]);
        let mut small = Vec::new();
        SmallCover::of(corners, (x0, x1), (y0, y1)).spans(|y, a, b| small.push((y, a, b)));
        small == spans
    }

    #[test]
    fn every_triangle_on_half_pixels_gets_the_spans_of_the_edge_stepper() {
        // Corners on centres and edges of a 2 × 2 block: every tie of the top-left rule,
        // in boxes of one centre and more, both windings.
        let grid: Vec<Fixed> = (0..25)
            .map(|k| Fixed {
                x: SUBPIXEL + (k % 5) * HALF,
                y: SUBPIXEL + (k / 5) * HALF,
            })
            .collect();
        let mut filler = PolygonFiller::default();
        let (mut fast, mut stepped) = (Vec::new(), Vec::new());
        for &a in &grid {
            for &b in &grid {
                for &c in &grid {
                    fast.clear();
                    stepped.clear();
                    filler.fill(&[a, b, c], 8, 0..8, |y, x0, x1| fast.push((y, x0, x1)));
                    filler.fill_by_edges(&[a, b, c], 8, (0, 8), |y, x0, x1| {
                        stepped.push((y, x0, x1))
                    });
                    assert_eq!(fast, stepped, "{a:?} {b:?} {c:?}");
                    assert!(agrees([a, b, c], 8, (0, 8), &stepped), "{a:?} {b:?} {c:?}");
                }
            }
        }
    }

    #[test]
    fn ceil_div_rounds_up_on_both_sides_of_zero() {
        assert_eq!(ceil_div(7, 2), 4);
        assert_eq!(ceil_div(8, 2), 4);
        assert_eq!(ceil_div(-7, 2), -3);
        assert_eq!(ceil_div(-8, 2), -4);
        assert_eq!(ceil_div(0, 5), 0);
    }

    #[test]
    fn a_square_on_pixel_edges_covers_exactly_its_pixels() {
        let sq = vec![px(1.0, 1.0), px(3.0, 1.0), px(3.0, 3.0), px(1.0, 3.0)];
        assert_eq!(
            picture(&coverage(&[sq], 4, 4), 4),
            "0000\n0110\n0110\n0000\n"
        );
    }

    #[test]
    fn centres_on_the_top_and_left_edges_are_in_and_on_the_bottom_and_right_out() {
        // Edges through pixel centres: x from 0.5 to 2.5, y from 0.5 to 2.5.
        let sq = vec![px(0.5, 0.5), px(2.5, 0.5), px(2.5, 2.5), px(0.5, 2.5)];
        assert_eq!(picture(&coverage(&[sq], 3, 3), 3), "110\n110\n000\n");
    }

    #[test]
    fn a_triangle_covers_the_centres_inside_it() {
        // Right triangle (0,0),(4,0),(0,4): centre (i+½, j+½) is inside when i + j + 1 < 4,
        // and on the hypotenuse (i + j + 1 = 4) it is a right edge, so out.
        let tri = vec![px(0.0, 0.0), px(4.0, 0.0), px(0.0, 4.0)];
        assert_eq!(
            picture(&coverage(&[tri], 4, 4), 4),
            "1110\n1100\n1000\n0000\n"
        );
    }

    #[test]
    fn a_concave_polygon_leaves_its_notch_empty() {
        // A U shape, 6 × 4, with a 2 × 3 notch from the top.
        let u = vec![
            px(0.0, 0.0),
            px(2.0, 0.0),
            px(2.0, 3.0),
            px(4.0, 3.0),
            px(4.0, 0.0),
            px(6.0, 0.0),
            px(6.0, 4.0),
            px(0.0, 4.0),
        ];
        assert_eq!(
            picture(&coverage(&[u], 6, 4), 6),
            "110011\n110011\n110011\n111111\n"
        );
    }

    #[test]
    fn degenerate_polygons_cover_nothing() {
        let line = vec![px(0.0, 0.0), px(3.0, 3.0), px(1.5, 1.5)];
        let flat = vec![px(0.0, 1.5), px(3.0, 1.5), px(2.0, 1.5)];
        assert!(
            coverage(&[line, flat, vec![]], 3, 3)
                .iter()
                .all(|&c| c == 0)
        );
    }

    #[test]
    fn parts_outside_the_image_are_clipped() {
        let big = vec![
            px(-100.0, -100.0),
            px(100.0, -100.0),
            px(100.0, 100.0),
            px(-100.0, 100.0),
        ];
        assert!(coverage(&[big], 3, 2).iter().all(|&c| c == 1));
    }

    #[test]
    fn a_fan_around_an_off_grid_centre_covers_its_disc_exactly_once() {
        let c = Vec2::new(10.3, 9.7);
        let n = 17;
        let rim: Vec<Vec2> = (0..n)
            .map(|k| {
                let a = k as f32 / n as f32 * std::f32::consts::TAU;
                c + Vec2::new(a.cos(), a.sin()) * 8.6
            })
            .collect();
        let fan: Vec<Vec<Fixed>> = (0..n)
            .map(|k| {
                vec![
                    Fixed::from_pixels(c),
                    Fixed::from_pixels(rim[k]),
                    Fixed::from_pixels(rim[(k + 1) % n]),
                ]
            })
            .collect();
        let whole: Vec<Fixed> = rim.iter().map(|&p| Fixed::from_pixels(p)).collect();
        assert_eq!(coverage(&fan, 21, 20), coverage(&[whole], 21, 20));
    }

    #[test]
    fn may_cover_skips_boxes_without_a_pixel_centre() {
        // Between the centres of pixels 0 and 1 (x in [0.6, 1.4]): no centre inside.
        let thin = vec![px(0.6, 0.0), px(1.4, 0.0), px(1.0, 3.0)];
        assert!(!PolygonFiller::may_cover(&thin, 4, 0..4));
        assert!(PolygonFiller::may_cover(
            &[px(0.4, 0.0), px(1.4, 0.0), px(1.0, 3.0)],
            4,
            0..4
        ));
        // Off the image.
        assert!(!PolygonFiller::may_cover(
            &[px(5.0, 0.0), px(9.0, 0.0), px(7.0, 3.0)],
            4,
            0..4
        ));
        assert!(!PolygonFiller::may_cover(&[], 4, 0..4));
        // Off a band of rows: rows 0 to 2 have centres in it, rows 3 and on do not.
        let tall = [px(0.0, 0.0), px(4.0, 0.0), px(2.0, 3.0)];
        assert!(PolygonFiller::may_cover(&tall, 4, 2..4));
        assert!(!PolygonFiller::may_cover(&tall, 4, 3..8));
    }

    proptest! {
        /// The test from the corners' first centres is the test from the corners.
        #[test]
        fn may_cover_from_first_centres_is_may_cover(
            pts in prop::collection::vec((-30f32..50.0, -30f32..50.0), 1..6),
            rows in (0u32..20, 0u32..30),
        ) {
            let poly: Vec<Fixed> = pts.iter().map(|&(x, y)| px(x, y)).collect();
            let cells: Vec<[i32; 2]> = poly.iter().map(|p| p.first_centres()).collect();
            let lo = [0, 1].map(|k| cells.iter().map(|c| c[k]).min().unwrap());
            let hi = [0, 1].map(|k| cells.iter().map(|c| c[k]).max().unwrap());
            let rows = rows.0..rows.0 + rows.1;
            prop_assert_eq!(
                PolygonFiller::may_cover_centres(lo, hi, 20, rows.clone()),
                PolygonFiller::may_cover(&poly, 20, rows)
            );
        }

        /// Small triangles, filled centre by centre (by the filler, and by the renderer's
        /// own way in when it would take it), get the spans of the edge stepper: slivers,
        /// zero-area and axis-aligned ones, corners on pixel centres and edges, boxes cut by
        /// the image's sides and by row ranges.
        #[test]
        fn small_triangles_get_the_spans_of_the_edge_stepper(
            origin in (-4i64..24, -4i64..24),
            offsets in prop_oneof![
                prop::collection::vec((-1300i64..1300, -1300i64..1300), 3),
                // Within about a pixel: mostly boxes of one centre, or none.
                prop::collection::vec((-300i64..300, -300i64..300), 3),
            ],
            snap in 0usize..3,
            rows in (0u32..22, 0u32..22),
        ) {
            // On the sub-pixel grid, on half pixels (centres) or on whole pixels (edges).
            let grid = [1, HALF, SUBPIXEL][snap];
            let poly: Vec<Fixed> = offsets
                .iter()
                .map(|&(dx, dy)| Fixed {
                    x: origin.0 * SUBPIXEL + dx / grid * grid,
                    y: origin.1 * SUBPIXEL + dy / grid * grid,
                })
                .collect();
            let rows = rows.0.min(rows.1)..rows.0.max(rows.1);
            let mut filler = PolygonFiller::default();
            let mut fast = Vec::new();
            filler.fill(&poly, 20, rows.clone(), |y, x0, x1| fast.push((y, x0, x1)));
            let mut stepped = Vec::new();
            let range = (rows.start as i64, rows.end as i64);
            filler.fill_by_edges(&poly, 20, range, |y, x0, x1| stepped.push((y, x0, x1)));
            let t = [poly[0], poly[1], poly[2]];
            prop_assert!(agrees(t, 20, (rows.start, rows.end), &stepped));
            prop_assert_eq!(fast, stepped);
        }

        /// The lanes of a triangle near its block give the bits of the test written for
        /// any integer, on every row of the block.
        #[test]
        fn a_near_triangle_gets_the_same_bits_by_lanes(
            corners in prop::collection::vec((-2047i32..2048, -2047i32..2048), 3),
            snap in 0usize..3,
        ) {
            let grid = [1, HALF as i32, SUBPIXEL as i32][snap];
            let rel: Vec<(i32, i32)> =
                corners.iter().map(|&(x, y)| (x / grid * grid, y / grid * grid)).collect();
            let rel = [rel[0], rel[1], rel[2]];
            let bits = inside_bits(rel, SMALL_TRIANGLE as usize);
            prop_assert_eq!(near_inside_bits(rel), u32::from_le_bytes(bits));
        }

        /// A triangle reaching far past an image of 3 × 3 pixels is filled by testing
        /// the centres of its box cut to the image, its edge functions in 64 bits (too big
        /// for the 32 bits of a triangle near its box): the spans of the edge stepper.
        #[test]
        fn triangles_cut_to_a_small_image_get_the_spans_of_the_edge_stepper(
            corners in prop::collection::vec((-300f32..303.0, -300f32..303.0), 3),
        ) {
            let poly: Vec<Fixed> = corners.iter().map(|&(x, y)| px(x, y)).collect();
            let mut filler = PolygonFiller::default();
            let (mut fast, mut stepped) = (Vec::new(), Vec::new());
            filler.fill(&poly, 3, 0..3, |y, x0, x1| fast.push((y, x0, x1)));
            filler.fill_by_edges(&poly, 3, (0, 3), |y, x0, x1| stepped.push((y, x0, x1)));
            prop_assert_eq!(fast, stepped);
        }

        /// Filled band by band, a polygon covers exactly what it covers filled whole.
        #[test]
        fn bands_of_rows_get_exactly_the_spans_of_the_whole(
            pts in prop::collection::vec((-20f32..60.0, -20f32..60.0), 3..9),
            cut in 0u32..40,
        ) {
            let poly: Vec<Fixed> = pts.iter().map(|&(x, y)| px(x, y)).collect();
            let mut filler = PolygonFiller::default();
            let mut whole = Vec::new();
            filler.fill(&poly, 40, 0..40, |y, x0, x1| whole.push((y, x0, x1)));
            let mut banded = Vec::new();
            filler.fill(&poly, 40, 0..cut, |y, x0, x1| banded.push((y, x0, x1)));
            filler.fill(&poly, 40, cut..40, |y, x0, x1| banded.push((y, x0, x1)));
            prop_assert_eq!(whole, banded);
        }
    }

    proptest! {
        /// Stepping an edge row by row gives exactly the crossing computed afresh for each row.
        #[test]
        fn edge_stepping_matches_the_direct_formula(
            top in (-5000i64..5000, -5000i64..5000),
            d in (-9000i64..9000, 1i64..9000),
        ) {
            let (top, bottom) = (Fixed { x: top.0, y: top.1 }, Fixed { x: top.0 + d.0, y: top.1 + d.1 });
            if let Some(mut e) = Edge::new(top, bottom, (0, 1000)) {
                for j in e.first..e.end {
                    let cy = j * SUBPIXEL + HALF;
                    let n = top.x * d.1 + (cy - top.y) * d.0 - HALF * d.1;
                    prop_assert_eq!(e.i, ceil_div(n, SUBPIXEL * d.1), "row {}", j);
                    e.step();
                }
            }
        }

        /// A grid of quads with jittered shared corners covers its rectangle exactly once.
        #[test]
        fn a_jittered_grid_covers_every_pixel_once(jitter in prop::collection::vec((-0.45f32..0.45, -0.45f32..0.45), 36)) {
            let n = 5; // 5 × 5 cells, 6 × 6 corners, each cell ~3 px
            let corner = |i: usize, j: usize| {
                let (dx, dy) = if i == 0 || j == 0 || i == n || j == n { (0.0, 0.0) } else { jitter[j * (n + 1) + i] };
                Fixed::from_pixels(Vec2::new((i as f32 + dx) * 3.0, (j as f32 + dy) * 3.0))
            };
            let mut quads = Vec::new();
            for j in 0..n {
                for i in 0..n {
                    quads.push(vec![corner(i, j), corner(i + 1, j), corner(i + 1, j + 1), corner(i, j + 1)]);
                }
            }
            let counts = coverage(&quads, 15, 15);
            prop_assert!(counts.iter().all(|&c| c == 1), "\n{}", picture(&counts, 15));
        }

        /// Random points inside a square, triangulated as a fan from a random interior point
        /// to the square's boundary: every pixel of the square is covered exactly once.
        #[test]
        fn a_random_triangulation_of_a_square_covers_it_once(
            centre in (0.5f32..11.5, 0.5f32..11.5),
            cuts in prop::collection::btree_set(1u32..192, 3..20),
        ) {
            // Extra boundary points at quarter-pixel positions along the square's perimeter.
            let perim = |t: u32| -> Vec2 {
                let s = t as f32 * 0.25; // quarter-pixel steps along the 48 px perimeter
                match s {
                    s if s < 12.0 => Vec2::new(s, 0.0),
                    s if s < 24.0 => Vec2::new(12.0, s - 12.0),
                    s if s < 36.0 => Vec2::new(36.0 - s, 12.0),
                    s => Vec2::new(0.0, 48.0 - s),
                }
            };
            let mut ring: Vec<Vec2> = vec![Vec2::ZERO, Vec2::new(12.0, 0.0), Vec2::new(12.0, 12.0), Vec2::new(0.0, 12.0)];
            ring.extend(cuts.iter().map(|&t| perim(t)));
            // Order the ring by position along the perimeter.
            let key = |p: &Vec2| -> f32 {
                if p.y == 0.0 && p.x < 12.0 { p.x } else if p.x == 12.0 && p.y < 12.0 { 12.0 + p.y }
                else if p.y == 12.0 && p.x > 0.0 { 36.0 - p.x } else { 48.0 - p.y }
            };
            ring.sort_by(|a, b| key(a).total_cmp(&key(b)));
            ring.dedup();
            let c = Fixed::from_pixels(Vec2::new(centre.0, centre.1));
            let tris: Vec<Vec<Fixed>> = (0..ring.len())
                .map(|k| vec![c, Fixed::from_pixels(ring[k]), Fixed::from_pixels(ring[(k + 1) % ring.len()])])
                .collect();
            let counts = coverage(&tris, 12, 12);
            prop_assert!(counts.iter().all(|&c| c == 1), "\n{}", picture(&counts, 12));
        }
    }
}
