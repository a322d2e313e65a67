//! Numbers in the lesson and the exercises (issue 27): a number shown to
//! a student is the paper's, a live placeholder that the engine fills
//! (`{glove_noise_rms}`, `{estimators}`), or, in an exercise, one of the
//! settings its own state or check names. A number of ours typed into the
//! prose goes stale when the engine changes, and reads as the paper's.

use std::collections::BTreeSet;

/// Every number the paper prints (`tests/data/paper_numbers.txt`).
fn paper_numbers() -> Vec<f64> {
    let text = std::fs::read_to_string("tests/data/paper_numbers.txt").unwrap();
    text.lines().filter(|l| !l.starts_with('#') && !l.is_empty()).map(|l| l.parse().unwrap()).collect()
}

/// The numbers of `text` that stand alone: a digit run (with one decimal
/// point) not glued to a name (theta2, v10, b_5, O1, x10^17's 10).
fn numbers(text: &str) -> Vec<String> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let glued = i > 0 && (chars[i - 1].is_alphanumeric() || matches!(chars[i - 1], '_' | '.' | '{'));
        if chars[i].is_ascii_digit() && !glued {
            let start = i;
            while i < chars.len()
                && (chars[i].is_ascii_digit()
                    || (chars[i] == '.' && i + 1 < chars.len() && chars[i + 1].is_ascii_digit()))
            {
                i += 1;
            }
            out.push(chars[start..i].iter().collect());
        } else {
            i += 1;
        }
    }
    out
}

/// The prose of a lesson or exercise file: its comment and the setting
/// lines that no student reads left out. Each item: (line number, text,
/// the numbers that its step's or exercise's own settings name).
fn prose(file: &str) -> Vec<(usize, String, BTreeSet<String>)> {
    let text = std::fs::read_to_string(file).unwrap();
    let hidden = ["state:", "views:", "check:", "reveal_state:", "id:", "kind:", "tolerance:", "ask:"];
    let settings = ["state:", "check:", "reveal_state:", "tolerance:"];
    let mut out = Vec::new();
    let mut in_comment = false;
    let mut block: Vec<(usize, &str)> = Vec::new();
    let flush = |block: &mut Vec<(usize, &str)>, out: &mut Vec<(usize, String, BTreeSet<String>)>| {
        let allowed: BTreeSet<String> = block
            .iter()
            .filter(|(_, l)| settings.iter().any(|k| l.starts_with(k)))
            .flat_map(|(_, l)| numbers(l))
            .collect();
        for &(n, line) in block.iter().filter(|(_, l)| !hidden.iter().any(|k| l.starts_with(k))) {
            // A Try it line shows only its label.
            let line = line.strip_prefix("try:").map_or(line, |t| t.split_once('|').map_or(t, |(_, label)| label));
            out.push((n, line.to_string(), allowed.clone()));
        }
        block.clear();
    };
    for (n, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("<!--") {
            in_comment = true;
        }
        if in_comment {
            in_comment = !line.contains("-->");
            continue;
        }
        if line.starts_with("## ") {
            flush(&mut block, &mut out);
        }
        block.push((n + 1, line));
    }
    flush(&mut block, &mut out);
    out
}

fn strays(file: &str) -> Vec<String> {
    let paper = paper_numbers();
    let is_papers = |s: &str| s.parse::<f64>().is_ok_and(|v| paper.iter().any(|p| (p - v).abs() <= 1e-12 * v.abs()));
    let mut out = Vec::new();
    for (line, text, allowed) in prose(file) {
        for n in numbers(&text) {
            if !is_papers(&n) && !allowed.contains(&n) {
                out.push(format!("{file}:{line}: `{n}` in \"{}\"", text.chars().take(90).collect::<String>()));
            }
        }
    }
    out
}

#[test]
fn the_tokenizer_keeps_names_whole() {
    assert_eq!(numbers("theta2, v10, b_5, O1 and x10^17 at 0.035 rad, 3 of 12"), ["17", "0.035", "3", "12"]);
    assert_eq!(numbers("frames -1 to 1 (section 3.4, Fig. 7)."), ["1", "1", "3.4", "7"]);
}

#[test]
fn every_number_in_the_lesson_is_the_papers_or_live() {
    let strays = strays("assets/lesson.md");
    assert!(strays.is_empty(), "numbers of ours typed into the lesson:\n{}", strays.join("\n"));
}

#[test]
fn every_number_in_the_exercises_is_the_papers_live_or_their_own_setting() {
    let strays = strays("assets/exercises.md");
    assert!(strays.is_empty(), "numbers of ours typed into the exercises:\n{}", strays.join("\n"));
}

#[test]
fn a_number_of_ours_in_prose_is_caught() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lesson.md");
    let text = "<!-- 0.99 in a comment is fine -->\n## A step\nstate: trial=trial1&iter=7\nAt 30 poses O1 is 0.56 against 0.48, after 7 iterations (section 3.5).\n";
    std::fs::write(&path, text).unwrap();
    let found = strays(path.to_str().unwrap());
    assert_eq!(found.len(), 2, "{found:?}");
    assert!(found[0].contains("`0.56`") && found[1].contains("`0.48`"), "{found:?}");
}
