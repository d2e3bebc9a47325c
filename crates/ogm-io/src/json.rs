//! The native format `*.ogm.json`: a versioned, lossless JSON form of an [`Artwork`]
//! (`docs/format.md` documents it field by field).
//!
//! Reading is strict and goes through `serde` derive with [`serde_path_to_error`]: a
//! missing or unknown field, a wrong type or a wrong array length is an [`IoError::Json`]
//! naming the field (`meshes[0].points[3].m_u: expected 2 numbers, found 3 at line 5
//! column 40`), as is text that is not JSON or a number too large for `f64` such as
//! `1e999`; an unknown format or version, an out-of-range size or a grid whose point count
//! does not match is an [`IoError::Invalid`] naming the field. Writing uses the shortest
//! decimal form that reads back to the same `f64`, so a write/read round trip is exact.

use std::marker::PhantomData;
use std::path::Path;

use glam::{DVec2, DVec3};
use ogm_mesh::{Artwork, ControlPoint, GradientMesh};
use serde::de::{self, DeserializeOwned, IgnoredAny, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};

use crate::atomic::write_bytes;
use crate::IoError;

/// The value of the `"format"` field.
pub const FORMAT_NAME: &str = "ogm";
/// The format version this crate reads and writes.
pub const FORMAT_VERSION: u64 = 1;
/// Largest accepted canvas side and mesh grid side (resource limits on readers).
const MAX_CANVAS: u64 = 1 << 20;
const MAX_GRID: u64 = 4096;
/// Largest accepted document, bytes.
const MAX_BYTES: u64 = 1 << 30;

/// Reads an `*.ogm.json` file.
pub fn read_json(path: impl AsRef<Path>) -> Result<Artwork, IoError> {
    from_json_str(&crate::atomic::read_text_limited(path.as_ref(), MAX_BYTES)?)
}

/// Writes an `*.ogm.json` file, atomically. A mesh holding a non-finite or absurd number
/// is refused ([`validate`](crate::validate); JSON cannot hold NaN).
pub fn write_json(path: impl AsRef<Path>, art: &Artwork) -> Result<(), IoError> {
    let path = path.as_ref();
    crate::validate(art)?;
    let text = to_json_string(art);
    write_bytes(path, text.as_bytes())
}

/// The document as JSON text: a header, then one control point per line.
pub fn to_json_string(art: &Artwork) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "{{\"format\":\"{FORMAT_NAME}\",\"version\":{FORMAT_VERSION},\"width\":{},\"height\":{},\"meshes\":[",
        art.width, art.height
    ));
    for (k, mesh) in art.meshes.iter().enumerate() {
        if k > 0 {
            s.push(',');
        }
        s.push_str(&format!(
            "\n{{\"cols\":{},\"rows\":{},\"points\":[",
            mesh.cols(),
            mesh.rows()
        ));
        for (i, q) in mesh.points().iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            s.push('\n');
            s.push_str(&point_json(q));
        }
        s.push_str("]}");
    }
    s.push_str("]}\n");
    s
}

/// One control point as written: the fields in this order, twists only when non-zero.
#[derive(Serialize)]
struct PointOut {
    pos: [f64; 2],
    m_u: [f64; 2],
    m_v: [f64; 2],
    alpha_u: f64,
    alpha_v: f64,
    color: [f64; 3],
    c_u: [f64; 3],
    c_v: [f64; 3],
    #[serde(skip_serializing_if = "Option::is_none")]
    m_uv: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    c_uv: Option<[f64; 3]>,
}

/// One point as one line of JSON.
fn point_json(q: &ControlPoint) -> String {
    let twisted = q.m_uv != DVec2::ZERO || q.c_uv != DVec3::ZERO;
    let p = PointOut {
        pos: q.pos.to_array(),
        m_u: q.m_u.to_array(),
        m_v: q.m_v.to_array(),
        alpha_u: q.alpha_u,
        alpha_v: q.alpha_v,
        color: q.color.to_array(),
        c_u: q.c_u.to_array(),
        c_v: q.c_v.to_array(),
        m_uv: twisted.then(|| q.m_uv.to_array()),
        c_uv: twisted.then(|| q.c_uv.to_array()),
    };
    serde_json::to_string(&p).expect("a struct of numbers always serializes")
}

/// Parses `text` as one JSON value of type `T` (nothing may follow it); errors carry the
/// path of the field they happened in.
pub(crate) fn parse_json<T: DeserializeOwned>(text: &str) -> Result<T, IoError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value =
        serde_path_to_error::deserialize(&mut de).map_err(|source| IoError::Json { source })?;
    de.end().map_err(|e| IoError::Json {
        source: serde_path_to_error::Error::new(serde_path_to_error::Track::new().path(), e),
    })?;
    Ok(value)
}

/// `T` read from a JSON object only: serde derive would also take an array of the fields
/// in order, which is not the format.
pub(crate) struct Object<T>(pub(crate) T);

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Object<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = Object<T>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an object")
            }
            fn visit_map<A: de::MapAccess<'de>>(self, map: A) -> Result<Object<T>, A::Error> {
                T::deserialize(de::value::MapAccessDeserializer::new(map)).map(Object)
            }
        }
        d.deserialize_map(V(PhantomData))
    }
}

/// The document as read (`docs/format.md`).
#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "an object")]
struct DocumentIn {
    format: String,
    version: Count,
    width: Count,
    height: Count,
    meshes: Vec<Object<MeshIn>>,
}

/// The document's format and version, read before the rest (other fields ignored).
#[derive(Deserialize)]
struct HeaderIn {
    #[serde(default)]
    format: Option<String>,
    #[serde(default)]
    version: Option<u64>,
}

/// One mesh as read.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "an object")]
struct MeshIn {
    cols: Count,
    rows: Count,
    points: Vec<Object<PointIn>>,
}

/// One control point as read; absent twists are zero.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "an object")]
struct PointIn {
    pos: Numbers<2>,
    m_u: Numbers<2>,
    m_v: Numbers<2>,
    alpha_u: Number,
    alpha_v: Number,
    color: Numbers<3>,
    c_u: Numbers<3>,
    c_v: Numbers<3>,
    #[serde(default)]
    m_uv: Numbers<2>,
    #[serde(default)]
    c_uv: Numbers<3>,
}

/// A non-negative JSON integer (a negative or fractional number is refused by name).
struct Count(u64);

impl<'de> Deserialize<'de> for Count {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Count;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a non-negative integer")
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Count, E> {
                Ok(Count(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Count, E> {
                u64::try_from(v)
                    .map(Count)
                    .map_err(|_| E::custom(format!("expected a non-negative integer, found {v}")))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Count, E> {
                Err(E::custom(format!(
                    "expected a non-negative integer, found {v:?}"
                )))
            }
        }
        d.deserialize_u64(V)
    }
}

/// A finite JSON number.
struct Number(f64);

impl<'de> Deserialize<'de> for Number {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let x = f64::deserialize(d)?;
        if x.is_finite() {
            Ok(Number(x))
        } else {
            Err(de::Error::custom("not a finite number"))
        }
    }
}

/// An array of exactly `N` finite numbers. The length is checked before the elements, so
/// `[null, 1, 2]` for a 2-vector reads "expected 2 numbers, found 3".
pub(crate) struct Numbers<const N: usize>(pub(crate) [f64; N]);

/// Any JSON value, remembered only as a number or the name of what it is.
enum Element {
    Number(f64),
    Other(&'static str),
}

impl<'de> Deserialize<'de> for Element {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Element;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("any JSON value")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Element, E> {
                Ok(Element::Number(v))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Element, E> {
                Ok(Element::Number(v as f64))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Element, E> {
                Ok(Element::Number(v as f64))
            }
            fn visit_unit<E: de::Error>(self) -> Result<Element, E> {
                Ok(Element::Other("null"))
            }
            fn visit_bool<E: de::Error>(self, _: bool) -> Result<Element, E> {
                Ok(Element::Other("a boolean"))
            }
            fn visit_str<E: de::Error>(self, _: &str) -> Result<Element, E> {
                Ok(Element::Other("a string"))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<Element, A::Error> {
                while a.next_element::<IgnoredAny>()?.is_some() {}
                Ok(Element::Other("an array"))
            }
            fn visit_map<A: de::MapAccess<'de>>(self, mut a: A) -> Result<Element, A::Error> {
                while a.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
                Ok(Element::Other("an object"))
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de, const N: usize> Deserialize<'de> for Numbers<N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<const N: usize>;
        impl<'de, const N: usize> Visitor<'de> for V<N> {
            type Value = Numbers<N>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(f, "an array of {N} numbers")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<Numbers<N>, A::Error> {
                let mut all = Vec::with_capacity(N);
                while let Some(e) = a.next_element::<Element>()? {
                    all.push(e);
                }
                if all.len() != N {
                    return Err(de::Error::custom(format!(
                        "expected {N} numbers, found {}",
                        all.len()
                    )));
                }
                let mut out = [0.0; N];
                for (k, e) in all.into_iter().enumerate() {
                    out[k] = match e {
                        Element::Number(x) if x.is_finite() => x,
                        Element::Number(_) => {
                            return Err(de::Error::custom(format!(
                                "element {k} is not a finite number"
                            )))
                        }
                        Element::Other(what) => {
                            return Err(de::Error::custom(format!(
                                "element {k} is {what}, not a number"
                            )))
                        }
                    };
                }
                Ok(Numbers(out))
            }
        }
        d.deserialize_seq(V::<N>)
    }
}

impl<const N: usize> Default for Numbers<N> {
    fn default() -> Self {
        Numbers([0.0; N])
    }
}

/// Parses a document from JSON text.
pub fn from_json_str(text: &str) -> Result<Artwork, IoError> {
    // A byte-order mark, as some Windows editors save UTF-8 text, is no part of the JSON.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    // Format and version first: a file of another format or version is named as such,
    // not by the first field this version misses.
    if let Ok(Object(head)) = parse_json::<Object<HeaderIn>>(text) {
        if let Some(f) = head.format.filter(|f| f != FORMAT_NAME) {
            return Err(IoError::invalid(
                "format",
                format!("expected \"{FORMAT_NAME}\", found {f:?}"),
            ));
        }
        if let Some(v) = head.version.filter(|v| *v != FORMAT_VERSION) {
            return Err(IoError::invalid(
                "version",
                format!("version {v} is not supported (this build reads version {FORMAT_VERSION})"),
            ));
        }
    }
    let Object::<DocumentIn>(doc) = parse_json(text)?;
    if doc.format != FORMAT_NAME {
        return Err(IoError::invalid(
            "format",
            format!("expected \"{FORMAT_NAME}\", found {:?}", doc.format),
        ));
    }
    if doc.version.0 != FORMAT_VERSION {
        return Err(IoError::invalid(
            "version",
            format!(
                "version {} is not supported (this build reads version {FORMAT_VERSION})",
                doc.version.0
            ),
        ));
    }
    let width = size(doc.width, "width", MAX_CANVAS)? as u32;
    let height = size(doc.height, "height", MAX_CANVAS)? as u32;
    let meshes = doc
        .meshes
        .into_iter()
        .enumerate()
        .map(|(k, m)| mesh(m.0, &format!("meshes[{k}]")))
        .collect::<Result<_, _>>()?;
    Ok(Artwork {
        width,
        height,
        meshes,
    })
}

/// A size in `1..=max`.
fn size(n: Count, path: &str, max: u64) -> Result<u64, IoError> {
    match n.0 {
        0 => Err(IoError::invalid(path, "must be at least 1")),
        n if n > max => Err(IoError::invalid(
            path,
            format!("{n} is larger than the {max} accepted"),
        )),
        n => Ok(n),
    }
}

/// Checks a mesh's grid against its point count and builds it.
fn mesh(m: MeshIn, path: &str) -> Result<GradientMesh, IoError> {
    let cols = size(m.cols, &format!("{path}.cols"), MAX_GRID)? as usize;
    let rows = size(m.rows, &format!("{path}.rows"), MAX_GRID)? as usize;
    let want = (cols + 1) * (rows + 1);
    if m.points.len() != want {
        return Err(IoError::invalid(
            format!("{path}.points"),
            format!(
                "a {cols}x{rows} mesh has {want} points, found {}",
                m.points.len()
            ),
        ));
    }
    let points = m.points.into_iter().map(|p| point(p.0)).collect();
    GradientMesh::try_new(cols, rows, points).map_err(|source| IoError::Mesh {
        context: path.to_string(),
        source,
    })
}

fn point(p: PointIn) -> ControlPoint {
    ControlPoint {
        pos: DVec2::from_array(p.pos.0),
        m_u: DVec2::from_array(p.m_u.0),
        m_v: DVec2::from_array(p.m_v.0),
        alpha_u: p.alpha_u.0,
        alpha_v: p.alpha_v.0,
        color: DVec3::from_array(p.color.0),
        c_u: DVec3::from_array(p.c_u.0),
        c_v: DVec3::from_array(p.c_v.0),
        m_uv: DVec2::from_array(p.m_uv.0),
        c_uv: DVec3::from_array(p.c_uv.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::{Map, Value};

    /// The writer before serde derive: a `serde_json::Value` map per point.
    fn point_json_by_value(q: &ControlPoint) -> String {
        let v2 = |v: DVec2| Value::from(vec![v.x, v.y]);
        let v3 = |v: DVec3| Value::from(vec![v.x, v.y, v.z]);
        let mut m = Map::new();
        m.insert("pos".into(), v2(q.pos));
        m.insert("m_u".into(), v2(q.m_u));
        m.insert("m_v".into(), v2(q.m_v));
        m.insert("alpha_u".into(), Value::from(q.alpha_u));
        m.insert("alpha_v".into(), Value::from(q.alpha_v));
        m.insert("color".into(), v3(q.color));
        m.insert("c_u".into(), v3(q.c_u));
        m.insert("c_v".into(), v3(q.c_v));
        if q.m_uv != DVec2::ZERO || q.c_uv != DVec3::ZERO {
            m.insert("m_uv".into(), v2(q.m_uv));
            m.insert("c_uv".into(), v3(q.c_uv));
        }
        Value::Object(m).to_string()
    }

    #[test]
    fn points_are_written_as_the_value_writer_wrote_them() {
        let mut mesh = ogm_mesh::samples::curved(3, 2, 64.0);
        mesh.insert_u_line(1, 0.3).unwrap();
        let q = &mut mesh.points_mut()[0];
        q.pos = DVec2::new(1e-300, -123456.789e10);
        q.c_u = DVec3::new(1.0 / 3.0, 5e-324, -0.0);
        q.alpha_u = 1e21;
        let mut twisted = 0;
        for q in mesh.points() {
            twisted += usize::from(q.m_uv != DVec2::ZERO);
            assert_eq!(point_json(q), point_json_by_value(q));
        }
        assert!(twisted > 0, "the sample has twisted points");
    }
}
