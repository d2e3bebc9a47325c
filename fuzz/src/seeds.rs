//! The documents each target's inputs start from, and the tokens its mutator inserts: the
//! repository's fixtures (`fixtures/meshes/*.ogm.json`, the Inkscape-saved SVG,
//! `fixtures/guides/*`), what ogm's own writers produce, and small hand-written documents
//! that reach the less common paths (`href` chains, `tensor`, transforms, every guide
//! element, entity declarations).

use std::sync::OnceLock;

use ogm_mesh::{samples, Artwork};

use crate::Target;

const FOLD: &str = include_str!("../../fixtures/meshes/fold.ogm.json");
const CURVED: &str = include_str!("../../fixtures/meshes/curved-4x3.ogm.json");
const EXPORT_CURVED: &str = include_str!("../../fixtures/meshes/export-curved-3x3.ogm.json");
const INSERTED: &str = include_str!("../../fixtures/meshes/inserted.ogm.json");
const COFFEE: &str = include_str!("../../fixtures/meshes/export-coffee-10x10.ogm.json");
const INKSCAPE: &str = include_str!("../../fixtures/meshes/inkscape-1.2.2-saved.svg");
const GUIDES_SVG: &str = include_str!("../../fixtures/guides/apple.guides.svg");
const GUIDES_JSON: &str = include_str!("../../fixtures/guides/apple.guides.json");

/// A 2x1 mesh written by hand: styles, short colours, `l`/`L`/`C` paths, a transformed
/// group, an `href` chain (after ogm-io's `svg_import` test).
const HAND_SVG: &str = r##"<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" width="100" height="50">
<defs>
  <meshgradient id="rows" x="0" y="0" gradientUnits="userSpaceOnUse" gradientTransform="rotate(3)">
    <meshrow>
      <meshpatch tensor="1,1 -1,1 -1,-1 1,-1">
        <stop path="l 40,0" style="stop-color:#f00;stop-opacity:1"/>
        <stop path="L 40,40" stop-color="#00ff00"/>
        <stop path="c -13.333,0 -26.667,0 -40,0" stop-color="rgb(0,0,255)"/>
        <stop path="l 0,-40" stop-color="black"/>
      </meshpatch>
      <meshpatch>
        <stop path="l 40,0" stop-color="#123456"/>
        <stop path="C 80,13.333 80,26.667 80,40" stop-color="white"/>
        <stop path="l -40,0" stop-color="#808080"/>
      </meshpatch>
    </meshrow>
    <meshrow>
      <meshpatch>
        <stop path="l 0,0"/>
        <stop path="l 0,30" stop-color="hsl(120, 100%, 50%)"/>
        <stop path="l -40,0" stop-color="#abc"/>
        <stop path="l 0,-30" stop-color="red"/>
      </meshpatch>
      <meshpatch>
        <stop path="l 0,0"/>
        <stop path="l 0,30" stop-color="teal"/>
        <stop path="l -40,0" stop-color="navy"/>
      </meshpatch>
    </meshrow>
  </meshgradient>
  <meshgradient id="used" xlink:href="#rows"/>
</defs>
<g transform="translate(10,5) scale(0.5)"><rect width="80" height="40" style="fill:url(#used);stroke:none"/></g>
<path fill="url(#rows) red" d="M 0 0 L 5 5"/>
</svg>"##;

/// Entity declarations, a comment, CDATA and a processing instruction around a one-patch
/// mesh.
const ENTITY_SVG: &str = r##"<?xml version="1.0"?>
<!DOCTYPE svg [
  <!ENTITY a "l 10,0">
  <!ENTITY b "&a;">
  <!ENTITY red "#ff0000">
]>
<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 20 20"><!-- c --><?pi x?>
<meshgradient id="m" x="1" y="1" gradientUnits="userSpaceOnUse" type="bilinear"><meshrow><meshpatch>
<stop path="&b;" stop-color="&red;"/><stop path="l 0,10" stop-color="blue"/>
<stop path="l -10,0" stop-color="lime"/><stop path="l 0,-10" stop-color="white"/>
</meshpatch></meshrow></meshgradient>
<text><![CDATA[ <x> ]]></text>
<rect fill="url(#m)"/>
</svg>"##;

/// Every guide element and class, nested transforms, arcs and relative paths.
const ALL_GUIDES_SVG: &str = r##"<svg xmlns="http://www.w3.org/2000/svg" width="200" height="100">
<g transform="matrix(1 0 0 1 5 5)">
  <circle class="corner" cx="10" cy="10"/><circle class="corner" cx="190px" cy="10"/>
  <circle class="corner" cx="190" cy="90"/><circle class="corner extra" cx="10" cy="90"/>
  <circle class="uline" cx="50" cy="50"/><circle class="vline" cx="60" cy="50"/>
  <circle class="uvline" id="c" cx="70" cy="50" transform="rotate(10 70 50)"/>
  <path class="u" d="m 10 20 h 50 v 10 q 10 10 20 0 t 20 0 s 10 10 20 0"/>
  <path class="v" d="M 100 10 A 30 20 0 0 1 120 80"/>
  <path class="boundary" d="M 10 10 L 190 10 C 200 50 200 50 190 90 L 10 90 Z"/>
</g>
</svg>"##;

/// The JSON form with every key.
const ALL_GUIDES_JSON: &str = r#"{"corners": [[10, 10], [190, 10], [190, 90], [10, 90]],
"clicks": [{"at": [50, 50], "lines": "u"}, {"at": [60.5, 50], "lines": "v"}, {"at": [70, 5e1], "lines": "uv"}],
"u_lines": [[[10, 20], [60, 20], [60, 30]], [[0, 0], [1e2, 1]]],
"v_lines": [[[100, 10], [120, 80]]],
"boundary": [[10, 10], [190, 10], [190, 90], [10, 90]]}"#;

fn artworks() -> Vec<Artwork> {
    let mut inserted = samples::curved(2, 2, 48.0);
    inserted
        .insert_u_line(0, 0.4)
        .expect("a line inside a patch");
    vec![
        Artwork::single(64, 64, samples::curved(2, 1, 64.0)),
        Artwork::single(48, 48, inserted),
        Artwork::single(40, 40, samples::folded(40.0)),
        Artwork {
            width: 80,
            height: 60,
            meshes: vec![samples::uneven(60.0), samples::curved(1, 1, 30.0)],
        },
    ]
}

/// The seed documents of `target`.
pub fn seeds(target: Target) -> &'static [Vec<u8>] {
    static JSON: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    static SVG: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    static GUIDES: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    static OGM: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    let b = |s: &str| s.as_bytes().to_vec();
    match target {
        Target::Ogm => OGM.get_or_init(|| {
            let mut docs: Vec<Artwork> = [FOLD, CURVED, EXPORT_CURVED, INSERTED, COFFEE]
                .iter()
                .map(|t| ogm_io::from_json_str(t).expect("fixture meshes read"))
                .collect();
            docs.extend(artworks());
            docs.iter()
                .map(|a| ogm_io::to_ogm(a, &ogm_io::Quantization::DEFAULT).expect("encodes"))
                .collect()
        }),
        Target::Json => JSON.get_or_init(|| {
            let mut v: Vec<Vec<u8>> = [FOLD, CURVED, EXPORT_CURVED, INSERTED, COFFEE]
                .map(b)
                .to_vec();
            v.extend(artworks().iter().map(|a| b(&ogm_io::to_json_string(a))));
            v
        }),
        Target::Svg => SVG.get_or_init(|| {
            let mut v = vec![b(INKSCAPE), b(HAND_SVG), b(ENTITY_SVG)];
            let opts = ogm_io::SplitOptions {
                tolerance: 0.2,
                ..ogm_io::SplitOptions::default()
            };
            v.extend(artworks().iter().map(|a| ogm_io::to_svg(a, &opts).0));
            v
        }),
        Target::Guides => GUIDES.get_or_init(|| {
            [GUIDES_SVG, GUIDES_JSON, ALL_GUIDES_SVG, ALL_GUIDES_JSON]
                .map(b)
                .to_vec()
        }),
    }
}

/// Numbers the mutator puts in place of a number: extremes, non-numbers, huge counts.
pub const NUMBERS: &[&str] = &[
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1e309",
    "1e999",
    "-1e999",
    "5e-324",
    "1e-320",
    "-0",
    "-0.0",
    "0",
    "1",
    "-1",
    "NaN",
    "nan",
    "inf",
    "-Infinity",
    "1e200",
    "-1e200",
    "1e20",
    "4096",
    "4097",
    "65536",
    "1048576",
    "1048577",
    "4294967295",
    "4294967296",
    "9007199254740993",
    "18446744073709551615",
    "18446744073709551616",
    "99999999999999999999999999999999",
    "0.1e1",
    "1E+2",
    ".5",
    "5.",
    "+3",
    "0x10",
    "",
    "1e",
    "--1",
    "1.5.5",
];

const JSON_TOKENS: &[&str] = &[
    "{",
    "}",
    "[",
    "]",
    ",",
    ":",
    "\"",
    "null",
    "true",
    "false",
    "\"format\":",
    "\"ogm\"",
    "\"version\":",
    "\"width\":",
    "\"height\":",
    "\"meshes\":",
    "\"cols\":",
    "\"rows\":",
    "\"points\":",
    "\"pos\":",
    "\"m_u\":",
    "\"alpha_u\":",
    "\"m_uv\":[0,1],",
    "\"c_uv\":",
    "\"color\":[1,2,3]",
    "[1,2]",
    "[1,2,3]",
    "[]",
    "{}",
    "\\u0000",
    "\"\\ud800\"",
    "\"\\\"",
    "\u{feff}",
    "\u{0}",
    "\n",
    " ",
    "{\"a\":",
    "[[[[",
    "]]]]",
    "\"corners\":",
    "\"clicks\":",
    "\"at\":",
    "\"lines\":\"uv\"",
    "\"lines\":\"w\"",
    "\"u_lines\":",
    "\"v_lines\":",
    "\"boundary\":",
    "[[0,0],[1,0],[1,1]]",
    "[[0,0],[0,0],[0,0]]",
];

const SVG_TOKENS: &[&str] = &[
    "<", ">", "/>", "\"", "'", "=", "&", ";", "&#10;", "&#0;", "&amp;", "&lt;", "&a;",
    "<!-- x -->", "<![CDATA[x]]>", "<?x y?>", "<!DOCTYPE svg [<!ENTITY a \"&#10;\">]>",
    "<!DOCTYPE svg [<!ENTITY a \"xxxxxxxxxxxxxxxx\"><!ENTITY b \"&a;&a;&a;&a;&a;&a;&a;&a;\"><!ENTITY c \"&b;&b;&b;&b;&b;&b;&b;&b;\">]>",
    "<svg>", "</svg>", "<g>", "</g>", "<defs>", "</defs>", "<meshrow>", "</meshrow>",
    "<meshpatch>", "</meshpatch>", "<meshrow><meshpatch>", "</meshpatch></meshrow>",
    "<stop path=\"l 10,0\" stop-color=\"red\"/>", "<stop path=\"c 1,2 3,4 5,6\"/>",
    "<meshgradient id=\"m0\" x=\"0\" y=\"0\" gradientUnits=\"userSpaceOnUse\">",
    "</meshgradient>", "<meshgradient id=\"m1\" href=\"#m0\"/>", "<rect fill=\"url(#m0)\"/>",
    "<rect style=\"fill:url(#rows)\"/>", " xlink:href=\"#m0\"", " href=\"#ogm-mesh-0\"",
    " id=\"m0\"", " id=\"rows\"", " id=\"ogm-mesh-0\"", " transform=\"scale(1e200)\"",
    " transform=\"matrix(0 0 0 0 0 0)\"", " transform=\"rotate(1e308)\"",
    " transform=\"skewX(90)\"", " transform=\"translate(1e308,0)\"",
    " gradientTransform=\"scale(1e300)\"", " gradientTransform=\"matrix(1e200 0 0 1e200 0 0)\"",
    " tensor=\"1 2 3 4 5 6 7 8\"", " tensor=\"1e308 0 0 0 0 0 0 0\"", " type=\"bicubic\"",
    " type=\"coons\"", " gradientUnits=\"objectBoundingBox\"", " viewBox=\"0 0 1e6 1e6\"",
    " viewBox=\"0 0 0 0\"", " viewBox=\"1 0 10 10\"", " width=\"1e7\"", " height=\"3cm\"",
    " stop-color=\"currentColor\"", " stop-color=\"rgba(1,2,3,0.5)\"", " style=\"fill:url(#m0)\"",
    " style=\"stop-color:#123\"", " style=\"fill:\"", " fill=\"none\"", "url(#m0)", "#m0",
    "l 1e308,0", "c 1e308,0 0,0 0,0", "L 1e308 1e308", "q 1 2 3 4", "a 1 1 0 0 0 5 5", "z",
    "M 0 0", " x=\"1e308\"", " y=\"-0\"", "\n", " ", "\u{0}", "\u{feff}", "<circle class=\"corner\" cx=\"0\" cy=\"0\"/>",
    "<circle class=\"uvline\" cx=\"1e308\" cy=\"5\"/>", "<circle class=\"uline vline\" cx=\"1\" cy=\"1\"/>",
    "<circle cx=\"1\" cy=\"1\"/>", "<path class=\"u\" d=\"M 0 0 L 10 10\"/>",
    "<path class=\"v\" d=\"M 0 0 A 1e308 1e308 0 1 1 5 5\"/>", "<path class=\"boundary\" d=\"M 0 0 L 10 0 L 10 10 Z\"/>",
    "<path class=\"boundary\" d=\"M 0 0 L 1e308 0 L 0 1e308 Z\"/>", "<path class=\"u\" d=\"\"/>",
    " class=\"corner\"", " class=\"u\"", " class=\"boundary\"", " d=\"M 1 1 Z\"", " cx=\"NaN\"",
];

/// The tokens the mutator inserts for `target`.
pub fn dictionary(target: Target) -> &'static [&'static str] {
    match target {
        Target::Ogm => OGM_TOKENS,
        Target::Json => JSON_TOKENS,
        Target::Svg => SVG_TOKENS,
        Target::Guides => GUIDE_TOKENS.get_or_init(|| {
            let mut v = SVG_TOKENS.to_vec();
            v.extend_from_slice(JSON_TOKENS);
            v
        }),
    }
}

static GUIDE_TOKENS: OnceLock<Vec<&'static str>> = OnceLock::new();

/// Byte runs for the binary form: zero and all-ones counts, the magic, extreme varints.
const OGM_TOKENS: &[&str] = &[
    "\0\0\0\0",
    "\u{7f}\u{7f}\u{7f}\u{7f}",
    "\u{7f}\u{7f}\u{7f}\u{7f}\u{7f}\u{7f}\u{7f}\u{7f}\u{7f}\u{1}",
    "OGM",
    "\u{1}\0",
    "\0\u{10}",
];
