//! The patch mesh shadings PDF and EPS write (ISO 32000-1, 8.7.4.5.7–8, shading types 6
//! and 7; PLRM 3rd ed., 4.9.3): a mesh's sub-patches cut into shadings, and each shading's
//! vertex stream.
//!
//! Layout: the vertex stream holds per patch an 8-bit edge flag ([`records`]: 0, or 1–3
//! when the patch starts on an edge of the previous one and sends only 12 points and 2
//! colours), the 16 (or 12; type 6: 12, or 8) control points as unsigned integers of
//! [`coordinate_bits`] bits (the fewest of 12, 16, 24 and 32 whose step `span / (2^b − 1)`
//! over the shading's bounding box is at most [`MAX_COORD_STEP`] = 1/16 px: 12 bits for
//! boxes up to 255 px, 16 up to 4095 px) mapped by `/Decode` onto that box, then 4 RGB
//! colours as 8-bit integers mapped onto `[0, 1]`. Every patch is thus a whole number of
//! bytes (77 at 16 bits, 55 flagged; 61 and 43 at 12 bits: the points come in pairs), which
//! sidesteps the renderers' disagreement on byte alignment between patches. A mesh's
//! sub-patches are cut into runs of Coons (type 6) and tensor-product (type 7) patches
//! ([`shading_runs`]), and a run larger than 255 px into [`tiles`] of 12-bit shadings when
//! that makes the file smaller ([`mesh_shadings`]). The 16 points go in the order, as
//! `(row, col)` of ogm's `points[row][col]` (row along `v`, column along `u`):
//! `(0,0) (1,0) (2,0) (3,0) (3,1) (3,2) (3,3) (2,3) (1,3) (0,3) (0,2) (0,1)` (the boundary
//! loop, down the `u = 0` side first), then the interior `(1,1) (2,1) (2,2) (1,2)`; colours
//! at `(0,0) (3,0) (3,3) (0,3)`. This is the order the spec's `p00 p01 … p21` names with
//! `p_ij = points[j][i]`, verified against poppler, MuPDF, Ghostscript and PDFium with
//! asymmetric patches (`shared/tools/render-check/verify_order.py`). Folded patches are
//! not a case to rely on: MuPDF paints them in stripes.

use std::ops::Range;

use glam::DVec2;
use ogm_geom::{BezierPatch, FergusonPatch};

use crate::number::num;
use crate::subdivide::one_signed;
use crate::subdivide::MeshPatch;
use crate::svg::{control_box, coons_interior};

/// Stream order of the 16 points, as `(row, col)` of [`MeshPatch::points`].
const STREAM_ORDER: [(usize, usize); 16] = [
    (0, 0),
    (1, 0),
    (2, 0),
    (3, 0),
    (3, 1),
    (3, 2),
    (3, 3),
    (2, 3),
    (1, 3),
    (0, 3),
    (0, 2),
    (0, 1),
    (1, 1),
    (2, 1),
    (2, 2),
    (1, 2),
];
/// Stream order of the 4 corner colours, as `(row, col)` of [`MeshPatch::colors`].
const COLOR_ORDER: [(usize, usize); 4] = [(0, 0), (1, 0), (1, 1), (0, 1)];

/// The bounds `(lo, hi)` of some patches' control points, grown by `p`'s.
fn grow((lo, hi): (DVec2, DVec2), p: &MeshPatch) -> (DVec2, DVec2) {
    let (a, b) = control_box(&p.points);
    (lo.min(a), hi.max(b))
}

const EMPTY_BOUNDS: (DVec2, DVec2) = (DVec2::INFINITY, DVec2::NEG_INFINITY);

/// The `/Decode` box of control-point bounds: widened by 1 % (at least one unit) and rounded
/// out to integers.
fn widen((lo, hi): (DVec2, DVec2)) -> (DVec2, DVec2) {
    let margin = ((hi - lo) * 0.01).max(DVec2::ONE);
    ((lo - margin).floor(), (hi + margin).ceil())
}

/// The `/Decode` box of a set of patches ([`widen`] of their control points' bounds).
fn decode_box(patches: &[MeshPatch]) -> (DVec2, DVec2) {
    widen(patches.iter().fold(EMPTY_BOUNDS, grow))
}

/// `range` of `patches` cut, in order, into the longest pieces whose decode box is at most
/// [`TILE_SPAN`] wide and high (so their coordinates take 12 bits); a patch larger than that
/// is a piece of its own.
fn tiles(patches: &[MeshPatch], range: Range<usize>) -> Vec<Range<usize>> {
    let mut out = Vec::new();
    let (mut start, mut bounds) = (range.start, EMPTY_BOUNDS);
    for i in range.clone() {
        let grown = grow(bounds, &patches[i]);
        let (lo, hi) = widen(grown);
        if i > start && (hi - lo).max_element() > TILE_SPAN {
            out.push(start..i);
            (start, bounds) = (i, grow(EMPTY_BOUNDS, &patches[i]));
        } else {
            bounds = grown;
        }
    }
    if start < range.end {
        out.push(start..range.end);
    }
    out
}

/// Largest coordinate step accepted, in canvas units: 1/16 px (16 bits then cover a 4k
/// image). Measured on the renderer test's meshes (`docs/formats.md`, *PDF*) against the
/// earlier 1/100 px (16 bits up to 655 px), with the 12-bit tiles on one lattice: 15–22 %
/// fewer bytes; means within 0.005 level in pdftoppm and Ghostscript, MuPDF +0.05 on the
/// fitted meshes. At 1/32 px the fitted meshes saved 9 % and the smaller ones nothing.
const MAX_COORD_STEP: f64 = 1.0 / 16.0;

/// Widest decode box of a 12-bit shading: `(2¹² − 1) ·` [`MAX_COORD_STEP`], 255.9 px.
const TILE_SPAN: f64 = 4095.0 * MAX_COORD_STEP;

/// Widest run of control points, in `x`, that [`crate::paint_order`] puts in one column
/// block: a block row-major within it then cuts into tiles of 12-bit coordinates, whose
/// decode box ([`widen`]: 1 % and up to 2 units more on each side) is at most
/// [`TILE_SPAN`].
pub(crate) const BLOCK_SPAN: f64 = (TILE_SPAN - 4.0) / 1.02;

/// Bits per colour component in the stream (8: the renderers' own output is 8-bit; the
/// rounding, at most half a level at the corners, is measured in `docs/formats.md`).
const BITS_PER_COMPONENT: u32 = 8;

/// Bits per coordinate for a decode box of `span` units: the smallest of 12, 16, 24 and 32
/// whose step `span / (2^b − 1)` is at most [`MAX_COORD_STEP`] (a patch sends an even number
/// of coordinates, so it stays a whole number of bytes whatever a renderer assumes).
fn coordinate_bits(span: f64) -> u32 {
    [12u32, 16, 24]
        .into_iter()
        .find(|&b| span / ((1u64 << b) - 1) as f64 <= MAX_COORD_STEP)
        .unwrap_or(32)
}

/// Bytes of one patch in the stream with `bits` per coordinate.
fn patch_bytes(bits: u32) -> usize {
    1 + 32 * bits as usize / 8 + 12 * BITS_PER_COMPONENT as usize / 8
}

/// One patch as the stream carries it: its edge flag and the patch, possibly re-oriented.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Record {
    /// 0: all 16 points and 4 colours follow; 1, 2, 3: the patch's first 4 stream points and
    /// first 2 colours are the previous record's edge [`SHARED`]`[f − 1]` and are not sent.
    pub flag: u8,
    /// The patch in the orientation written (one of its [`orientations`], for an edge shared
    /// the other way round).
    pub patch: MeshPatch,
}

/// For flag `f` (1, 2, 3): the previous patch's stream-point positions (in [`STREAM_ORDER`])
/// and colour positions (in [`COLOR_ORDER`]) that become the new patch's points
/// `p00 p01 p02 p03` and colours `c1 c2` (ISO 32000-1, Table 85: f = 1 shares
/// `p03 p13 p23 p33` and `c2 c3`, f = 2 `p33 p32 p31 p30` and `c3 c4`, f = 3
/// `p30 p20 p10 p00` and `c4 c1`).
const SHARED: [([usize; 4], [usize; 2]); 3] = [
    ([3, 4, 5, 6], [1, 2]),
    ([6, 7, 8, 9], [2, 3]),
    ([9, 10, 11, 0], [3, 0]),
];

/// Largest distance, in canvas units, at which two sub-patch points count as the same point
/// (neighbouring sub-patches of one patch are computed separately: they agree to rounding).
const SAME_POINT: f64 = 1e-7;

/// The patch with `v` reversed: `points'[r][c] = points[3 − r][c]`, `colors'[r][c] =
/// colors[1 − r][c]` (the same surface and colours; only the parameter runs the other way).
fn flip_v(p: &MeshPatch) -> MeshPatch {
    let mut q = *p;
    for r in 0..4 {
        q.points[r] = p.points[3 - r];
    }
    q.colors = [p.colors[1], p.colors[0]];
    q
}

/// The patch with `u` and `v` swapped: `points'[r][c] = points[c][r]`, `colors'[r][c] =
/// colors[c][r]` (the same surface and colours, `S'(u, v) = S(v, u)`).
fn transpose(p: &MeshPatch) -> MeshPatch {
    let mut q = *p;
    for r in 0..4 {
        for c in 0..4 {
            q.points[r][c] = p.points[c][r];
        }
    }
    q.colors = [
        [p.colors[0][0], p.colors[1][0]],
        [p.colors[0][1], p.colors[1][1]],
    ];
    q
}

/// The 8 orientations of a patch (reflections in `u`, `v` and the diagonal): the same
/// surface and colours, parameterised differently. The first is the patch itself, the
/// second its `v`-flip.
fn orientations(p: &MeshPatch) -> [MeshPatch; 8] {
    let v = flip_v(p);
    let t = transpose(p);
    let tv = transpose(&v);
    let vt = flip_v(&t);
    let vtv = flip_v(&tv);
    let tvt = transpose(&vt);
    let vtvt = flip_v(&tvt);
    [*p, v, t, tv, vt, vtv, tvt, vtvt]
}

/// Whether a patch may fold: its Jacobian `det(∂S/∂u, ∂S/∂v)` is zero or takes both signs on
/// a 5 × 5 grid. Inside a fold the renderers' rule (larger `v` wins) depends on the
/// orientation, so such a patch is never re-oriented.
fn may_fold(p: &MeshPatch) -> bool {
    !one_signed(
        &FergusonPatch::from_bezier(&BezierPatch { points: p.points }),
        5,
    )
}

/// The flag (1–3) under which `p` can follow `prev`: its points `p00 … p03` and colours
/// `c1 c2` equal that edge of `prev` (points within [`SAME_POINT`], colours exactly).
fn shared_flag(prev: &MeshPatch, p: &MeshPatch) -> Option<u8> {
    (0..3).find_map(|f| {
        let (pts, cols) = SHARED[f];
        let same_points = (0..4).all(|k| {
            let (r, c) = STREAM_ORDER[pts[k]];
            let (nr, nc) = STREAM_ORDER[k];
            (prev.points[r][c] - p.points[nr][nc]).length() <= SAME_POINT
        });
        let same_colors = (0..2).all(|k| {
            let (r, c) = COLOR_ORDER[cols[k]];
            let (nr, nc) = COLOR_ORDER[k];
            prev.colors[r][c] == p.colors[nr][nc]
        });
        (same_points && same_colors).then_some(f as u8 + 1)
    })
}

/// The stream records of `patches`, in their order: a patch that starts on an edge of the
/// previous record (as is, or in another of its [`orientations`] where it cannot fold) is
/// flagged and sends 12 points and 2 colours. Sub-patches of one mesh patch chain along each
/// sub-row with f = 2, every other one flipped (each one's `u = 0` side is the previous
/// one's `u = 1` side, which flag 2 reads bottom-up), and, in the boustrophedon order of
/// [`crate::split_patches`], from one sub-row to the next through a transposed patch.
fn records(patches: &[MeshPatch]) -> Vec<Record> {
    let mut out: Vec<Record> = Vec::with_capacity(patches.len());
    for (i, p) in patches.iter().enumerate() {
        let rec = out.last().and_then(|prev| chained(&prev.patch, p));
        out.push(rec.unwrap_or_else(|| Record {
            flag: 0,
            patch: unflagged(p, patches.get(i + 1)),
        }));
    }
    out
}

/// `p` as a record that starts on an edge of `prev`: as is, or in another of its
/// [`orientations`] where it cannot fold.
fn chained(prev: &MeshPatch, p: &MeshPatch) -> Option<Record> {
    if let Some(flag) = shared_flag(prev, p) {
        return Some(Record { flag, patch: *p });
    }
    if may_fold(p) {
        return None;
    }
    orientations(p)[1..]
        .iter()
        .find_map(|q| shared_flag(prev, q).map(|flag| Record { flag, patch: *q }))
}

/// The orientation of an unflagged record `p`: the first of its [`orientations`] that the
/// `next` patch can start on (in a right-to-left sub-row the patch as it is offers its left
/// edge, which is not the one the next needs), else `p` itself; a patch that may fold keeps
/// its own.
fn unflagged(p: &MeshPatch, next: Option<&MeshPatch>) -> MeshPatch {
    match next {
        Some(n) if !may_fold(p) => orientations(p)
            .into_iter()
            .find(|q| chained(q, n).is_some())
            .unwrap_or(*p),
        _ => *p,
    }
}

/// Values packed high bit first, as the vertex stream holds them (ISO 32000-1, 8.7.4.5.5).
#[derive(Default)]
struct BitWriter {
    bytes: Vec<u8>,
    acc: u64,
    pending: u32,
}

impl BitWriter {
    /// Appends the `bits` low bits of `v` (`bits ≤ 32`).
    fn push(&mut self, v: u64, bits: u32) {
        self.acc = (self.acc << bits) | (v & ((1u64 << bits) - 1));
        self.pending += bits;
        while self.pending >= 8 {
            self.pending -= 8;
            self.bytes.push((self.acc >> self.pending) as u8);
        }
        self.acc &= (1u64 << self.pending) - 1;
    }
}

/// Largest distance, in canvas units, between a sub-patch's interior control points and
/// its Coons interior ([`coons_interior`], ISO 32000-1, 8.7.4.5.7) at which it is written as
/// a type-6 (Coons) patch: 0.05 px. The surface moves by `Σ_{i,j∈{1,2}} B_i(u) B_j(v) δ_ij`
/// (`δ_ij` the interior points' differences, `B_i` the cubic Bernstein polynomials), at most
/// `(B_1 + B_2)² · max|δ| = (3/4)² · 0.05 ≤ 0.03 px` (`B_1(t) + B_2(t) = 3t(1 − t) ≤ 3/4`).
/// The renderer derives the interior from the quantised boundary; the formula's weights sum
/// to `(4 + 12 + 4 + 6 + 1)/9 = 3` in absolute value, so that adds at most `3 · step/2`
/// (0.094 px at [`MAX_COORD_STEP`], 0.015 px at 16 bits on a 655 px box). Measured (`docs/formats.md`, *PDF*): the renders move
/// by at most 0.005 level in mean against 1/100 px, which keeps 3× fewer patches type 6.
pub(crate) const COONS_TOLERANCE: f64 = 0.05;

/// Whether `p` is a Coons patch within [`COONS_TOLERANCE`]: each interior control point
/// `(1,1) (1,2) (2,1) (2,2)` within that distance of the one the spec's formula derives
/// from the 12 boundary points.
pub(crate) fn is_coons(p: &MeshPatch) -> bool {
    let c = coons_interior(&p.points);
    let interior = [
        p.points[1][1],
        p.points[1][2],
        p.points[2][1],
        p.points[2][2],
    ];
    c.iter()
        .zip(&interior)
        .all(|(a, b)| (*a - *b).length() <= COONS_TOLERANCE)
}

/// Fewest consecutive Coons sub-patches worth a shading of their own: a run shorter than
/// this stays in the surrounding type-7 shading (a separate shading cost its dictionary, a
/// pattern, a content line and two cross-reference entries, about 300 bytes, and it splits
/// the type-7 run around it into two; a type-6 patch saves 16 bytes of 16-bit coordinates
/// (12 at 12 bits)
/// before compression, fewer after; 64 measured smallest of 8, 24 and 64 on the fitted
/// coffee meshes, by 0.1–1 %).
const MIN_COONS_RUN: usize = 64;

/// The shading type (6 or 7) of each consecutive run of `patches`, as `(type, range)`:
/// maximal runs of [`is_coons`] sub-patches of at least [`MIN_COONS_RUN`] become type 6,
/// everything between them type 7. Painting the runs in order is painting `patches` in order,
/// so overlaps (folds) resolve as in one shading.
pub(crate) fn shading_runs(patches: &[MeshPatch]) -> Vec<(u8, std::ops::Range<usize>)> {
    let coons: Vec<bool> = patches.iter().map(is_coons).collect();
    let mut runs: Vec<(u8, std::ops::Range<usize>)> = Vec::new();
    let mut push = |kind: u8, r: std::ops::Range<usize>| match runs.last_mut() {
        Some((k, last)) if *k == kind => last.end = r.end,
        _ => runs.push((kind, r)),
    };
    let mut i = 0;
    while i < patches.len() {
        let mut j = i + 1;
        while j < patches.len() && coons[j] == coons[i] {
            j += 1;
        }
        let kind = if coons[i] && j - i >= MIN_COONS_RUN {
            6
        } else {
            7
        };
        push(kind, i..j);
        i = j;
    }
    runs
}

/// The `/Decode` box a shading of `patches` is written on: [`decode_box`], and for 12 bits
/// exactly [`TILE_SPAN`] from its whole-pixel corner, a step of exactly [`MAX_COORD_STEP`],
/// so that neighbouring tiles round a point they share to the same place (no hairline
/// between them).
fn stream_box(patches: &[MeshPatch]) -> (DVec2, DVec2) {
    let (lo, hi) = decode_box(patches);
    if coordinate_bits((hi - lo).max_element()) == 12 {
        (lo, lo + DVec2::splat(TILE_SPAN))
    } else {
        (lo, hi)
    }
}

/// The vertex stream of one shading of type `kind` (6: the 12 boundary points per patch, 8
/// flagged; 7: 16, 12 flagged), uncompressed, on its [`stream_box`]: the bytes, the box and
/// the coordinate bits (what the tests decode; the writers go through [`shading`]).
#[cfg(test)]
fn vertex_stream(patches: &[MeshPatch], kind: u8) -> (Vec<u8>, (DVec2, DVec2), u32) {
    vertex_stream_in(patches, kind, stream_box(patches))
}

/// [`vertex_stream`] on a given box `(lo, hi)` holding every control point of `patches`.
fn vertex_stream_in(
    patches: &[MeshPatch],
    kind: u8,
    (lo, hi): (DVec2, DVec2),
) -> (Vec<u8>, (DVec2, DVec2), u32) {
    let bits = coordinate_bits((hi - lo).max_element());
    let span = hi - lo;
    let cmax = ((1u64 << bits) - 1) as f64;
    let kmax = ((1u64 << BITS_PER_COMPONENT) - 1) as f64;
    let npoints = if kind == 6 { 12 } else { 16 };
    let mut out = BitWriter {
        bytes: Vec::with_capacity(patches.len() * patch_bytes(bits)),
        ..BitWriter::default()
    };
    for rec in records(patches) {
        let p = &rec.patch;
        // A flagged patch omits its first 4 points and 2 colours (the previous one's edge).
        let (skip_p, skip_c) = if rec.flag == 0 { (0, 0) } else { (4, 2) };
        out.push(rec.flag.into(), 8);
        for &(r, c) in &STREAM_ORDER[skip_p..npoints] {
            let q = (p.points[r][c] - lo) / span;
            for t in [q.x, q.y] {
                out.push((t.clamp(0.0, 1.0) * cmax).round() as u64, bits);
            }
        }
        for &(r, c) in &COLOR_ORDER[skip_c..] {
            for v in p.colors[r][c].to_array() {
                out.push(
                    (v.clamp(0.0, 1.0) * kmax).round() as u64,
                    BITS_PER_COMPONENT,
                );
            }
        }
        debug_assert_eq!(out.pending, 0, "every record is whole bytes");
    }
    (out.bytes, (lo, hi), bits)
}

/// Bytes a shading costs besides its dictionary and its stream: the object's and the
/// stream's framing (about 70), and its pattern in the page's resources, its content line
/// and its cross-reference row, all three compressed (about 20, as [`crate::to_pdf`] writes
/// them: an object stream and a cross-reference stream). 180 before those were compressed;
/// on the renderer test's meshes the two give the same files but for 189 bytes fewer on
/// the bundled photo's artwork.
const SHADING_OVERHEAD: usize = 90;

/// One shading of a mesh's sub-patches, as PDF and EPS write it.
pub(crate) struct Shading {
    /// The sub-patches it paints, a range of the mesh's [`crate::split_patches`], in paint
    /// order.
    pub range: Range<usize>,
    /// 6 (Coons) or 7 (tensor product).
    pub kind: u8,
    /// Its `/Decode` box.
    pub bounds: (DVec2, DVec2),
    /// Its dictionary entries: type, colour space, bits, `/Decode` (no data source).
    pub dict: String,
    /// Its vertex stream, deflated (zlib).
    pub data: Vec<u8>,
}

/// One shading of type `kind` of `patches[range]`, on its own box.
pub(crate) fn shading(patches: &[MeshPatch], range: Range<usize>, kind: u8) -> Shading {
    shading_in(patches, range.clone(), kind, stream_box(&patches[range]))
}

/// One shading of type `kind` of `patches[range]` on the box `bounds` (which must hold their
/// control points): the parts of a shading cut for a size limit ([`crate::write_eps`]) keep
/// its box, so they round the points they share alike.
pub(crate) fn shading_in(
    patches: &[MeshPatch],
    range: Range<usize>,
    kind: u8,
    bounds: (DVec2, DVec2),
) -> Shading {
    let (data, (lo, hi), bits) = vertex_stream_in(&patches[range.clone()], kind, bounds);
    let dict = format!(
        "/ShadingType {kind} /ColorSpace /DeviceRGB /BitsPerCoordinate {bits} /BitsPerComponent {BITS_PER_COMPONENT} /BitsPerFlag 8 /Decode [{} {} {} {} 0 1 0 1 0 1]",
        num(lo.x, 4),
        num(hi.x, 4),
        num(lo.y, 4),
        num(hi.y, 4)
    );
    Shading {
        range,
        kind,
        bounds: (lo, hi),
        dict,
        data: deflate(&data),
    }
}

/// The shadings of one mesh's sub-patches (`split_patches`), in paint order: each run of
/// [`shading_runs`] as one shading, or as its [`tiles`] when they cost fewer bytes.
pub(crate) fn mesh_shadings(patches: &[MeshPatch]) -> Vec<Shading> {
    let mut out = Vec::new();
    for (kind, range) in shading_runs(patches) {
        let whole = vec![shading(patches, range.clone(), kind)];
        let pieces = tiles(patches, range);
        if pieces.len() == 1 {
            out.extend(whole);
            continue;
        }
        let tiled: Vec<_> = pieces
            .into_iter()
            .map(|r| shading(patches, r, kind))
            .collect();
        let cost = |s: &[Shading]| -> usize {
            s.iter()
                .map(|s| s.dict.len() + s.data.len() + SHADING_OVERHEAD)
                .sum()
        };
        out.extend(if cost(&tiled) < cost(&whole) {
            tiled
        } else {
            whole
        });
    }
    out
}

/// `data` as a zlib stream (RFC 1950, PDF's `/FlateDecode`), by libdeflate at its highest
/// level (12): on the fitted frame mesh of the renderer test 1.0 % fewer bytes than zlib's
/// level 9 (`docs/formats.md`, *PDF*), any inflater reads it.
pub(crate) fn deflate(data: &[u8]) -> Vec<u8> {
    let mut z = libdeflater::Compressor::new(libdeflater::CompressionLvl::best());
    let mut out = vec![0; z.zlib_compress_bound(data.len())];
    let n = z
        .zlib_compress(data, &mut out)
        .expect("the bound holds the stream");
    out.truncate(n);
    out
}

/// The bytes a zlib stream inflates to ([`deflate`]'s inverse, for the tests that read the
/// files back).
#[cfg(test)]
pub(crate) fn inflate(data: &[u8]) -> Vec<u8> {
    use std::io::Read;
    let mut raw = Vec::new();
    flate2::read::ZlibDecoder::new(data)
        .read_to_end(&mut raw)
        .expect("a zlib stream");
    raw
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::subdivide::{split_patches, SplitOptions};
    use crate::to_pdf;
    use ogm_mesh::Artwork;

    #[test]
    fn stream_order_visits_every_point_once() {
        let mut seen = [[false; 4]; 4];
        for (r, c) in STREAM_ORDER {
            assert!(!seen[r][c]);
            seen[r][c] = true;
        }
        // Boundary first (12, a closed loop of neighbours), interior last.
        for w in STREAM_ORDER[..12].windows(2) {
            let d = w[0].0.abs_diff(w[1].0) + w[0].1.abs_diff(w[1].1);
            assert_eq!(d, 1);
        }
        assert!(STREAM_ORDER[12..]
            .iter()
            .all(|&(r, c)| (1..3).contains(&r) && (1..3).contains(&c)));
    }

    #[test]
    fn coordinate_bits_follow_the_box() {
        assert_eq!(coordinate_bits(255.0), 12);
        assert_eq!(coordinate_bits(TILE_SPAN), 12);
        assert_eq!(coordinate_bits(256.0), 16);
        assert_eq!(coordinate_bits(4095.0), 16);
        assert_eq!(coordinate_bits(4096.0), 24);
        assert_eq!(coordinate_bits(2_000_000.0), 32);
    }

    /// Decodes a vertex stream (flags included) back into patches, as a renderer reads it.
    /// Type 6: 12 points per patch, the interior derived by the spec's Coons formula.
    fn decode(data: &[u8], (lo, hi): (DVec2, DVec2), bits: u32, kind: u8) -> Vec<MeshPatch> {
        let npoints = if kind == 6 { 12 } else { 16 };
        let cmax = ((1u64 << bits) - 1) as f64;
        // Read position in bits; values are packed high bit first.
        let at = std::cell::Cell::new(0usize);
        let rd = |n: u32| {
            let mut v = 0u64;
            for _ in 0..n {
                let (byte, bit) = (at.get() / 8, 7 - at.get() % 8);
                v = (v << 1) | u64::from((data[byte] >> bit) & 1);
                at.set(at.get() + 1);
            }
            v
        };
        let mut out: Vec<MeshPatch> = Vec::new();
        while at.get() < data.len() * 8 {
            let flag = rd(8) as usize;
            let mut pts = [DVec2::ZERO; 16];
            let mut cols = [glam::DVec3::ZERO; 4];
            let (first_p, first_c) = if flag == 0 {
                (0, 0)
            } else {
                let prev = out.last().expect("a flagged first patch");
                let (sp, sc) = SHARED[flag - 1];
                for k in 0..4 {
                    let (r, c) = STREAM_ORDER[sp[k]];
                    pts[k] = prev.points[r][c];
                }
                for k in 0..2 {
                    let (r, c) = COLOR_ORDER[sc[k]];
                    cols[k] = prev.colors[r][c];
                }
                (4, 2)
            };
            for q in pts.iter_mut().take(npoints).skip(first_p) {
                let x = rd(bits) as f64 / cmax;
                let y = rd(bits) as f64 / cmax;
                *q = lo + DVec2::new(x, y) * (hi - lo);
            }
            for c in cols.iter_mut().skip(first_c) {
                *c = glam::DVec3::new(rd(8) as f64, rd(8) as f64, rd(8) as f64) / 255.0;
            }
            let mut p = MeshPatch {
                points: [[DVec2::ZERO; 4]; 4],
                colors: [[glam::DVec3::ZERO; 2]; 2],
            };
            for (k, &(r, c)) in STREAM_ORDER.iter().enumerate().take(npoints) {
                p.points[r][c] = pts[k];
            }
            if kind == 6 {
                let c = coons_interior(&p.points);
                [
                    p.points[1][1],
                    p.points[1][2],
                    p.points[2][1],
                    p.points[2][2],
                ] = c;
            }
            for (k, &(r, c)) in COLOR_ORDER.iter().enumerate() {
                p.colors[r][c] = cols[k];
            }
            out.push(p);
        }
        out
    }

    #[test]
    fn the_bit_writer_packs_high_bit_first() {
        let mut w = BitWriter::default();
        w.push(0xABC, 12);
        w.push(0xDEF, 12);
        w.push(0x1, 8);
        w.push(0xFFFF_FFFF, 32);
        assert_eq!(w.bytes, [0xAB, 0xCD, 0xEF, 0x01, 0xFF, 0xFF, 0xFF, 0xFF]);
        assert_eq!(w.pending, 0);
    }

    #[test]
    fn the_flagged_stream_decodes_back_to_the_same_surfaces() {
        // 64, 1000 and 5000 px meshes: 12-, 16- and 24-bit coordinates.
        for (size, want_bits) in [(64.0, 12), (1000.0, 16), (5000.0, 24)] {
            let m = ogm_mesh::samples::curved(2, 1, size);
            let (patches, _) = split_patches(&m, &SplitOptions::default());
            let (data, (lo, hi), bits) = vertex_stream(&patches, 7);
            assert_eq!(bits, want_bits, "{size} px");
            let recs = records(&patches);
            let flagged = recs.iter().filter(|r| r.flag != 0).count();
            assert!(
                flagged * 2 > patches.len(),
                "most sub-patches share an edge"
            );
            // Whole bytes: a flag, 16 points and 4 colours unflagged, 12 and 2 flagged
            // (61 and 43 bytes at 12 bits, 77 and 55 at 16).
            let full = patch_bytes(bits);
            let saved = 4 * 2 * bits as usize / 8 + 2 * 3;
            assert_eq!(data.len(), patches.len() * full - flagged * saved);
            let decoded = decode(&data, (lo, hi), bits, 7);
            assert_eq!(decoded.len(), patches.len());
            let step = (hi - lo).max_element() / ((1u64 << bits) - 1) as f64;
            assert!(step <= MAX_COORD_STEP);
            for (k, ((d, rec), p)) in decoded.iter().zip(&recs).zip(&patches).enumerate() {
                // Each record is its patch in one of its orientations (the same surface).
                assert!(orientations(p).contains(&rec.patch), "patch {k}");
                for (u, v) in [(0.0, 0.0), (0.3, 0.7), (1.0, 0.5), (0.5, 1.0)] {
                    let e = (d.point_at(u, v) - rec.patch.point_at(u, v)).length();
                    assert!(e <= step, "{size} px, patch {k} at ({u}, {v}): {e}");
                    let c = (d.color_at(u, v) - rec.patch.color_at(u, v))
                        .abs()
                        .max_element();
                    assert!(
                        c <= 0.5 / 255.0 + 1e-12,
                        "patch {k} colour at ({u}, {v}): {c}"
                    );
                }
            }
        }
    }

    #[test]
    fn orientations_are_the_eight_reparameterisations_of_one_surface() {
        // An asymmetric patch: every orientation is distinct, and each is the patch read
        // through one of the square's 8 symmetries of (u, v), points and colours alike.
        let mut p = patch_of(|x, y| DVec2::new(10.0 * x + 0.7 * y * y, 8.0 * y + 0.3 * x * y));
        p.colors = [
            [
                glam::DVec3::new(0.1, 0.2, 0.3),
                glam::DVec3::new(0.9, 0.1, 0.5),
            ],
            [
                glam::DVec3::new(0.4, 0.8, 0.2),
                glam::DVec3::new(0.6, 0.3, 0.7),
            ],
        ];
        type Map = fn(f64, f64) -> (f64, f64);
        let maps: [Map; 8] = [
            |u, v| (u, v),
            |u, v| (u, 1.0 - v),
            |u, v| (v, u),
            |u, v| (1.0 - v, u),
            |u, v| (v, 1.0 - u),
            |u, v| (1.0 - v, 1.0 - u),
            |u, v| (1.0 - u, v),
            |u, v| (1.0 - u, 1.0 - v),
        ];
        let all = orientations(&p);
        assert_eq!(all[0], p);
        let mut used = [false; 8];
        for (k, o) in all.iter().enumerate() {
            assert!(all[..k].iter().all(|q| q != o), "orientation {k} repeats");
            let m = maps
                .iter()
                .position(|m| {
                    [(0.3, 0.7), (0.0, 1.0), (0.9, 0.2)].iter().all(|&(u, v)| {
                        let (a, b) = m(u, v);
                        (o.point_at(u, v) - p.point_at(a, b)).length() < 1e-9
                            && (o.color_at(u, v) - p.color_at(a, b)).length() < 1e-12
                    })
                })
                .expect("a symmetry of the square");
            used[m] = true;
        }
        assert!(used.iter().all(|&u| u));
    }

    #[test]
    fn a_boustrophedon_patch_is_one_chain_of_edge_flags() {
        // One smooth patch split finely: after the first sub-patch every record starts on
        // an edge of the one before (along a sub-row, and from each sub-row to the next).
        let opts = SplitOptions {
            tolerance: 0.1 / 255.0,
            ..SplitOptions::default()
        };
        let m = ogm_mesh::samples::curved(1, 1, 200.0);
        let (patches, _) = split_patches(&m, &opts);
        assert!(patches.len() >= 9);
        let recs = records(&patches);
        assert_eq!(recs[0].flag, 0);
        assert!(recs[1..].iter().all(|r| r.flag != 0));
        // Each record is its sub-patch in one of its orientations, and it decodes back.
        for (rec, p) in recs.iter().zip(&patches) {
            assert!(orientations(p).contains(&rec.patch));
        }
        let (data, bounds, bits) = vertex_stream(&patches, 7);
        let decoded = decode(&data, bounds, bits, 7);
        let step = (bounds.1 - bounds.0).max_element() / ((1u64 << bits) - 1) as f64;
        for (d, rec) in decoded.iter().zip(&recs) {
            for (u, v) in [(0.0, 0.0), (0.4, 0.9), (1.0, 1.0)] {
                assert!((d.point_at(u, v) - rec.patch.point_at(u, v)).length() <= step);
            }
        }
    }

    #[test]
    fn folded_patches_are_never_flipped() {
        // A patch whose top-right corner is pulled over to the left folds; flipping it would
        // change which layer a renderer paints on top.
        let mut p = patch_of(DVec2::new);
        assert!(!may_fold(&p));
        p.points[0][3] = DVec2::new(-3.0, 0.5);
        p.points[0][2] = DVec2::new(-2.0, 0.2);
        assert!(may_fold(&p));
    }

    /// A patch with control point `(r, c)` at `point(c, r)` and black corners.
    fn patch_of(point: impl Fn(f64, f64) -> DVec2) -> MeshPatch {
        let mut p = MeshPatch {
            points: [[DVec2::ZERO; 4]; 4],
            colors: [[glam::DVec3::ZERO; 2]; 2],
        };
        for r in 0..4 {
            for c in 0..4 {
                p.points[r][c] = point(c as f64, r as f64);
            }
        }
        p
    }

    /// A `k × k` grid of bilinear (hence Coons) unit patches, then `n` with a moved interior.
    fn grid_then_tensor(k: usize, n: usize) -> Vec<MeshPatch> {
        let mut out = Vec::new();
        for idx in 0..k * k + n {
            let (x0, y0) = ((idx % k) as f64 * 3.0, (idx / k) as f64 * 3.0);
            let mut p = patch_of(|x, y| DVec2::new(x0 + x, y0 + y));
            p.colors = [[glam::DVec3::splat(0.5); 2]; 2];
            if idx >= k * k {
                p.points[1][2] += DVec2::new(0.4, -0.3);
            }
            out.push(p);
        }
        out
    }

    #[test]
    fn coons_patches_are_recognised_within_the_tolerance() {
        let ps = grid_then_tensor(1, 1);
        assert!(is_coons(&ps[0]));
        assert!(!is_coons(&ps[1]));
        let mut q = ps[0];
        q.points[2][1] += DVec2::new(COONS_TOLERANCE * 0.9, 0.0);
        assert!(is_coons(&q));
        q.points[2][1] += DVec2::new(COONS_TOLERANCE * 0.2, 0.0);
        assert!(!is_coons(&q));
    }

    #[test]
    fn runs_keep_the_order_and_only_long_coons_runs_become_type_6() {
        // 81 Coons patches, then 3 tensor ones: one type-6 run, one type-7 run.
        let ps = grid_then_tensor(9, 3);
        assert_eq!(shading_runs(&ps), vec![(6, 0..81), (7, 81..84)]);
        // A Coons run shorter than MIN_COONS_RUN stays type 7.
        let short = grid_then_tensor(2, 3);
        assert_eq!(shading_runs(&short), vec![(7, 0..7)]);
        assert!(shading_runs(&[]).is_empty());
    }

    #[test]
    fn a_type_6_stream_decodes_back_to_the_same_surfaces() {
        let ps = grid_then_tensor(9, 0);
        let (data, (lo, hi), bits) = vertex_stream(&ps, 6);
        let recs = records(&ps);
        let flagged = recs.iter().filter(|r| r.flag != 0).count();
        assert!(flagged > 0);
        // 12-bit coordinates: 1 + 24 · 1.5 + 12 bytes unflagged, 1 + 16 · 1.5 + 6 flagged.
        assert_eq!(bits, 12);
        assert_eq!(data.len(), ps.len() * 49 - flagged * 18);
        let decoded = decode(&data, (lo, hi), bits, 6);
        assert_eq!(decoded.len(), ps.len());
        // The spec's interior from the quantised boundary: within 3 half-steps (module docs).
        let step = (hi - lo).max_element() / 4095.0;
        for (d, rec) in decoded.iter().zip(&recs) {
            for (u, v) in [(0.0, 0.0), (0.3, 0.7), (0.5, 0.5), (1.0, 0.2)] {
                let e = (d.point_at(u, v) - rec.patch.point_at(u, v)).length();
                assert!(e <= 1.5 * step, "at ({u}, {v}): {e}");
            }
            let c = (d.color_at(0.3, 0.6) - rec.patch.color_at(0.3, 0.6)).abs();
            assert!(c.max_element() <= 0.5 / 255.0 + 1e-12);
        }
    }

    #[test]
    fn tiles_cover_the_run_in_order_within_the_12_bit_box() {
        // A 640 × 640 px mesh: its sub-patches span far more than one 12-bit box.
        let m = ogm_mesh::samples::curved(10, 10, 640.0);
        let (patches, _) = split_patches(&m, &SplitOptions::default());
        let (lo, hi) = decode_box(&patches);
        assert!((hi - lo).max_element() > TILE_SPAN);
        let run = 3..patches.len() - 2;
        let t = tiles(&patches, run.clone());
        assert!(t.len() > 1);
        assert_eq!(t.first().map(|r| r.start), Some(run.start));
        assert_eq!(t.last().map(|r| r.end), Some(run.end));
        for (a, b) in t.iter().zip(t.iter().skip(1)) {
            assert_eq!(a.end, b.start, "consecutive, in paint order");
        }
        // Every tile decodes on its own (its first record unflagged), and a corner that two
        // tiles share decodes to the same point in both: one lattice of MAX_COORD_STEP.
        let mut decoded_at: Vec<(DVec2, DVec2)> = Vec::new();
        for r in &t {
            let (lo, hi) = decode_box(&patches[r.clone()]);
            assert!((hi - lo).max_element() <= TILE_SPAN, "{r:?}");
            assert_eq!(coordinate_bits((hi - lo).max_element()), 12);
            let (data, bounds, bits) = vertex_stream(&patches[r.clone()], 7);
            assert_eq!(bits, 12);
            assert_eq!(data[0], 0, "a tile starts unflagged");
            assert_eq!(bounds.1 - bounds.0, DVec2::splat(TILE_SPAN));
            let recs = records(&patches[r.clone()]);
            for (d, rec) in decode(&data, bounds, bits, 7).iter().zip(&recs) {
                for (a, b) in [(0, 0), (0, 3), (3, 0), (3, 3)] {
                    decoded_at.push((rec.patch.points[a][b], d.points[a][b]));
                }
            }
            // Each tile is as long as it can be: one more patch would not fit.
            if r.end < run.end {
                let (lo, hi) = decode_box(&patches[r.start..r.end + 1]);
                assert!((hi - lo).max_element() > TILE_SPAN);
            }
        }
        let mut shared = 0;
        for (i, (p, d)) in decoded_at.iter().enumerate() {
            for (q, e) in &decoded_at[i + 1..] {
                if (*p - *q).length() < 1e-9 {
                    assert_eq!(d, e, "a shared corner at {p} decodes alike");
                    shared += 1;
                }
            }
        }
        assert!(shared > 100, "{shared} shared corners");
        // Split finely (many sub-patches a tile), the PDF takes the tiles: smaller than one
        // 16-bit shading per run.
        let art = Artwork {
            width: 640,
            height: 640,
            meshes: vec![m],
        };
        let fine = SplitOptions {
            tolerance: 0.1 / 255.0,
            ..SplitOptions::default()
        };
        let (pdf, _) = to_pdf(&art, &fine);
        let text = String::from_utf8_lossy(&pdf);
        assert!(text.matches("/BitsPerCoordinate 12").count() > 1);
        assert!(!text.contains("/BitsPerCoordinate 16"));
        // Coarsely split (few sub-patches), one 16-bit shading per run costs less.
        let coarse = SplitOptions {
            tolerance: 64.0 / 255.0,
            ..SplitOptions::default()
        };
        let (pdf, _) = to_pdf(&art, &coarse);
        let text = String::from_utf8_lossy(&pdf);
        assert!(!text.contains("/BitsPerCoordinate 12"));
        assert_eq!(
            text.matches("/BitsPerCoordinate 16").count(),
            shading_runs(&split_patches(&art.meshes[0], &coarse).0).len()
        );
    }
}
