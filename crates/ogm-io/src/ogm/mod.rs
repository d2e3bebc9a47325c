//! The compact binary native format `*.ogm`: quantised ([`Quantization`]), predicted
//! (`predict`), and entropy-coded — version 2 by an adaptive binary range coder (`range`),
//! version 1 (still read) as zigzag varints deflated in a zlib stream (`codec`); the byte
//! layout is in `docs/format.md` and in [`to_ogm`].

mod bound;
mod codec;
mod judge;
mod predict;
mod quantize;
mod range;

use std::path::Path;

use glam::{DVec2, DVec3};
use ogm_mesh::{Artwork, ControlPoint, GradientMesh};

pub use self::bound::{coarsest_within, Chosen, LossBound, MAX_REFINE};
pub use self::judge::mean_level_difference;
use self::predict::{Shape, PLANES, PLANES_TWIST};
use self::quantize::{dequantize, quantize};
pub use self::quantize::{Quantization, MAX_EXPONENT, MIN_EXPONENT};
use crate::IoError;

/// The first four bytes of every `.ogm` file: `89 4F 47 4D` (`\x89OGM`; the high first byte
/// keeps text tools from taking it for text, as in PNG).
pub const OGM_MAGIC: [u8; 4] = [0x89, b'O', b'G', b'M'];

/// The binary format version this build writes (it reads 1 and 2).
pub const OGM_VERSION: u16 = 2;

/// Bytes of the fixed header, before the mesh table.
pub(crate) const HEADER_BYTES: usize = 34;
/// Bytes of one mesh-table entry.
pub(crate) const MESH_ENTRY_BYTES: usize = 5;
/// Largest canvas side (as in `*.ogm.json`).
const MAX_CANVAS: u32 = 1 << 20;
/// Largest `cols` or `rows` of a mesh (as in `*.ogm.json`).
const MAX_GRID: u16 = 4096;
/// Most meshes in a file.
pub const MAX_OGM_MESHES: u32 = 1 << 16;
/// Most control points over all meshes of a file read: 2²³ (about 1.7 GB as the model; a
/// `*.ogm.json` under its 1 GiB limit holds fewer).
pub const MAX_OGM_POINTS: u64 = 1 << 23;
/// Largest `.ogm` file read, and largest decompressed payload: 1 GiB.
pub const MAX_OGM_BYTES: u64 = 1 << 30;
/// Largest ratio of decompressed to compressed payload bytes a file may state: DEFLATE
/// cannot expand more than about 1032:1, so a larger claim is refused before inflating.
const MAX_RATIO: u64 = 1032;

/// The range coder's model of each plane (`predict`'s plane order): planes of one kind —
/// the two coordinates of a position or tangent, the three channels of a colour or colour
/// derivative — share their adaptive probabilities (version 2).
const PLANE_MODELS: [usize; PLANES_TWIST] = [
    0, 0, 1, 1, 1, 1, 2, 2, 3, 3, 3, 4, 4, 4, 4, 4, 4, 5, 5, 6, 6, 6,
];

/// Mesh-table flag: the mesh stores twists (`m_uv`, `c_uv`).
const FLAG_TWISTS: u8 = 1;

/// `art` encoded as an `.ogm` file with the steps `q`.
///
/// Layout (all integers little-endian; `docs/format.md` has the full table):
///
/// ```text
/// 0   4  magic 89 4F 47 4D          22  4  mesh count n (u32)
/// 4   2  version (u16) = 2           26  4  numbers coded (u32; v1: bytes after inflating)
/// 6   4  width  (u32)               30  4  payload bytes in the file (u32)
/// 10  4  height (u32)               34  5n mesh table: cols u16, rows u16, flags u8
/// 14  7  step exponents (i8 × 7)    34+5n  payload, to the end
/// 21  1  reserved = 0
/// ```
///
/// The version-2 payload is the range-coded residual planes of every mesh in order
/// (`range` module: binarised, adaptive probabilities per plane), followed by the CRC-32
/// (ISO 3309, as in gzip and PNG) of the coded bytes, 4 bytes.
///
/// The inflated payload holds, mesh after mesh, the residual planes of `predict` (17, or 22
/// with twists), each a value per point in row-major order, every value a zigzag LEB128
/// varint: `z = 2r` for `r ≥ 0`, `z = −2r − 1` for `r < 0`, 7 bits a byte, low first.
///
/// # Errors
/// What [`crate::validate`] refuses; [`IoError::Invalid`] for a canvas, grid or mesh count
/// beyond the format's limits.
pub fn to_ogm(art: &Artwork, q: &Quantization) -> Result<Vec<u8>, IoError> {
    crate::validate(art)?;
    for (name, v) in [("width", art.width), ("height", art.height)] {
        if v == 0 || v > MAX_CANVAS {
            return Err(IoError::invalid(
                name,
                format!("{v} is not within 1 … {MAX_CANVAS}"),
            ));
        }
    }
    if art.meshes.len() > MAX_OGM_MESHES as usize {
        return Err(IoError::invalid(
            "meshes",
            format!(
                "{} meshes are more than the {MAX_OGM_MESHES} accepted",
                art.meshes.len()
            ),
        ));
    }
    let mut table = Vec::with_capacity(art.meshes.len() * MESH_ENTRY_BYTES);
    let mut planes_all: Vec<Vec<i64>> = Vec::new();
    let mut kinds: Vec<usize> = Vec::new();
    for (k, m) in art.meshes.iter().enumerate() {
        let (cols, rows) = (grid(m.cols(), k, "cols")?, grid(m.rows(), k, "rows")?);
        let planes = planes_of(m, q);
        kinds.extend_from_slice(&PLANE_MODELS[..planes.len()]);
        table.extend_from_slice(&cols.to_le_bytes());
        table.extend_from_slice(&rows.to_le_bytes());
        table.push(if planes.len() == PLANES_TWIST {
            FLAG_TWISTS
        } else {
            0
        });
        let s = Shape {
            nu: m.cols() + 1,
            nv: m.rows() + 1,
        };
        let mut residuals = predict::residuals(&planes, s, q);
        decorrelate(&mut residuals, false);
        planes_all.extend(residuals);
    }
    let numbers: usize = planes_all.iter().map(Vec::len).sum();
    let mut packed = range::encode(&planes_all, &kinds);
    let mut crc = flate2::Crc::new();
    crc.update(&packed);
    packed.extend_from_slice(&crc.sum().to_le_bytes());
    let too_big = |what: &str| IoError::invalid("payload", format!("{what} exceeds 4 GiB"));
    let raw_len = u32::try_from(numbers).map_err(|_| too_big("the number count"))?;
    let packed_len = u32::try_from(packed.len()).map_err(|_| too_big("the packed payload"))?;
    let mut out = Vec::with_capacity(HEADER_BYTES + table.len() + packed.len());
    out.extend_from_slice(&OGM_MAGIC);
    out.extend_from_slice(&OGM_VERSION.to_le_bytes());
    out.extend_from_slice(&art.width.to_le_bytes());
    out.extend_from_slice(&art.height.to_le_bytes());
    out.extend(q.to_array().iter().map(|&e| e as u8));
    out.push(0);
    out.extend_from_slice(&(art.meshes.len() as u32).to_le_bytes());
    out.extend_from_slice(&raw_len.to_le_bytes());
    out.extend_from_slice(&packed_len.to_le_bytes());
    out.extend_from_slice(&table);
    out.extend_from_slice(&packed);
    Ok(out)
}

/// The first planes of each colour triple (colour, `c_u`, `c_v`, `c_uv`): in version 2
/// the green and blue residuals are stored as their differences from the red one
/// (`g − r`, `b − r`, wrapping), since a fitted mesh's colour errors are mostly in
/// lightness, shared by the three channels.
const COLOR_TRIPLES: [usize; 4] = [8, 11, 14, 19];

/// Replaces green and blue residuals by their differences from red (`back`: undoes it).
fn decorrelate(planes: &mut [Vec<i64>], back: bool) {
    for &k in &COLOR_TRIPLES {
        if k + 2 >= planes.len() {
            continue;
        }
        let (head, tail) = planes.split_at_mut(k + 1);
        let red = &head[k];
        for plane in &mut tail[..2] {
            for (v, &r) in plane.iter_mut().zip(red) {
                *v = if back {
                    v.wrapping_add(r)
                } else {
                    v.wrapping_sub(r)
                };
            }
        }
    }
}

/// A grid count as the table's `u16`, checked against the limit.
fn grid(n: usize, k: usize, name: &str) -> Result<u16, IoError> {
    match u16::try_from(n) {
        Ok(v) if (1..=MAX_GRID).contains(&v) => Ok(v),
        _ => Err(IoError::invalid(
            format!("meshes[{k}].{name}"),
            format!("{n} is not within 1 … {MAX_GRID}"),
        )),
    }
}

/// The quantised planes of a mesh, in the order of the `predict` table (twists only when
/// some twist is non-zero after quantisation).
fn planes_of(m: &GradientMesh, q: &Quantization) -> Vec<Vec<i64>> {
    let pts = m.points();
    let twists = pts.iter().any(|p| {
        p.m_uv.to_array().iter().any(|&x| quantize(x, q.twist) != 0)
            || p.c_uv
                .to_array()
                .iter()
                .any(|&x| quantize(x, q.color_twist) != 0)
    });
    let fields = field_table(q, twists);
    fields
        .iter()
        .map(|(get, e)| pts.iter().map(|p| quantize(get(p), *e)).collect())
        .collect()
}

/// A plane's getter and step exponent.
type Field = (fn(&ControlPoint) -> f64, i8);

/// Each plane's getter and step exponent, in file order.
fn field_table(q: &Quantization, twists: bool) -> Vec<Field> {
    let mut f: Vec<Field> = vec![
        (|p| p.pos.x, q.position),
        (|p| p.pos.y, q.position),
        (|p| p.m_u.x, q.tangent),
        (|p| p.m_u.y, q.tangent),
        (|p| p.m_v.x, q.tangent),
        (|p| p.m_v.y, q.tangent),
        (|p| p.alpha_u, q.alpha),
        (|p| p.alpha_v, q.alpha),
        (|p| p.color.x, q.color),
        (|p| p.color.y, q.color),
        (|p| p.color.z, q.color),
        (|p| p.c_u.x, q.color_derivative),
        (|p| p.c_u.y, q.color_derivative),
        (|p| p.c_u.z, q.color_derivative),
        (|p| p.c_v.x, q.color_derivative),
        (|p| p.c_v.y, q.color_derivative),
        (|p| p.c_v.z, q.color_derivative),
    ];
    if twists {
        f.extend_from_slice(&[
            (|p| p.m_uv.x, q.twist),
            (|p| p.m_uv.y, q.twist),
            (|p| p.c_uv.x, q.color_twist),
            (|p| p.c_uv.y, q.color_twist),
            (|p| p.c_uv.z, q.color_twist),
        ]);
    }
    f
}

/// Reads an `.ogm` file from memory.
///
/// Every size is checked before anything is allocated for it: the magic, the version, the
/// canvas (`1 … 2²⁰`), the step exponents, the mesh count (at most [`MAX_OGM_MESHES`] and
/// as many table entries as the file holds), every grid (`1 … 4096` patches a side; at most
/// [`MAX_OGM_POINTS`] points in all), the
/// payload sizes (the packed size must be the rest of the file; the inflated size at most
/// [`MAX_OGM_BYTES`], at most 1032 times the packed size, and between 1 and 10 bytes per
/// stored number); inflating stops at the stated size. The payload's Adler-32 checksum
/// must match, and the numbers decoded must pass [`crate::validate`].
///
/// # Errors
/// [`IoError::Invalid`] naming the part: `header`, `version`, `width`, `height`,
/// `quantization.*`, `meshes`, `meshes[k].cols`, `payload`, or a point's field.
pub fn from_ogm_bytes(bytes: &[u8]) -> Result<Artwork, IoError> {
    if bytes.is_empty() {
        return Err(IoError::invalid("header", "empty file, not an .ogm file"));
    }
    if bytes.len() < OGM_MAGIC.len() || bytes[..4] != OGM_MAGIC {
        let head: Vec<String> = bytes.iter().take(4).map(|b| format!("{b:02x}")).collect();
        return Err(IoError::invalid(
            "header",
            format!(
                "not an .ogm file (starts with [{}], not 89 4f 47 4d)",
                head.join(" ")
            ),
        ));
    }
    if bytes.len() < HEADER_BYTES {
        return Err(IoError::invalid(
            "header",
            format!(
                "truncated: {} bytes, the header alone is {HEADER_BYTES}",
                bytes.len()
            ),
        ));
    }
    let u16_at = |o: usize| u16::from_le_bytes([bytes[o], bytes[o + 1]]);
    let u32_at =
        |o: usize| u32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    let version = u16_at(4);
    if version != 1 && version != 2 {
        return Err(IoError::invalid(
            "version",
            format!("version {version} is not supported (this build reads versions 1 and 2)"),
        ));
    }
    let (width, height) = (u32_at(6), u32_at(10));
    for (name, v) in [("width", width), ("height", height)] {
        if v == 0 || v > MAX_CANVAS {
            return Err(IoError::invalid(
                name,
                format!("{v} is not within 1 … {MAX_CANVAS}"),
            ));
        }
    }
    let mut e = [0i8; 7];
    for (x, &b) in e.iter_mut().zip(&bytes[14..21]) {
        *x = b as i8;
    }
    let q = Quantization::from_array(e)?;
    if bytes[21] != 0 {
        return Err(IoError::invalid(
            "header",
            format!("reserved byte 21 is {}, not 0", bytes[21]),
        ));
    }
    let n = u32_at(22);
    let table_end = HEADER_BYTES as u64 + n as u64 * MESH_ENTRY_BYTES as u64;
    if n > MAX_OGM_MESHES {
        return Err(IoError::invalid(
            "meshes",
            format!("{n} meshes are more than the {MAX_OGM_MESHES} accepted"),
        ));
    }
    if table_end > bytes.len() as u64 {
        return Err(IoError::invalid(
            "meshes",
            format!(
                "truncated: {n} meshes need a {table_end}-byte header, the file has {} bytes",
                bytes.len()
            ),
        ));
    }
    let (raw_len, packed_len) = (u32_at(26) as u64, u32_at(30) as u64);
    let mut grids = Vec::with_capacity(n as usize);
    let mut numbers = 0u64;
    let mut points = 0u64;
    for k in 0..n as usize {
        let o = HEADER_BYTES + k * MESH_ENTRY_BYTES;
        let (cols, rows, flags) = (u16_at(o), u16_at(o + 2), bytes[o + 4]);
        for (name, v) in [("cols", cols), ("rows", rows)] {
            if v == 0 || v > MAX_GRID {
                return Err(IoError::invalid(
                    format!("meshes[{k}].{name}"),
                    format!("{v} is not within 1 … {MAX_GRID}"),
                ));
            }
        }
        if flags & !FLAG_TWISTS != 0 {
            return Err(IoError::invalid(
                format!("meshes[{k}].flags"),
                format!("unknown flags {flags:#04x}"),
            ));
        }
        let planes = if flags & FLAG_TWISTS != 0 {
            PLANES_TWIST
        } else {
            PLANES
        };
        let count = (cols as u64 + 1) * (rows as u64 + 1);
        points += count;
        if points > MAX_OGM_POINTS {
            return Err(IoError::invalid(
                format!("meshes[{k}]"),
                format!("more than the {MAX_OGM_POINTS} points accepted in a file"),
            ));
        }
        numbers += count * planes as u64;
        grids.push((cols as usize, rows as usize, planes));
    }
    let rest = bytes.len() as u64 - table_end;
    if packed_len != rest {
        return Err(IoError::invalid(
            "payload",
            format!("the header states {packed_len} packed bytes, the file holds {rest} (truncated or extended)"),
        ));
    }
    let mut payloads = if version == 1 {
        version_1_planes(
            &bytes[table_end as usize..],
            raw_len,
            packed_len,
            numbers,
            &grids,
        )?
    } else {
        if raw_len != numbers {
            return Err(IoError::invalid(
                "payload",
                format!("the header states {raw_len} numbers, the meshes have {numbers}"),
            ));
        }
        let payload = &bytes[table_end as usize..];
        if payload.len() < 4 {
            return Err(IoError::invalid("payload", "truncated: no checksum"));
        }
        let (coded, sum) = payload.split_at(payload.len() - 4);
        let mut crc = flate2::Crc::new();
        crc.update(coded);
        if crc.sum().to_le_bytes() != sum {
            return Err(IoError::invalid(
                "payload",
                "corrupt: the CRC-32 of the coded bytes does not match",
            ));
        }
        let counts: Vec<usize> = grids
            .iter()
            .flat_map(|&(cols, rows, planes)| std::iter::repeat_n((cols + 1) * (rows + 1), planes))
            .collect();
        let kinds: Vec<usize> = grids
            .iter()
            .flat_map(|&(_, _, planes)| PLANE_MODELS[..planes].iter().copied())
            .collect();
        range::decode(coded, &counts, &kinds)
            .ok_or_else(|| IoError::invalid("payload", "corrupt: the coded numbers run out"))?
    }
    .into_iter();
    let mut meshes = Vec::with_capacity(grids.len());
    for (k, &(cols, rows, planes)) in grids.iter().enumerate() {
        let s = Shape {
            nu: cols + 1,
            nv: rows + 1,
        };
        let count = s.nu * s.nv;
        let mut p: Vec<Vec<i64>> = payloads.by_ref().take(planes).collect();
        if version == 2 {
            decorrelate(&mut p, true);
        }
        predict::reconstruct(&mut p, s, &q);
        let fields = field_table(&q, planes == PLANES_TWIST);
        let mut points = vec![ControlPoint::default(); count];
        for (idx, pt) in points.iter_mut().enumerate() {
            let v = |f: usize| dequantize(p[f][idx], fields[f].1);
            pt.pos = DVec2::new(v(0), v(1));
            pt.m_u = DVec2::new(v(2), v(3));
            pt.m_v = DVec2::new(v(4), v(5));
            pt.alpha_u = v(6);
            pt.alpha_v = v(7);
            pt.color = DVec3::new(v(8), v(9), v(10));
            pt.c_u = DVec3::new(v(11), v(12), v(13));
            pt.c_v = DVec3::new(v(14), v(15), v(16));
            if planes == PLANES_TWIST {
                pt.m_uv = DVec2::new(v(17), v(18));
                pt.c_uv = DVec3::new(v(19), v(20), v(21));
            }
        }
        let mesh = GradientMesh::try_new(cols, rows, points).map_err(|source| IoError::Mesh {
            context: format!("meshes[{k}]"),
            source,
        })?;
        meshes.push(mesh);
    }
    let art = Artwork {
        width,
        height,
        meshes,
    };
    crate::validate(&art)?;
    Ok(art)
}

/// The residual planes of a version-1 payload (zigzag varints in a zlib stream), every size
/// checked first: the inflated size at most [`MAX_OGM_BYTES`], at most 1032 times the
/// packed size, and between 1 and 10 bytes per stored number.
fn version_1_planes(
    payload: &[u8],
    raw_len: u64,
    packed_len: u64,
    numbers: u64,
    grids: &[(usize, usize, usize)],
) -> Result<Vec<Vec<i64>>, IoError> {
    if raw_len > MAX_OGM_BYTES || raw_len > packed_len * MAX_RATIO + 64 {
        return Err(IoError::invalid(
            "payload",
            format!("{raw_len} inflated bytes from {packed_len} packed is beyond the limits"),
        ));
    }
    if raw_len < numbers || raw_len > numbers * codec::MAX_VARINT_BYTES as u64 {
        return Err(IoError::invalid(
            "payload",
            format!("{raw_len} bytes cannot hold the {numbers} numbers of the meshes"),
        ));
    }
    let raw = codec::inflate(payload, raw_len as usize)?;
    let mut cursor = codec::Cursor::new(&raw);
    let mut out = Vec::new();
    for (k, &(cols, rows, planes)) in grids.iter().enumerate() {
        let count = (cols + 1) * (rows + 1);
        for _ in 0..planes {
            let mut plane = Vec::with_capacity(count);
            for _ in 0..count {
                plane.push(cursor.varint().ok_or_else(|| {
                    IoError::invalid(
                        "payload",
                        format!("mesh {k}: a number is cut off or longer than 10 bytes"),
                    )
                })?);
            }
            out.push(plane);
        }
    }
    if !cursor.at_end() {
        return Err(IoError::invalid(
            "payload",
            format!("{} bytes left over after the last mesh", cursor.left()),
        ));
    }
    Ok(out)
}

/// Reads an `.ogm` file ([`from_ogm_bytes`]); a file over [`MAX_OGM_BYTES`] is refused
/// before it is read.
///
/// # Errors
/// [`IoError::Io`] if it cannot be read; what [`from_ogm_bytes`] refuses.
pub fn read_ogm(path: impl AsRef<Path>) -> Result<Artwork, IoError> {
    let path = path.as_ref();
    let io = |source| IoError::Io {
        path: path.to_path_buf(),
        source,
    };
    let len = std::fs::metadata(path).map_err(io)?.len();
    if len > MAX_OGM_BYTES {
        return Err(IoError::invalid(
            "(file)",
            format!("{len} bytes is more than the {MAX_OGM_BYTES} accepted"),
        ));
    }
    from_ogm_bytes(&std::fs::read(path).map_err(io)?)
}

/// Writes `art` as an `.ogm` file with the steps `q`, atomically.
///
/// # Errors
/// What [`to_ogm`] refuses; [`IoError::Io`] if the file cannot be written.
pub fn write_ogm(path: impl AsRef<Path>, art: &Artwork, q: &Quantization) -> Result<(), IoError> {
    crate::atomic::write_bytes(path.as_ref(), &to_ogm(art, q)?)
}

/// Whether `path` names the binary form: its name ends in `.ogm` (any case).
pub fn is_ogm_path(path: &Path) -> bool {
    path.to_string_lossy()
        .to_ascii_lowercase()
        .ends_with(".ogm")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `art` as a version-1 file (varints deflated), as the previous build wrote it.
    fn to_ogm_v1(art: &Artwork, q: &Quantization) -> Vec<u8> {
        let v2 = to_ogm(art, q).expect("encodes");
        let table_end = HEADER_BYTES + art.meshes.len() * MESH_ENTRY_BYTES;
        let mut raw = Vec::new();
        for m in &art.meshes {
            let s = Shape {
                nu: m.cols() + 1,
                nv: m.rows() + 1,
            };
            for plane in predict::residuals(&planes_of(m, q), s, q) {
                for r in plane {
                    codec::put_varint(&mut raw, r);
                }
            }
        }
        let packed = codec::deflate(&raw);
        let mut out = v2[..table_end].to_vec();
        out[4..6].copy_from_slice(&1u16.to_le_bytes());
        out[26..30].copy_from_slice(&(raw.len() as u32).to_le_bytes());
        out[30..34].copy_from_slice(&(packed.len() as u32).to_le_bytes());
        out.extend_from_slice(&packed);
        out
    }

    #[test]
    fn version_1_files_still_read_and_version_2_is_smaller() {
        let art = Artwork::single(64, 48, ogm_mesh::samples::curved(3, 3, 60.0));
        let q = Quantization::DEFAULT;
        let v1 = to_ogm_v1(&art, &q);
        let v2 = to_ogm(&art, &q).expect("encodes");
        assert_eq!(u16::from_le_bytes([v2[4], v2[5]]), 2);
        let a = from_ogm_bytes(&v1).expect("version 1 reads");
        let b = from_ogm_bytes(&v2).expect("version 2 reads");
        assert_eq!(a, b, "both versions hold the same numbers");
        assert!(
            v2.len() < v1.len(),
            "v2 {} bytes, v1 {}",
            v2.len(),
            v1.len()
        );
    }
}
