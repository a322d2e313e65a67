//! Issue 17: the series stay distinct for a reader with deuteranopia or
//! protanopia. A screenshot of the app (measured, predicted, error and
//! outliers drawn) is run through the Machado, Oliveira and Fernandes (2009)
//! simulation at full severity; each series' pixels, as that reader sees
//! them, must stay apart from every other series' (CIE76 ΔE), and so must
//! the palette's own colours and the plots' x, y and z.

use fingercal::app::palette::{AXES, SERIES};

type Matrix = [[f64; 3]; 3];
const DEUTERANOPIA: Matrix =
    [[0.367322, 0.860646, -0.227968], [0.280085, 0.672501, 0.047413], [-0.011820, 0.042940, 0.968881]];
const PROTANOPIA: Matrix =
    [[0.152286, 1.052583, -0.204868], [0.114503, 0.786281, 0.099216], [-0.003882, -0.048116, 1.051998]];
/// The least ΔE between two series as either reader sees them. The old
/// green measured and orange predicted were 15.7 apart for a protanope, and
/// the old magenta outliers and cyan held-out poses 9.2 for a deuteranope.
const MIN_DELTA_E: f64 = 20.0;

fn linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}
fn gamma(c: f64) -> f64 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}
fn simulate(rgb: [f64; 3], m: &Matrix) -> [f64; 3] {
    let l = rgb.map(linear);
    [0, 1, 2].map(|i| gamma(m[i][0] * l[0] + m[i][1] * l[1] + m[i][2] * l[2]))
}
fn lab(rgb: [f64; 3]) -> [f64; 3] {
    let [r, g, b] = rgb.map(linear);
    let (x, y, z) = (
        0.4124 * r + 0.3576 * g + 0.1805 * b,
        0.2126 * r + 0.7152 * g + 0.0722 * b,
        0.0193 * r + 0.1192 * g + 0.9505 * b,
    );
    let f = |t: f64| if t > 0.008856 { t.cbrt() } else { 7.787 * t + 16.0 / 116.0 };
    let (fx, fy, fz) = (f(x / 0.9505), f(y), f(z / 1.089));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}
fn delta_e(a: [f64; 3], b: [f64; 3]) -> f64 {
    let (a, b) = (lab(a), lab(b));
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}
fn rgb(c: [f32; 4]) -> [f64; 3] {
    [c[0] as f64, c[1] as f64, c[2] as f64]
}

/// The least ΔE between any two of `colours` for each reader (normal, deuteranope, protanope).
fn least_apart(colours: &[(&str, [f64; 3])]) -> Vec<(f64, String)> {
    let readers: [(&str, Option<&Matrix>); 3] =
        [("normal", None), ("deuteranopia", Some(&DEUTERANOPIA)), ("protanopia", Some(&PROTANOPIA))];
    readers
        .iter()
        .map(|(who, m)| {
            let seen: Vec<[f64; 3]> = colours.iter().map(|(_, c)| m.map_or(*c, |m| simulate(*c, m))).collect();
            let mut least = (f64::INFINITY, String::new());
            for i in 0..seen.len() {
                for j in i + 1..seen.len() {
                    let d = delta_e(seen[i], seen[j]);
                    if d < least.0 {
                        least = (d, format!("{who}: {} / {}", colours[i].0, colours[j].0));
                    }
                }
            }
            least
        })
        .collect()
}

#[test]
fn the_palette_stays_apart_for_deuteranopes_and_protanopes() {
    let series: Vec<(&str, [f64; 3])> = SERIES.iter().map(|(n, c)| (*n, rgb(*c))).collect();
    let axes: Vec<(&str, [f64; 3])> = ["x", "y", "z"].into_iter().zip(AXES.iter().map(|c| rgb(*c))).collect();
    for (what, colours) in [("series", &series), ("x, y, z", &axes)] {
        for (d, pair) in least_apart(colours) {
            println!("{what}: least ΔE {d:.1} ({pair})");
            assert!(d >= MIN_DELTA_E, "{what}: {pair} are only ΔE {d:.1} apart");
        }
    }
    // The old palette fails the same check.
    let old = [
        ("measured", [0.30, 0.80, 0.35]),
        ("predicted", [0.98, 0.60, 0.15]),
        ("error", [0.90, 0.15, 0.15]),
        ("outlier", [0.95, 0.25, 0.85]),
        ("held out", [0.20, 0.78, 0.95]),
    ];
    let old = least_apart(&old);
    assert!(old[1].0 < 10.0 && old[2].0 < 16.0, "{old:?}");
}

#[test]
fn a_simulated_screenshot_keeps_the_series_apart() {
    let mut h = fingercal::app::harness((1280, 800), true).unwrap_or_else(|e| panic!("{e}"));
    h.run_steps(3);
    {
        let s = &mut h.state_mut().state;
        s.simulate_json(r#"{"poses": 500, "outliers": 0.03, "seed": 4}"#).unwrap();
        s.set_options_json(r#"{"holdout": 0.3, "holdout_by": "random"}"#).unwrap();
        s.run_to_end();
        s.playback.pose = 120;
    }
    h.run_steps(4);
    let image = h.render().expect("a screenshot");
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("artifacts");
    let _ = std::fs::create_dir_all(&dir);
    let mut found: Vec<(&str, [f64; 3])> = Vec::new();
    for (name, c) in SERIES {
        let want = rgb(c);
        // The pixels drawn in (about) this series' colour: flat-shaded markers and labels.
        let pixels: Vec<[f64; 3]> = image
            .pixels()
            .map(|p| [p[0] as f64 / 255.0, p[1] as f64 / 255.0, p[2] as f64 / 255.0])
            .filter(|p| delta_e(*p, want) < 6.0)
            .collect();
        println!("{name}: {} pixels", pixels.len());
        if pixels.len() >= 20 {
            let n = pixels.len() as f64;
            let mean = [0, 1, 2].map(|k| pixels.iter().map(|p| p[k]).sum::<f64>() / n);
            found.push((name, mean));
        }
    }
    let names: Vec<&str> = found.iter().map(|(n, _)| *n).collect();
    for must in ["measured", "predicted", "error", "outlier", "held out"] {
        assert!(names.contains(&must), "{must} is not drawn in the screenshot: {names:?}");
    }
    for (m, who) in [(&DEUTERANOPIA, "deuteranopia"), (&PROTANOPIA, "protanopia")] {
        let seen = image::RgbaImage::from_fn(image.width(), image.height(), |x, y| {
            let p = image.get_pixel(x, y);
            let s = simulate([p[0] as f64 / 255.0, p[1] as f64 / 255.0, p[2] as f64 / 255.0], m);
            image::Rgba([(s[0] * 255.0) as u8, (s[1] * 255.0) as u8, (s[2] * 255.0) as u8, 255])
        });
        let _ = seen.save(dir.join(format!("colour-vision-{who}.png")));
    }
    for (d, pair) in least_apart(&found) {
        println!("screenshot: least ΔE {d:.1} ({pair})");
        assert!(d >= MIN_DELTA_E, "on the screenshot, {pair} are only ΔE {d:.1} apart");
    }
}
