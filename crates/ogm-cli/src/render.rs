//! `ogm render MESH.ogm.json -o OUT.png [--scale S | --size WxH]`.

use std::path::PathBuf;

use crate::CliError;

/// Arguments of `ogm render`.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// The mesh file (*.ogm.json).
    mesh: PathBuf,
    /// The PNG to write.
    #[arg(short, long)]
    output: PathBuf,
    /// Pixels per canvas unit (2 doubles the size); default 1.
    #[arg(long, conflicts_with = "size")]
    scale: Option<f64>,
    /// Output size, e.g. 1920x1080 (the canvas is stretched to fit).
    #[arg(long, value_parser = parse_size)]
    size: Option<(usize, usize)>,
}

/// Parses `WxH`.
pub(crate) fn parse_size(s: &str) -> Result<(usize, usize), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("'{s}' is not of the form WxH"))?;
    let n = |t: &str| {
        t.trim()
            .parse::<usize>()
            .ok()
            .filter(|&v| v > 0)
            .ok_or_else(|| format!("'{s}' is not of the form WxH with positive W and H"))
    };
    Ok((n(w)?, n(h)?))
}

pub(crate) fn run(args: Args) -> Result<(), CliError> {
    let art = ogm_io::read_json(&args.mesh)
        .map_err(|e| CliError(format!("{}: {e}", args.mesh.display())))?;
    let img = match (args.scale, args.size) {
        (_, Some((w, h))) => art.render_to_size(w, h)?,
        (Some(s), None) if !(s.is_finite() && s > 0.0) => {
            return Err(CliError(format!("--scale {s} must be a positive number")))
        }
        (s, None) => art.render_at_scale(s.unwrap_or(1.0))?,
    };
    ogm_io::write_png(&args.output, &img)?;
    Ok(())
}
