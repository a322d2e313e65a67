//! The lab readers under hostile input: property tests of the TRC, TSV,
//! Vicon CSV and CSV marker readers and the glove log reader (mutations never panic, every
//! error names the file and a line inside it, generated tables read back),
//! and a seeded loop of byte mutations of a valid C3D (no panic escapes).

use fingercal::io::lab::{read_glove, read_markers, GloveOptions};
use fingercal::kinematics::Model;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

use crate::lab_import::{glove_text, qualisys_text, session, trc_text, vicon_text, write_c3d};

/// The error names the file and a line of it.
fn named_inside(e: &fingercal::Error, name: &str, bytes: &[u8]) -> Result<(), TestCaseError> {
    prop_assert_eq!(e.source.as_deref(), Some(name), "{}", e);
    if let Some(line) = e.line {
        let lines = bytes.split(|&b| b == b'\n').count();
        prop_assert!(line >= 1 && line <= lines, "line {} of {}: {}", line, lines, e);
    }
    Ok(())
}

fn check_markers(bytes: &[u8], name: &str) -> Result<(), TestCaseError> {
    match read_markers(bytes, name, "FINGERTIP") {
        Ok(t) => {
            prop_assert_eq!(t.times.len(), t.positions.len());
            prop_assert!(t.times.windows(2).all(|w| w[1] > w[0]));
            prop_assert!(t.positions.iter().flatten().all(|p| p.iter().all(|v| v.is_finite())));
        }
        Err(e) => named_inside(&e, name, bytes)?,
    }
    Ok(())
}

fn check_glove(bytes: &[u8]) -> Result<(), TestCaseError> {
    match read_glove(bytes, "g.csv", &Model::index_finger(), &GloveOptions::default()) {
        Ok(g) => prop_assert!(g.times.windows(2).all(|w| w[1] > w[0]) && g.values.iter().all(|v| v.is_finite())),
        Err(e) => named_inside(&e, "g.csv", bytes)?,
    }
    Ok(())
}

/// Edits of a text: a byte replaced, a span deleted, a line duplicated.
fn mutate(text: &str, edits: &[(usize, u8, u8)]) -> Vec<u8> {
    let mut b = text.as_bytes().to_vec();
    for &(at, kind, byte) in edits {
        if b.is_empty() {
            break;
        }
        let i = at % b.len();
        match kind % 3 {
            0 => b[i] = byte,
            1 => {
                let end = (i + byte as usize % 16).min(b.len());
                b.drain(i..end);
            }
            _ => {
                let start = b[..i].iter().rposition(|&c| c == b'\n').map_or(0, |p| p + 1);
                let end = b[i..].iter().position(|&c| c == b'\n').map_or(b.len(), |p| i + p + 1);
                let line = b[start..end].to_vec();
                b.splice(start..start, line);
            }
        }
    }
    b
}

fn texts() -> [(String, &'static str); 5] {
    let s = session(1.0, 4);
    let csv = "time,FINGERTIP X,FINGERTIP Y,FINGERTIP Z\n0,1,2,3\n0.01,1.5,2,3\n0.02,,,\n0.03,2,2,3\n".to_string();
    [
        (trc_text(&s), "m.trc"),
        (qualisys_text(&s), "m.tsv"),
        (vicon_text(&s), "v.csv"),
        (csv, "m.csv"),
        (glove_text(&s, false), "g.csv"),
    ]
}

fn run_mutations(cases: u32) {
    let texts = texts();
    let mut runner = TestRunner::new(Config { cases, failure_persistence: None, ..Config::default() });
    let edits = proptest::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 1..6);
    runner
        .run(&(0..texts.len(), edits), |(k, edits)| {
            let (text, name) = &texts[k];
            let bytes = mutate(text, &edits);
            if *name == "g.csv" {
                check_glove(&bytes)
            } else {
                check_markers(&bytes, name)
            }
        })
        .unwrap();
}

#[test]
fn mutated_text_recordings_never_panic_and_errors_name_a_line() {
    run_mutations(2000);
}

proptest! {
    #![proptest_config(Config { cases: 300, failure_persistence: None, ..Config::default() })]

    /// A generated CSV table of one marker reads back: positions (gaps
    /// where all three cells are empty) and times.
    #[test]
    fn generated_csv_tables_read_back(rows in proptest::collection::vec(
        proptest::option::of((-1e3f64..1e3, -1e3f64..1e3, 1.0f64..1e3)), 2..40), tab in any::<bool>()) {
        let d = if tab { "\t" } else { "," };
        let mut text = ["t", "tip_x", "tip_y", "tip_z"].join(d) + "\n";
        for (i, r) in rows.iter().enumerate() {
            let cells = r.map_or([String::new(), String::new(), String::new()], |(x, y, z)| [x.to_string(), y.to_string(), z.to_string()]);
            text.push_str(&format!("{}{d}{}\n", i as f64 * 0.01, cells.join(d)));
        }
        let track = read_markers(text.as_bytes(), "m.csv", "TIP").map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(track.positions.len(), rows.len());
        for (p, r) in track.positions.iter().zip(&rows) {
            prop_assert_eq!(p.map(|v| (v.x, v.y, v.z)), *r);
        }
    }

    /// A generated TRC of one marker in metres reads back in mm, its empty cells as gaps.
    #[test]
    fn generated_trc_files_read_back(rows in proptest::collection::vec(
        proptest::option::of((-1.0f64..1.0, -1.0f64..1.0, 0.001f64..1.0)), 2..40), rate in 10.0f64..500.0) {
        let n = rows.len();
        let mut text = format!("PathFileType\t4\t(X/Y/Z)\tp.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n{rate}\t{rate}\t{n}\t1\tm\n");
        text.push_str("Frame#\tTime\tTip\t\t\n\t\tX1\tY1\tZ1\n");
        for (i, r) in rows.iter().enumerate() {
            let cells = r.map_or("\t\t".to_string(), |(x, y, z)| format!("{x}\t{y}\t{z}"));
            text.push_str(&format!("{}\t{}\t{cells}\n", i + 1, i as f64 / rate));
        }
        let track = read_markers(text.as_bytes(), "p.trc", "tip").map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(track.rate_hz, rate);
        prop_assert_eq!(track.positions.len(), n);
        for (p, r) in track.positions.iter().zip(&rows) {
            match (p, r) {
                (Some(p), Some((x, y, z))) => prop_assert!((p - nalgebra::Vector3::new(*x, *y, *z) * 1000.0).norm() < 1e-9),
                (None, None) => {}
                _ => prop_assert!(false, "{:?} read as {:?}", r, p),
            }
        }
    }

    /// Arbitrary bytes as a TRC, TSV or glove log never panic.
    #[test]
    fn arbitrary_bytes_never_panic(head in 0usize..3, tail in proptest::collection::vec(any::<u8>(), 0..300)) {
        let start: &[u8] = [&b"PathFileType\t4\n"[..], b"NO_OF_FRAMES\t3\n", b"t,theta2,theta3,theta4\n"][head];
        let bytes = [start, &tail].concat();
        check_markers(&bytes, "m.txt")?;
        check_glove(&bytes)?;
    }
}

/// xorshift64: the fuzz loop's seeded draws.
struct Draw(u64);

impl Draw {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// One mutation of a C3D: bytes set at random (mostly in the header and
/// parameters, where the sizes are), a 16-bit word set to an extreme, or the file cut.
fn mutate_c3d(valid: &[u8], d: &mut Draw) -> Vec<u8> {
    let mut b = valid.to_vec();
    for _ in 0..1 + d.below(4) {
        let region = if d.below(4) == 0 { b.len() } else { 1024.min(b.len()) };
        let i = d.below(region);
        match d.below(4) {
            0 | 1 => b[i] = d.next() as u8,
            2 if i + 1 < b.len() => {
                b[i..i + 2].copy_from_slice(&[[0, 0], [0xff, 0xff], [0xff, 0x7f], [0, 0x80]][d.below(4)])
            }
            _ => b.truncate(i.max(1)),
        }
    }
    b
}

#[test]
fn mutated_c3d_files_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("f.c3d");
    write_c3d(&session(2.0, 5), &path);
    let valid = std::fs::read(&path).unwrap();
    let mut d = Draw(0x9e37_79b9_7f4a_7c15);
    // FINGERCAL_FUZZ_CASES=30000 for a longer run.
    let cases: usize = std::env::var("FINGERCAL_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(3000);
    let mut ok = 0;
    for _ in 0..cases {
        let bytes = mutate_c3d(&valid, &mut d);
        let result = std::panic::catch_unwind(|| read_markers(&bytes, "f.c3d", "FINGERTIP"));
        match result.expect("no panic escapes the C3D reader") {
            Ok(t) => {
                assert!(t.positions.iter().flatten().all(|p| p.iter().all(|v| v.is_finite())));
                ok += 1;
            }
            Err(e) => assert_eq!(e.source.as_deref(), Some("f.c3d"), "{e}"),
        }
    }
    eprintln!("{cases} mutated C3D files: {ok} read, {} refused, each with a message naming the file", cases - ok);
}
