//! Several objects: masks and label images become meshes in paint order.

use glam::DVec2;
use ogm_mesh::raster::{Image, Mask};
use ogm_mesh::{initial_objects, masks_from_labels, Guides, InitOptions, InitWarning};

fn disk(c: (f64, f64), r: f64) -> Mask {
    Mask::from_fn(120, 80, |x, y| {
        (x as f64 + 0.5 - c.0).hypot(y as f64 + 0.5 - c.1) < r
    })
}

fn centre(init: &ogm_mesh::Initial) -> DVec2 {
    let pts = init.object.mesh.points();
    pts.iter().map(|q| q.pos).sum::<DVec2>() / pts.len() as f64
}

fn opts() -> InitOptions {
    InitOptions {
        cols: 3,
        rows: 3,
        ..InitOptions::default()
    }
}

#[test]
fn several_masks_and_parts_give_meshes_in_paint_order() {
    let img = Image::new(120, 80, 3);
    // Mask 1 has two parts (right one first in row-major order: it starts higher), mask 2
    // one part and a speck that is dropped.
    let m1 = disk((90.0, 30.0), 15.0).or(&disk((30.0, 45.0), 15.0));
    let m2 = disk((60.0, 60.0), 12.0).or(&Mask::from_fn(120, 80, |x, y| x < 2 && y < 2));
    let out = initial_objects(&img, &[m1, m2], &Guides::default(), &opts()).unwrap();
    let want = [(90.0, 30.0), (30.0, 45.0), (60.0, 60.0)];
    assert_eq!(out.len(), 3);
    for (o, w) in out.iter().zip(want) {
        assert!(
            centre(o).distance(DVec2::new(w.0, w.1)) < 1.0,
            "{:?}",
            centre(o)
        );
    }
    // The speck is below the 36 px a 3x3 grid of 2-px patches needs.
    assert!(out[2].warnings.contains(&InitWarning::SmallPartsDropped {
        source: ogm_mesh::ObjectSource::Mask(1),
        parts: 1,
        pixels: 4,
        largest: 4,
        threshold: 36,
    }));
}

#[test]
fn many_masks_without_a_part_big_enough_are_said_in_one_warning() {
    // An anti-aliased label image: one object, and a mask for each blended edge colour,
    // every one of them specks (2 px each, 3 of them per mask).
    let img = Image::new(120, 80, 3);
    let speck = |k: usize| {
        Mask::from_fn(120, 80, move |x, y| {
            y == 2 * k && (x == 1 || x == 2 || x == 50 || x == 51 || x == 100 || x == 101)
        })
    };
    let warnings = |lost: usize| {
        let mut masks = vec![disk((60.0, 45.0), 20.0)];
        masks.extend((0..lost).map(speck));
        let out = initial_objects(&img, &masks, &Guides::default(), &opts()).unwrap();
        assert_eq!(out.len(), 1);
        out[0].warnings.clone()
    };
    let named = |w: &Vec<InitWarning>| {
        w.iter()
            .filter(|w| matches!(w, InitWarning::SmallPartsDropped { .. }))
            .count()
    };
    // Three are named one by one ...
    assert_eq!(named(&warnings(3)), 3);
    // ... more in one warning.
    let w = warnings(12);
    assert_eq!(named(&w), 0, "{w:?}");
    assert!(w.contains(&InitWarning::MasksDropped {
        masks: 12,
        labels: false,
        parts: 36,
        pixels: 72,
        largest: 2,
        threshold: 36,
    }));
    assert!(w.iter().any(|w| w
        .to_string()
        .starts_with("12 masks had no part of 36 px or more")));
}

#[test]
fn an_anti_aliased_label_image_gives_the_masks_of_its_flat_colours() {
    // Two flat labels on a black ground, their edges blended over 3 px as a painting
    // program's anti-aliased brush leaves them: every blend is a colour of its own.
    let (w, h) = (120, 80);
    let hard = |x: f64, y: f64| -> [f64; 3] {
        if (x - 35.0).hypot(y - 40.0) < 22.0 {
            [1.0, 0.0, 0.0]
        } else if (x - 85.0).hypot(y - 40.0) < 18.0 {
            [0.0, 0.0, 1.0]
        } else {
            [0.0; 3]
        }
    };
    let mut sharp = Image::new(w, h, 3);
    let mut soft = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = (x as f64 + 0.5, y as f64 + 0.5);
            let c = hard(fx, fy);
            // The mean of 7 x 7 samples over 3 px: the blended edge.
            let mut s = [0.0; 3];
            for j in 0..7 {
                for i in 0..7 {
                    let q = hard(fx + (i as f64 - 3.0) * 0.5, fy + (j as f64 - 3.0) * 0.5);
                    (0..3).for_each(|k| s[k] += q[k] / 49.0);
                }
            }
            for k in 0..3 {
                sharp.pixel_mut(x, y)[k] = c[k] as f32;
                soft.pixel_mut(x, y)[k] = ((s[k] * 255.0).round() / 255.0) as f32;
            }
        }
    }
    let labels = |img: &Image| masks_from_labels(img);
    let soft_masks = labels(&soft);
    // The blends were dozens of labels; now the two flat ones, cut half-way.
    assert_eq!(
        soft_masks.iter().map(|m| m.0).collect::<Vec<_>>(),
        [0x0000ff, 0xff0000]
    );
    for ((_, a), (_, b)) in labels(&sharp).iter().zip(&soft_masks) {
        let differ = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .filter(|&(x, y)| a.get(x, y) != b.get(x, y))
            .count();
        assert!(
            differ * 20 < a.count(),
            "{differ} of {} px differ",
            a.count()
        );
    }
}

#[test]
fn label_images_give_one_mask_per_label_in_label_order() {
    let mut labels = Image::new(120, 80, 1);
    let (right, left) = (disk((90.0, 40.0), 20.0), disk((30.0, 40.0), 20.0));
    for y in 0..80 {
        for x in 0..120 {
            let l = if right.get(x, y) {
                7.0
            } else if left.get(x, y) {
                200.0
            } else {
                0.0
            };
            labels.pixel_mut(x, y)[0] = l / 255.0;
        }
    }
    let masks = masks_from_labels(&labels);
    assert_eq!(masks.iter().map(|m| m.0).collect::<Vec<_>>(), [7, 200]);
    let img = Image::new(120, 80, 3);
    let ms: Vec<Mask> = masks.into_iter().map(|m| m.1).collect();
    let out = initial_objects(&img, &ms, &Guides::default(), &opts()).unwrap();
    assert!(centre(&out[0]).x > 80.0 && centre(&out[1]).x < 40.0);
}

#[test]
fn sixteen_bit_grey_labels_keep_their_values() {
    // Values 8 bits cannot hold: labels 1, 2, 3 (all 0 at 8 bits) and 256, 257 (one label).
    // Also grey with alpha (read as RGBA).
    let cases = [
        ([1.0, 2.0, 3.0], 1),
        ([256.0, 257.0, 40000.0], 1),
        ([1.0, 2.0, 3.0], 4),
    ];
    for (values, channels) in cases {
        let mut labels = Image::new(90, 30, channels);
        for y in 0..30 {
            for x in 0..90 {
                let px = labels.pixel_mut(x, y);
                px.fill(values[x / 30] / 65535.0);
                if channels == 4 {
                    px[3] = 1.0;
                }
            }
        }
        let masks = masks_from_labels(&labels);
        let ids: Vec<u32> = masks.iter().map(|m| m.0).collect();
        assert_eq!(ids, values.map(|v| v as u32));
        for (k, (_, m)) in masks.iter().enumerate() {
            assert_eq!(m.count(), 30 * 30);
            assert!(m.get(30 * k + 15, 15));
        }
    }
}

#[test]
fn clicks_go_to_the_object_that_contains_them() {
    let img = Image::new(120, 80, 3);
    let masks = [disk((30.0, 40.0), 20.0), disk((90.0, 40.0), 20.0)];
    let g = Guides {
        clicks: vec![ogm_mesh::Click {
            at: DVec2::new(95.0, 37.0),
            kind: ogm_mesh::LineKind::V,
        }],
        ..Guides::default()
    };
    let out = initial_objects(&img, &masks, &g, &opts()).unwrap();
    assert_eq!(out[0].object.us.len(), 4);
    assert_eq!(out[1].object.us.len(), 5);
}

#[test]
fn an_empty_mask_is_an_error_and_an_all_speck_mask_is_dropped() {
    let img = Image::new(120, 80, 3);
    let e = initial_objects(
        &img,
        &[Mask::filled(120, 80, false)],
        &Guides::default(),
        &opts(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("mask 1 is empty"), "{e}");
    // A mask that is nothing but a speck is dropped with a warning when other objects
    // remain (a label image's stray pixel); alone, it is an error.
    let speck = Mask::from_fn(120, 80, |x, y| x < 2 && y < 2);
    let out = initial_objects(
        &img,
        &[disk((30.0, 40.0), 20.0), speck.clone()],
        &Guides::default(),
        &opts(),
    )
    .unwrap();
    assert_eq!(out.len(), 1);
    assert!(
        out[0]
            .warnings
            .iter()
            .any(|w| w.to_string().starts_with("mask 2: dropped 1 part(s)")),
        "{:?}",
        out[0].warnings
    );
    let e = initial_objects(&img, &[speck], &Guides::default(), &opts()).unwrap_err();
    assert!(
        e.to_string().contains("fewer than the 36 px a 3x3 grid"),
        "{e}"
    );
}

#[test]
fn a_mask_of_another_size_is_refused() {
    let img = Image::new(120, 80, 3);
    let small = Mask::from_fn(100, 80, |x, y| {
        (20..60).contains(&x) && (20..60).contains(&y)
    });
    let err = initial_objects(
        &img,
        &[disk((30.0, 40.0), 20.0), small],
        &Guides::default(),
        &opts(),
    )
    .unwrap_err();
    assert!(
        matches!(err, ogm_mesh::MeshError::SizeMismatch(_)) && err.to_string().contains("mask 2"),
        "{err}"
    );
}

#[test]
fn corners_near_a_seam_go_to_the_object_they_lie_in() {
    // Each object reaches 2 px under the objects painted after it; the corners are given
    // on the objects' own pixels: these, 1 px inside the right half, are the right half's.
    let img = Image::new(256, 128, 3);
    let masks = [
        Mask::from_fn(256, 128, |x, _| x < 128),
        Mask::from_fn(256, 128, |x, _| x >= 128),
    ];
    let g = Guides {
        corners: Some([
            DVec2::new(129.0, 1.0),
            DVec2::new(255.0, 1.0),
            DVec2::new(255.0, 127.0),
            DVec2::new(129.0, 127.0),
        ]),
        ..Guides::default()
    };
    let out = initial_objects(&img, &masks, &g, &opts()).unwrap();
    assert_eq!(out.len(), 2);
}
