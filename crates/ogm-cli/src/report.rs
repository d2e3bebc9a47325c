//! `ogm vectorize … --report OUT.html`: one self-contained HTML file (every image inlined
//! as a PNG data URI, every drawing inline SVG, no script, no external resource) that shows
//! a vectorization: the input and the reconstruction side by side with the mesh drawn over
//! both (mesh lines as the exact cubic edges, control points, tangent handles), the error
//! heat map with its scale, the metrics table (`docs/metrics.md`, on the objects and on
//! them eroded by 2 px), the objects' grids and fits, the energy per LM iteration as a
//! small plot, the warnings, and the settings to reproduce the run.

use std::fmt::Write as _;

use ogm_mesh::metrics::{compare, Metrics};
use ogm_mesh::pipeline::Vectorization;
use ogm_mesh::GradientMesh;
use ogm_raster::{Image, Mask};

use crate::vectorize::Trace;
use crate::CliError;

/// What the report shows.
pub(crate) struct Input<'a> {
    /// The image's name (its file stem).
    pub(crate) name: &'a str,
    /// The source image.
    pub(crate) image: &'a Image,
    /// The reconstruction at scale 1, 8-bit straight-alpha RGBA.
    pub(crate) rgba: &'a [u8],
    /// The pipeline's result.
    pub(crate) result: &'a Vectorization,
    /// The error on the objects.
    pub(crate) metrics: &'a Metrics,
    /// The energy per LM iteration, per object.
    pub(crate) trace: &'a Trace,
    /// The warnings, as printed.
    pub(crate) warnings: &'a [String],
    /// The command line.
    pub(crate) command: &'a str,
    /// The options the pipeline ran with.
    pub(crate) options: &'a ogm_mesh::VectorizeOptions,
    /// The region options of a photo cut into regions.
    pub(crate) regions: Option<&'a ogm_mesh::init::RegionOptions>,
    /// Wall time so far, seconds.
    pub(crate) seconds: f64,
}

/// The heat map's colour scale: dark blue, purple, orange, pale yellow (a perceptually
/// ordered ramp in the manner of "inferno").
const RAMP: [[f32; 3]; 5] = [
    [0.0, 0.0, 0.02],
    [0.34, 0.06, 0.43],
    [0.73, 0.21, 0.33],
    [0.98, 0.55, 0.04],
    [0.99, 1.0, 0.64],
];

fn ramp(t: f32) -> [f32; 3] {
    let t = t.clamp(0.0, 1.0) * (RAMP.len() - 1) as f32;
    let k = (t.floor() as usize).min(RAMP.len() - 2);
    let f = t - k as f32;
    [0, 1, 2].map(|c| RAMP[k][c] * (1.0 - f) + RAMP[k + 1][c] * f)
}

/// Standard base64 (RFC 4648, with padding).
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

fn png_uri(w: usize, h: usize, channels: usize, data: &[u8]) -> Result<String, CliError> {
    let png = ogm_raster::encode_png_u8(w, h, channels, data)?;
    Ok(format!("data:image/png;base64,{}", base64(&png)))
}

/// Escapes text for HTML.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The per-pixel error `sqrt(Δr² + Δg² + Δb²)` in 8-bit levels (the summand of E_px),
/// the render composited over black; `None` outside `coverage`.
fn pixel_errors(image: &Image, rgba: &[u8], coverage: Option<&Mask>) -> Vec<Option<f32>> {
    let src = image.to_rgb().to_u8();
    let n = image.width() * image.height();
    (0..n)
        .map(|k| {
            if coverage.is_some_and(|m| !m.data()[k]) {
                return None;
            }
            let a = f32::from(rgba[4 * k + 3]) / 255.0;
            let d2: f32 = (0..3)
                .map(|c| {
                    let r = (f32::from(rgba[4 * k + c]) * a).round();
                    let d = f32::from(src[3 * k + c]) - r;
                    d * d
                })
                .sum();
            Some(d2.sqrt())
        })
        .collect()
}

/// A round scale top for the heat map: the 99th percentile of the errors, rounded up to
/// 1, 2 or 5 times a power of ten (at least 1 level), so that a few outliers do not wash
/// the map out (they show at the top colour).
fn scale_top(errors: &[Option<f32>]) -> f32 {
    let mut v: Vec<f32> = errors.iter().flatten().copied().collect();
    if v.is_empty() {
        return 1.0;
    }
    v.sort_by(f32::total_cmp);
    let p = v[((v.len() - 1) as f64 * 0.99) as usize].max(1.0);
    let mag = 10f32.powf(p.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|&t| t >= p)
        .unwrap_or(10.0 * mag)
}

fn heat_map(errors: &[Option<f32>], top: f32) -> Vec<u8> {
    errors
        .iter()
        .flat_map(|e| match e {
            Some(e) => {
                let c = ramp(e / top);
                [c[0], c[1], c[2]].map(|v| (v * 255.0).round() as u8)
            }
            None => [128, 128, 128],
        })
        .collect()
}

/// Longest side of the report's pictures, pixels.
const MAX_SIDE: usize = 1600;

/// How [`shrink`] pools a block.
#[derive(Clone, Copy)]
enum Pool {
    /// The mean of each channel.
    Mean,
    /// The block's pixel of the largest sum of channels (for the heat map: hot spots stay
    /// visible, and every colour stays one of the scale's).
    Max,
}

/// `data` (`w × h`, `channels` bytes a pixel) shrunk by `k` in each direction, each output
/// pixel pooled from a `k × k` block (cut at the borders); `k = 1` is a copy.
fn shrink(data: &[u8], w: usize, h: usize, channels: usize, k: usize, pool: Pool) -> Vec<u8> {
    if k == 1 {
        return data.to_vec();
    }
    let (sw, sh) = (w.div_ceil(k), h.div_ceil(k));
    let mut out = Vec::with_capacity(sw * sh * channels);
    for by in 0..sh {
        for bx in 0..sw {
            let px = |x: usize, y: usize| &data[(y * w + x) * channels..(y * w + x + 1) * channels];
            let block = (by * k..((by + 1) * k).min(h))
                .flat_map(|y| (bx * k..((bx + 1) * k).min(w)).map(move |x| (x, y)));
            match pool {
                Pool::Mean => {
                    let (mut sum, mut n) = (vec![0u32; channels], 0u32);
                    for (x, y) in block {
                        for (s, &v) in sum.iter_mut().zip(px(x, y)) {
                            *s += u32::from(v);
                        }
                        n += 1;
                    }
                    out.extend(sum.iter().map(|&s| ((s + n / 2) / n) as u8));
                }
                Pool::Max => {
                    let best = block
                        .max_by_key(|&(x, y)| px(x, y).iter().map(|&v| u32::from(v)).sum::<u32>())
                        .expect("blocks are not empty");
                    out.extend_from_slice(px(best.0, best.1));
                }
            }
        }
    }
    out
}

/// The mesh as SVG: edges as the exact cubic Béziers of the Ferguson patches (a Hermite
/// edge with end tangents `m0`, `m1` is the Bézier `p0, p0 + m0/3, p1 − m1/3, p1`),
/// tangent handles (the Bézier handles at each point, both sides, with the α convention)
/// and control points.
fn mesh_svg(meshes: &[GradientMesh], w: u32, h: u32) -> String {
    let colors = ["#ffe619", "#19e6ff", "#ff33e6", "#33ff4d"];
    let mut s = format!(
        "<svg class=\"over\" viewBox=\"0 0 {w} {h}\" xmlns=\"http://www.w3.org/2000/svg\">"
    );
    let f = |v: f64| format!("{v:.2}");
    for (k, m) in meshes.iter().enumerate() {
        let mut edges = String::new();
        let mut handles = String::new();
        let mut dots = String::new();
        for j in 0..=m.rows() {
            for i in 0..=m.cols() {
                let q = m.point(i, j);
                if i < m.cols() {
                    let r = m.point(i + 1, j);
                    let (b1, b2) = (q.pos + q.m_u / 3.0, r.pos - r.m_u * r.alpha_u / 3.0);
                    let _ = write!(
                        edges,
                        "M{} {}C{} {} {} {} {} {}",
                        f(q.pos.x),
                        f(q.pos.y),
                        f(b1.x),
                        f(b1.y),
                        f(b2.x),
                        f(b2.y),
                        f(r.pos.x),
                        f(r.pos.y)
                    );
                }
                if j < m.rows() {
                    let r = m.point(i, j + 1);
                    let (b1, b2) = (q.pos + q.m_v / 3.0, r.pos - r.m_v * r.alpha_v / 3.0);
                    let _ = write!(
                        edges,
                        "M{} {}C{} {} {} {} {} {}",
                        f(q.pos.x),
                        f(q.pos.y),
                        f(b1.x),
                        f(b1.y),
                        f(b2.x),
                        f(b2.y),
                        f(r.pos.x),
                        f(r.pos.y)
                    );
                }
                // Handles: towards +u/+v where there is a patch, −u/−v likewise.
                let mut handle = |d: ogm_mesh::geom::glam::DVec2| {
                    let e = q.pos + d / 3.0;
                    let _ = write!(
                        handles,
                        "M{} {}L{} {}",
                        f(q.pos.x),
                        f(q.pos.y),
                        f(e.x),
                        f(e.y)
                    );
                };
                if i < m.cols() {
                    handle(q.m_u);
                }
                if i > 0 {
                    handle(-q.m_u * q.alpha_u);
                }
                if j < m.rows() {
                    handle(q.m_v);
                }
                if j > 0 {
                    handle(-q.m_v * q.alpha_v);
                }
                let _ = write!(dots, "M{} {}h0", f(q.pos.x), f(q.pos.y));
            }
        }
        let c = colors[k % colors.len()];
        let _ = write!(
            s,
            "<path class=\"handles\" d=\"{handles}\"/><path class=\"edges\" stroke=\"{c}\" d=\"{edges}\"/><path class=\"dots\" d=\"{dots}\"/>"
        );
    }
    s.push_str("</svg>");
    s
}

/// The energy per LM iteration as an SVG plot: log10 of the energy against the iteration
/// counted over the whole fit, one line per object, each pyramid level its own piece
/// (energies of different levels are not comparable), level changes marked.
fn energy_svg(trace: &Trace) -> String {
    let (w, h, left, bottom) = (560.0, 220.0, 56.0, 28.0);
    let points: Vec<(usize, f64)> = trace
        .iter()
        .flat_map(|t| t.iter().enumerate().map(|(n, &(_, _, e, _))| (n, e)))
        .filter(|(_, e)| e.is_finite() && *e > 0.0)
        .collect();
    if points.is_empty() {
        return "<p>No LM iteration ran.</p>".to_string();
    }
    let n_max = points.iter().map(|p| p.0).max().unwrap_or(0).max(1) as f64;
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| {
            (a.0.min(p.1.log10()), a.1.max(p.1.log10()))
        });
    let (lo, hi) = (lo.floor(), hi.ceil().max(lo.floor() + 1.0));
    let x = |n: usize| left + (w - left - 10.0) * n as f64 / n_max;
    let y = |e: f64| 10.0 + (h - bottom - 10.0) * (hi - e.log10()) / (hi - lo);
    let mut s = format!(
        "<svg class=\"plot\" viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\" xmlns=\"http://www.w3.org/2000/svg\" font-size=\"11\" font-family=\"sans-serif\">"
    );
    let _ = write!(
        s,
        "<line x1=\"{left}\" y1=\"10\" x2=\"{left}\" y2=\"{}\" stroke=\"#444\"/><line x1=\"{left}\" y1=\"{0}\" x2=\"{}\" y2=\"{0}\" stroke=\"#444\"/>",
        h - bottom,
        w - 10.0
    );
    let mut decade = lo;
    while decade <= hi {
        let yy = 10.0 + (h - bottom - 10.0) * (hi - decade) / (hi - lo);
        let _ = write!(
            s,
            "<text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">1e{decade}</text><line x1=\"{left}\" x2=\"{}\" y1=\"{yy:.1}\" y2=\"{yy:.1}\" stroke=\"#ddd\"/>",
            left - 4.0,
            yy + 4.0,
            w - 10.0
        );
        decade += 1.0;
    }
    let _ = write!(
        s,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">LM iteration (all levels, coarse to fine)</text><text x=\"12\" y=\"{}\" transform=\"rotate(-90 12 {0})\" text-anchor=\"middle\">energy</text>",
        left + (w - left) / 2.0,
        h - 4.0,
        (h - bottom) / 2.0
    );
    let colors = ["#c0392b", "#2471a3", "#229954", "#7d3c98", "#b9770e"];
    for (k, t) in trace.iter().enumerate() {
        let color = colors[k % colors.len()];
        let mut level = None;
        let mut d = String::new();
        for (n, &(l, _, e, _)) in t.iter().enumerate() {
            if !(e.is_finite() && e > 0.0) {
                continue;
            }
            let start = level != Some(l);
            if start && k == 0 && level.is_none() {
                let _ = write!(s, "<text x=\"{:.1}\" y=\"22\">level {l}</text>", x(n) + 3.0);
            } else if start && k == 0 {
                let _ = write!(
                    s,
                    "<line x1=\"{0:.1}\" x2=\"{0:.1}\" y1=\"10\" y2=\"{1}\" stroke=\"#999\" stroke-dasharray=\"3 3\"/><text x=\"{2:.1}\" y=\"22\">level {l}</text>",
                    x(n),
                    h - bottom,
                    x(n) + 3.0
                );
            }
            level = Some(l);
            let _ = write!(
                d,
                "{}{:.1} {:.1}",
                if start { "M" } else { "L" },
                x(n),
                y(e)
            );
        }
        let _ = write!(
            s,
            "<path d=\"{d}\" fill=\"none\" stroke=\"{color}\" stroke-width=\"1.5\"/><text x=\"{}\" y=\"{}\" fill=\"{color}\" text-anchor=\"end\">object {}</text>",
            w - 12.0,
            22.0 + 13.0 * k as f64,
            k + 1
        );
    }
    s.push_str("</svg>");
    s
}

/// The heat map's colour scale as SVG, labelled in levels.
fn scale_svg(top: f32) -> String {
    let mut stops = String::new();
    for (k, c) in RAMP.iter().enumerate() {
        let _ = write!(
            stops,
            "<stop offset=\"{}\" stop-color=\"rgb({},{},{})\"/>",
            k as f32 / (RAMP.len() - 1) as f32,
            (c[0] * 255.0).round(),
            (c[1] * 255.0).round(),
            (c[2] * 255.0).round()
        );
    }
    let mut s = format!(
        "<svg viewBox=\"0 0 340 44\" width=\"340\" height=\"44\" xmlns=\"http://www.w3.org/2000/svg\" font-size=\"11\" font-family=\"sans-serif\"><defs><linearGradient id=\"heat\">{stops}</linearGradient></defs><rect x=\"10\" y=\"4\" width=\"300\" height=\"14\" fill=\"url(#heat)\" stroke=\"#444\"/>"
    );
    for k in 0..=4 {
        let v = top * k as f32 / 4.0;
        let label = if k == 4 {
            format!("≥ {v}")
        } else {
            format!("{v}")
        };
        let _ = write!(
            s,
            "<line x1=\"{0}\" x2=\"{0}\" y1=\"18\" y2=\"23\" stroke=\"#444\"/><text x=\"{0}\" y=\"35\" text-anchor=\"middle\">{label}</text>",
            10 + 75 * k
        );
    }
    s.push_str("</svg>");
    s
}

fn metrics_row(name: &str, m: Option<&Metrics>) -> String {
    match m {
        Some(m) => format!(
            "<tr><td>{name}</td><td>{}</td><td>{:.2}</td><td>{:.2}</td><td>{:.2}</td><td>{:.2} / {:.2} / {:.2}</td></tr>",
            m.pixels, m.e_px, m.rmse, m.psnr, m.mae[0], m.mae[1], m.mae[2]
        ),
        None => format!("<tr><td>{name}</td><td>0</td><td>–</td><td>–</td><td>–</td><td>–</td></tr>"),
    }
}

const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:24px;color:#222;max-width:1400px}
h1{font-size:22px}h2{font-size:17px;margin-top:28px}
.pair{display:flex;flex-wrap:wrap;gap:16px}.pair figure{margin:0;flex:1 1 420px;max-width:calc(50% - 8px);min-width:320px}
.stack{position:relative;line-height:0}.stack img{width:100%;height:auto;image-rendering:auto}
.over{position:absolute;left:0;top:0;width:100%;height:100%}
.edges{fill:none;stroke-width:1;vector-effect:non-scaling-stroke}
.handles{fill:none;stroke:#fff;stroke-opacity:.75;stroke-width:.75;vector-effect:non-scaling-stroke}
.dots{stroke:#fff;stroke-width:4;stroke-linecap:round;vector-effect:non-scaling-stroke}
figcaption{font-size:13px;color:#555;line-height:1.4;margin-top:6px}
table{border-collapse:collapse;font-size:14px}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}
td:first-child,th:first-child,.text{text-align:left}
pre{background:#f4f4f4;padding:8px;white-space:pre-wrap;font-size:12px}
.warn{color:#9a5b00}";

/// The report as one HTML document.
pub(crate) fn html(input: &Input<'_>) -> Result<String, CliError> {
    let r = input.result;
    let art = &r.artwork;
    let (w, h) = (art.width as usize, art.height as usize);
    let src = input.image.to_rgb().to_u8();
    // Pictures larger than MAX_SIDE are shrunk by a whole factor k (k x k blocks), so
    // that the page stays a few MB for any photo; the mesh overlay is vector and exact.
    let k = w.max(h).div_ceil(MAX_SIDE).max(1);
    let (sw, sh) = (w.div_ceil(k), h.div_ceil(k));
    let source_uri = png_uri(sw, sh, 3, &shrink(&src, w, h, 3, k, Pool::Mean))?;
    let render_uri = png_uri(sw, sh, 4, &shrink(input.rgba, w, h, 4, k, Pool::Mean))?;
    let errors = pixel_errors(input.image, input.rgba, r.coverage.as_ref());
    let top = scale_top(&errors);
    let heat = shrink(&heat_map(&errors, top), w, h, 3, k, Pool::Max);
    let heat_uri = png_uri(sw, sh, 3, &heat)?;
    let mesh = mesh_svg(&art.meshes, art.width, art.height);
    // The eroded-mask figures, as `ogm compare` gives them.
    let floats: Vec<f32> = input.rgba.iter().map(|&v| f32::from(v) / 255.0).collect();
    let rendered = Image::try_from_vec(w, h, 4, floats)?;
    let full = Mask::filled(w, h, true);
    let on = r.coverage.as_ref().unwrap_or(&full);
    let eroded = compare(input.image, &rendered, Some(on.erode(2.0).data())).ok();
    let what = if r.coverage.is_some() {
        "objects"
    } else {
        "frame"
    };

    let mut s = String::with_capacity(1 << 20);
    let _ = write!(
        s,
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>ogm report: {name}</title><style>{STYLE}</style></head><body>",
        name = esc(input.name)
    );
    let _ = write!(
        s,
        "<h1>ogm report: {}</h1><p>{w}×{h} px image, {} mesh(es), {} points, {} patches; PSNR {:.2} dB, E<sub>px</sub> {:.2} on the {what}; {} LM iterations; fitted and rendered in {:.2} s.</p>",
        esc(input.name),
        art.meshes.len(),
        art.point_count(),
        art.patch_count(),
        input.metrics.psnr,
        input.metrics.e_px,
        r.iterations(),
        input.seconds
    );
    let _ = write!(
        s,
        "<h2>Input and reconstruction, with the mesh</h2><div class=\"pair\"><figure><div class=\"stack\"><img alt=\"input\" src=\"{source_uri}\">{mesh}</div><figcaption>Input, with the fitted mesh: edges (one colour per mesh), tangent handles (white lines), control points (white dots).</figcaption></figure><figure><div class=\"stack\"><img alt=\"reconstruction\" src=\"{render_uri}\">{mesh}</div><figcaption>Reconstruction (the meshes rendered at scale 1), with the same mesh.</figcaption></figure></div>"
    );
    let _ = write!(
        s,
        "<div class=\"pair\"><figure><div class=\"stack\"><img alt=\"input\" src=\"{source_uri}\"></div><figcaption>Input alone.</figcaption></figure><figure><div class=\"stack\"><img alt=\"reconstruction\" src=\"{render_uri}\"></div><figcaption>Reconstruction alone.</figcaption></figure></div>"
    );
    let _ = write!(
        s,
        "<h2>Error</h2><div class=\"pair\"><figure><div class=\"stack\"><img alt=\"error heat map\" src=\"{heat_uri}\"></div><figcaption>Per-pixel error √(Δr² + Δg² + Δb²) in 8-bit levels (the summand of E<sub>px</sub>); grey: not part of the {what}.<br>{}</figcaption></figure></div>",
        scale_svg(top)
    );
    let _ = write!(
        s,
        "<h2>Metrics</h2><p>As <code>ogm compare</code> and docs/metrics.md: 8-bit values, the render composited over black.</p><table><tr><th>pixels</th><th>count</th><th>E<sub>px</sub></th><th>RMSE</th><th>PSNR dB</th><th>MAE R / G / B</th></tr>{}{}</table>",
        metrics_row(what, Some(input.metrics)),
        metrics_row(&format!("{what} eroded 2 px"), eroded.as_ref())
    );
    s.push_str("<h2>Objects</h2><table><tr><th>object</th><th>grid</th><th>points</th><th>LM iterations</th><th class=\"text\">levels (energy before → after, why it stopped)</th><th>fit s</th></tr>");
    for (k, o) in r.objects.iter().enumerate() {
        let levels: Vec<String> = o
            .levels
            .iter()
            .map(|l| {
                format!(
                    "level {}: {:.4e} → {:.4e} in {} ({:?})",
                    l.level, l.initial_cost, l.final_cost, l.iterations, l.termination
                )
            })
            .collect();
        let _ = write!(
            s,
            "<tr><td>{}</td><td>{}×{}</td><td>{}</td><td>{}</td><td class=\"text\">{}</td><td>{:.2}</td></tr>",
            k + 1,
            o.grid.0,
            o.grid.1,
            o.points,
            o.iterations,
            esc(&levels.join("; ")),
            o.fit_time.as_secs_f64()
        );
    }
    s.push_str("</table>");
    let _ = write!(
        s,
        "<h2>Energy per LM iteration</h2>{}",
        energy_svg(input.trace)
    );
    s.push_str("<h2>Warnings</h2>");
    if input.warnings.is_empty() {
        s.push_str("<p>None.</p>");
    } else {
        s.push_str("<ul>");
        for wmsg in input.warnings {
            let _ = write!(s, "<li class=\"warn\">{}</li>", esc(wmsg));
        }
        s.push_str("</ul>");
    }
    let _ = write!(
        s,
        "<h2>Settings to reproduce</h2><pre>{}</pre><p>ogm {}; the outputs are the same bytes for any thread count.</p><details><summary>Every option as the pipeline received it</summary><pre>{}</pre></details>",
        esc(input.command),
        env!("CARGO_PKG_VERSION"),
        esc(&match input.regions {
            Some(r) => format!("{:#?}\n{r:#?}", input.options),
            None => format!("{:#?}", input.options),
        })
    );
    s.push_str("</body></html>\n");
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shrinking_pools_blocks_cut_at_the_borders() {
        // 3 x 2 grey pixels, k = 2: blocks {0,1,3,4} and {2,5}.
        let data = [0, 10, 200, 20, 30, 100];
        assert_eq!(shrink(&data, 3, 2, 1, 2, Pool::Mean), [15, 150]);
        assert_eq!(shrink(&data, 3, 2, 1, 2, Pool::Max), [30, 200]);
        assert_eq!(shrink(&data, 3, 2, 1, 1, Pool::Max), data);
    }

    #[test]
    fn base64_matches_rfc_4648_vectors() {
        let cases = [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ];
        for (plain, coded) in cases {
            assert_eq!(base64(plain.as_bytes()), coded, "{plain:?}");
        }
    }

    #[test]
    fn the_scale_top_is_a_round_number_above_the_99th_percentile() {
        let e = |v: &[f32]| v.iter().map(|&x| Some(x)).collect::<Vec<_>>();
        assert_eq!(scale_top(&e(&[0.1, 0.2])), 1.0);
        assert_eq!(scale_top(&e(&[3.0; 10])), 5.0);
        assert_eq!(scale_top(&e(&[12.0; 4])), 20.0);
        // One outlier in a hundred does not set the scale.
        let mut v = vec![3.0; 99];
        v.push(1000.0);
        assert_eq!(scale_top(&e(&v)), 5.0);
        assert_eq!(scale_top(&[None]), 1.0);
    }
}
