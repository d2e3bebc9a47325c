//! `cargo xtask size-report [IMAGES_DIR]` (issue 13): the fitted meshes' `.ogm` bytes (at the
//! steps `--quality auto` chooses, and at the default level), bytes per point and
//! quantisation loss, beside the smallest JPEG and lossy WebP reaching the same PSNR on the
//! object, for every masked photo and crop ([`size_cases`]) at 10×10 and 20×20; then the
//! steps chosen, and the loss of each quality level and of each step coarsened alone.

use std::ops::ControlFlow;
use std::path::Path;

use ogm_mesh::pipeline::{vectorize, Objects, VectorizeOptions};
use ogm_mesh::{metrics, Artwork, Guides};
use ogm_raster::{Image, Mask};

use crate::report::{matching_jpeg, size_cases};

/// Bytes of `data` after DEFLATE at the highest level (gzip's payload).
pub(crate) fn deflated(data: &[u8]) -> usize {
    use std::io::Write;
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    e.write_all(data).expect("in memory");
    e.finish().expect("in memory").len()
}

/// The smallest lossy WebP (libwebp through the `webp` crate, quality 0–100, default method)
/// whose PSNR on `mask` is at least `psnr`, found by bisection as [`matching_jpeg`]:
/// `(quality, bytes, its PSNR)`, or `None` if even quality 100 falls short.
pub(crate) fn matching_webp(img: &Image, mask: &Mask, psnr: f64) -> Option<(u8, usize, f64)> {
    let rgb = img.to_rgb();
    let bytes: Vec<u8> = rgb.to_u8();
    let (w, h) = (rgb.width(), rgb.height());
    let at = |q: u8| -> (usize, f64) {
        let out = webp::Encoder::from_rgb(&bytes, w as u32, h as u32).encode(f32::from(q));
        let back = webp::Decoder::new(&out)
            .decode()
            .expect("our own WebP decodes");
        let px: &[u8] = &back;
        let chans = if back.is_alpha() { 4 } else { 3 };
        let data: Vec<f32> = px
            .chunks_exact(chans)
            .flat_map(|p| [p[0], p[1], p[2]])
            .map(|v| f32::from(v) / 255.0)
            .collect();
        let back = Image::try_from_vec(w, h, 3, data).expect("same size");
        (
            out.len(),
            metrics::compare(&rgb, &back, Some(mask.data()))
                .expect("same size")
                .psnr,
        )
    };
    crate::report::lowest_quality(0, at, psnr)
}

/// The quantisation loss of `q` on `art`: `(bytes, mean |Δ| in levels between the decoded
/// and the unquantised render on the mask, PSNR on the mask of the unquantised render minus
/// that of the decoded one, the decoded PSNR)`.
fn ogm_loss(
    art: &Artwork,
    image: &Image,
    reference: &Image,
    mask: &Mask,
    q: &ogm_io::Quantization,
) -> Result<(usize, f64, f64, f64), String> {
    let bytes = ogm_io::to_ogm(art, q).map_err(|e| e.to_string())?;
    let back = ogm_io::from_ogm_bytes(&bytes).map_err(|e| e.to_string())?;
    let render = back.render_at_scale(1.0).map_err(|e| e.to_string())?;
    let psnr0 = metrics::compare(image, reference, Some(mask.data()))
        .map_err(|e| e.to_string())?
        .psnr;
    let psnr1 = metrics::compare(image, &render, Some(mask.data()))
        .map_err(|e| e.to_string())?
        .psnr;
    Ok((
        bytes.len(),
        ogm_io::mean_level_difference(reference, &render, mask.data()),
        psnr0 - psnr1,
        psnr1,
    ))
}

/// `cargo xtask size-report [IMAGES_DIR]`: for every masked photo and crop at 10×10 and
/// 20×20, the fitted mesh's bytes as `.ogm.json` (plain, gzipped) and `.ogm` (bytes per
/// point, the quantisation loss), beside the smallest JPEG and the smallest lossy WebP of at
/// least the decoded mesh's PSNR on the object; then the loss of each quality level and of each step coarsened
/// alone by one level (what the default steps were chosen from).
#[allow(clippy::print_stdout)]
pub(crate) fn sizes(dir: &Path) -> Result<(), String> {
    let cases = size_cases(dir);
    if cases.is_empty() {
        return Err(format!(
            "no photos with masks or crops under {}",
            dir.display()
        ));
    }
    println!("| image | grid | points | mesh PSNR on object | .ogm.json | gzipped | .ogm at --quality 6 | .ogm (auto) | B/point | mean Δ (levels) | PSNR loss | JPEG of ≥ same PSNR | .ogm ≤ JPEG | WebP of ≥ same PSNR | .ogm ≤ WebP |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let q0 = ogm_io::Quantization::DEFAULT;
    let mut sweeps = Vec::new();
    let mut searched = Vec::new();
    let (mut wins, mut total, mut bytes_sum, mut points_sum) = (0, 0, 0usize, 0usize);
    let mut bytes6_sum = 0usize;
    let mut webp_wins = 0;
    for (name, path, mask_path) in &cases {
        let image = Image::load(path).map_err(|e| format!("{name}: {e}"))?;
        let mask = match mask_path {
            Some(m) => Mask::load_for(m, &image).map_err(|e| format!("{name}: {e}"))?,
            None => Mask::filled(image.width(), image.height(), true),
        };
        for grid in [10usize, 20] {
            let mut options = VectorizeOptions::default();
            options.init.cols = grid;
            options.init.rows = grid;
            let masks = [mask.clone()];
            let objects = match mask_path {
                Some(_) => Objects::Masks(&masks),
                None => Objects::Frame,
            };
            let art = vectorize(&image, objects, &Guides::default(), &options, |_| {
                ControlFlow::Continue(())
            })
            .map_err(|e| format!("{name}: {e}"))?
            .artwork;
            let reference = art.render_at_scale(1.0).map_err(|e| e.to_string())?;
            let psnr = metrics::compare(&image, &reference, Some(mask.data()))
                .map_err(|e| e.to_string())?
                .psnr;
            let json = ogm_io::to_json_string(&art);
            // The file `ogm` writes by default: steps chosen within the bound (`--quality
            // auto`); beside it the fixed default level's.
            let bound = ogm_io::LossBound {
                photo: Some((&image, ogm_io::LossBound::DEFAULT_PSNR_LOSS)),
                object: Some(mask.data()),
                ..ogm_io::LossBound::default()
            };
            let chosen = ogm_io::coarsest_within(&art, &bound).map_err(|e| e.to_string())?;
            let qs = chosen.quantization;
            let (n6, mean6, _, _) = ogm_loss(&art, &image, &reference, &mask, &q0)?;
            let ls = ogm_loss(&art, &image, &reference, &mask, &qs)?;
            let (n, mean, loss, psnr1) = ls;
            let points = art.point_count();
            let (jpeg, win) = match matching_jpeg(&image, &mask, psnr1) {
                Some((q, jn, p)) => (format!("{jn} B (q {q}, {p:.2} dB)"), n <= jn),
                None => ("none reaches it".into(), true),
            };
            let (webp, webp_win) = match matching_webp(&image, &mask, psnr1) {
                Some((q, wn, p)) => (format!("{wn} B (q {q}, {p:.2} dB)"), n <= wn),
                None => ("none reaches it".into(), true),
            };
            total += 1;
            wins += usize::from(win);
            webp_wins += usize::from(webp_win);
            bytes_sum += n;
            bytes6_sum += n6;
            points_sum += points;
            println!(
                "| {name} | {grid}×{grid} | {points} | {psnr:.2} dB | {} B | {} B | {n6} B | {n} B | {:.2} | {mean:.3} | {loss:.3} dB | {jpeg} | {} | {webp} | {} |",
                json.len(),
                deflated(json.as_bytes()),
                n as f64 / points as f64,
                if win { "yes" } else { "no" },
                if webp_win { "yes" } else { "no" }
            );
            let d = ogm_io::Quantization::DEFAULT;
            searched.push(format!(
                "| {name} | {grid}×{grid} | {n6} B / {mean6:.3} | {} B / {:.3} / {:.3} dB | {:.3} / {:.3} dB | {:.2} | {:+} {:+} {:+} {:+} {:+} |",
                ls.0,
                ls.1,
                ls.2,
                chosen.mean_levels,
                chosen.psnr_loss.unwrap_or(f64::NAN),
                ls.0 as f64 / points as f64,
                qs.position - d.position,
                qs.tangent - d.tangent,
                qs.alpha - d.alpha,
                qs.color - d.color,
                qs.color_derivative - d.color_derivative,
            ));
            let mut row = Vec::new();
            for level in 3..=8u8 {
                let q = ogm_io::Quantization::at_quality(level).map_err(|e| e.to_string())?;
                row.push(ogm_loss(&art, &image, &reference, &mask, &q)?);
            }
            for g in 0..7 {
                let mut q = q0;
                let e = [
                    &mut q.position,
                    &mut q.tangent,
                    &mut q.alpha,
                    &mut q.color,
                    &mut q.color_derivative,
                    &mut q.twist,
                    &mut q.color_twist,
                ];
                *e.into_iter().nth(g).expect("7 groups") += 1;
                row.push(ogm_loss(&art, &image, &reference, &mask, &q)?);
            }
            sweeps.push((format!("{name} {grid}×{grid}"), row));
        }
    }
    println!(
        "\n.ogm (auto) no larger than the JPEG of the same PSNR in {wins} of {total} cases, than the WebP in {webp_wins}; {:.2} bytes per point on average ({bytes_sum} B for {points_sum} points; at --quality 6: {:.2}, {bytes6_sum} B)",
        bytes_sum as f64 / points_sum as f64,
        bytes6_sum as f64 / points_sum as f64
    );
    println!("\nThe steps `--quality auto` chose (`ogm_io::coarsest_within`: mean Δ ≤ 0.25 levels, PSNR loss ≤ 0.1 dB on the object), against the default level's:\n");
    println!("| case | grid | default steps: bytes / mean Δ | chosen steps: bytes / mean Δ / PSNR loss | as the search measured them | B/point | levels coarsened: position, tangent, α, colour, colour derivative |");
    println!("|---|---|---|---|---|---|---|");
    for line in &searched {
        println!("{line}");
    }
    println!("\nQuantisation loss (bytes / mean Δ levels / PSNR loss dB) by quality level (default {}), and with one step coarsened alone by one level from the default:\n", ogm_io::Quantization::DEFAULT_QUALITY);
    println!("| case | q3 | q4 | q5 | q6 | q7 | q8 | position×2 | tangent×2 | α×2 | colour×2 | colour derivative×2 | twist×2 | colour twist×2 |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (case, row) in sweeps {
        let cells: Vec<String> = row
            .iter()
            .map(|(n, m, l, _)| format!("{n} / {m:.3} / {l:.3}"))
            .collect();
        println!("| {case} | {} |", cells.join(" | "));
    }
    Ok(())
}
