//! The native format `*.ogm.json`: a versioned, lossless JSON form of an [`Artwork`]
//! (`docs/format.md` documents it field by field).
//!
//! Reading is strict: an unknown format or version, a missing or unknown field, a wrong
//! array length, an out-of-range number, or a grid whose point count does not match gives
//! an [`IoError::Invalid`] naming the field (a number too large for `f64`, such as
//! `1e999`, is already refused by the JSON parser: [`IoError::Json`]). Writing uses the shortest decimal
//! form that reads back to the same `f64`, so a write/read round trip is exact.

use std::path::Path;

use glam::{DVec2, DVec3};
use ogm_mesh::{Artwork, ControlPoint, GradientMesh};
use serde_json::{Map, Value};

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

/// Writes an `*.ogm.json` file, atomically. A mesh holding a non-finite number is refused
/// (JSON cannot hold it).
pub fn write_json(path: impl AsRef<Path>, art: &Artwork) -> Result<(), IoError> {
    let path = path.as_ref();
    if let Some(k) = art.meshes.iter().position(|m| !m.is_finite()) {
        return Err(IoError::invalid(
            format!("meshes[{k}]"),
            "holds a NaN or infinite number",
        ));
    }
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
            s.push_str(&point_json(q).to_string());
        }
        s.push_str("]}");
    }
    s.push_str("]}\n");
    s
}

fn point_json(q: &ControlPoint) -> Value {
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
    Value::Object(m)
}

/// Parses a document from JSON text.
pub fn from_json_str(text: &str) -> Result<Artwork, IoError> {
    let root: Value = serde_json::from_str(text).map_err(|e| IoError::Json(e.to_string()))?;
    let top = object(&root, "(document)")?;
    only_fields(top, "", &["format", "version", "width", "height", "meshes"])?;
    let format = field(top, "", "format")?;
    if format.as_str() != Some(FORMAT_NAME) {
        return Err(IoError::invalid(
            "format",
            format!("expected \"{FORMAT_NAME}\", found {format}"),
        ));
    }
    let version = uint(field(top, "", "version")?, "version", u64::MAX)?;
    if version != FORMAT_VERSION {
        return Err(IoError::invalid(
            "version",
            format!(
                "version {version} is not supported (this build reads version {FORMAT_VERSION})"
            ),
        ));
    }
    let width = positive(field(top, "", "width")?, "width", MAX_CANVAS)? as u32;
    let height = positive(field(top, "", "height")?, "height", MAX_CANVAS)? as u32;
    let list = field(top, "", "meshes")?
        .as_array()
        .ok_or_else(|| IoError::invalid("meshes", "expected an array"))?;
    let meshes = list
        .iter()
        .enumerate()
        .map(|(k, m)| mesh(m, &format!("meshes[{k}]")))
        .collect::<Result<_, _>>()?;
    Ok(Artwork {
        width,
        height,
        meshes,
    })
}

fn mesh(v: &Value, path: &str) -> Result<GradientMesh, IoError> {
    let obj = object(v, path)?;
    only_fields(obj, path, &["cols", "rows", "points"])?;
    let cols = positive(field(obj, path, "cols")?, &format!("{path}.cols"), MAX_GRID)? as usize;
    let rows = positive(field(obj, path, "rows")?, &format!("{path}.rows"), MAX_GRID)? as usize;
    let ppath = format!("{path}.points");
    let pts = field(obj, path, "points")?
        .as_array()
        .ok_or_else(|| IoError::invalid(&ppath, "expected an array"))?;
    let want = (cols + 1) * (rows + 1);
    if pts.len() != want {
        return Err(IoError::invalid(
            &ppath,
            format!(
                "a {cols}x{rows} mesh has {want} points, found {}",
                pts.len()
            ),
        ));
    }
    let points = pts
        .iter()
        .enumerate()
        .map(|(i, p)| point(p, &format!("{ppath}[{i}]")))
        .collect::<Result<_, _>>()?;
    GradientMesh::try_new(cols, rows, points).map_err(|e| IoError::invalid(path, e.to_string()))
}

fn point(v: &Value, path: &str) -> Result<ControlPoint, IoError> {
    let obj = object(v, path)?;
    only_fields(
        obj,
        path,
        &[
            "pos", "m_u", "m_v", "alpha_u", "alpha_v", "color", "c_u", "c_v", "m_uv", "c_uv",
        ],
    )?;
    let f = |name: &str| field(obj, path, name);
    let sub = |name: &str| format!("{path}.{name}");
    let opt2 = |name: &str| obj.get(name).map(|v| vec2(v, &sub(name))).transpose();
    let opt3 = |name: &str| obj.get(name).map(|v| vec3(v, &sub(name))).transpose();
    Ok(ControlPoint {
        pos: vec2(f("pos")?, &sub("pos"))?,
        m_u: vec2(f("m_u")?, &sub("m_u"))?,
        m_v: vec2(f("m_v")?, &sub("m_v"))?,
        alpha_u: number(f("alpha_u")?, &sub("alpha_u"))?,
        alpha_v: number(f("alpha_v")?, &sub("alpha_v"))?,
        color: vec3(f("color")?, &sub("color"))?,
        c_u: vec3(f("c_u")?, &sub("c_u"))?,
        c_v: vec3(f("c_v")?, &sub("c_v"))?,
        m_uv: opt2("m_uv")?.unwrap_or(DVec2::ZERO),
        c_uv: opt3("c_uv")?.unwrap_or(DVec3::ZERO),
    })
}

fn object<'a>(v: &'a Value, path: &str) -> Result<&'a Map<String, Value>, IoError> {
    v.as_object()
        .ok_or_else(|| IoError::invalid(path, format!("expected an object, found {}", kind(v))))
}

fn field<'a>(obj: &'a Map<String, Value>, path: &str, name: &str) -> Result<&'a Value, IoError> {
    obj.get(name)
        .ok_or_else(|| IoError::invalid(join(path, name), "missing"))
}

fn only_fields(obj: &Map<String, Value>, path: &str, known: &[&str]) -> Result<(), IoError> {
    match obj.keys().find(|k| !known.contains(&k.as_str())) {
        Some(k) => Err(IoError::invalid(join(path, k), "unknown field")),
        None => Ok(()),
    }
}

fn join(path: &str, name: &str) -> String {
    if path.is_empty() {
        name.to_string()
    } else {
        format!("{path}.{name}")
    }
}

fn number(v: &Value, path: &str) -> Result<f64, IoError> {
    match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        Some(_) => Err(IoError::invalid(path, "not a finite number")),
        None => Err(IoError::invalid(
            path,
            format!("expected a number, found {}", kind(v)),
        )),
    }
}

fn uint(v: &Value, path: &str, max: u64) -> Result<u64, IoError> {
    match v.as_u64() {
        Some(n) if n <= max => Ok(n),
        Some(n) => Err(IoError::invalid(
            path,
            format!("{n} is larger than the {max} accepted"),
        )),
        None => Err(IoError::invalid(
            path,
            format!("expected a non-negative integer, found {v}"),
        )),
    }
}

fn positive(v: &Value, path: &str, max: u64) -> Result<u64, IoError> {
    match uint(v, path, max)? {
        0 => Err(IoError::invalid(path, "must be at least 1")),
        n => Ok(n),
    }
}

fn numbers<const N: usize>(v: &Value, path: &str) -> Result<[f64; N], IoError> {
    let a = v.as_array().ok_or_else(|| {
        IoError::invalid(
            path,
            format!("expected an array of {N} numbers, found {}", kind(v)),
        )
    })?;
    if a.len() != N {
        return Err(IoError::invalid(
            path,
            format!("expected {N} numbers, found {}", a.len()),
        ));
    }
    let mut out = [0.0; N];
    for (k, x) in a.iter().enumerate() {
        out[k] = number(x, &format!("{path}[{k}]"))?;
    }
    Ok(out)
}

fn vec2(v: &Value, path: &str) -> Result<DVec2, IoError> {
    numbers::<2>(v, path).map(DVec2::from_array)
}

fn vec3(v: &Value, path: &str) -> Result<DVec3, IoError> {
    numbers::<3>(v, path).map(DVec3::from_array)
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}
